// SPDX-License-Identifier: MIT
// The parametric step of the hybrid and parametric calibrators: identify the geometric
// parameters from the measurements so far.
#pragma once

#include <vector>

#include "twincal/calib/measurement.h"
#include "twincal/calib/residual_model.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// Geometric identification (nonlinear least squares over the identifiable DH or origin
/// parameters, started from `current`) of `nominal` on `measurements`. Returns the
/// calibrated model; returns `current` unchanged when there are too few measurements.
kinematics::RobotModel IdentifyParametric(const kinematics::RobotModel& nominal,
                                          const kinematics::RobotModel& current,
                                          const std::vector<Measurement>& measurements,
                                          ResidualOutputs outputs);

}  // namespace twincal::calib
