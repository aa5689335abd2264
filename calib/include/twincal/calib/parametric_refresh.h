// SPDX-License-Identifier: MIT
// The parametric step of the hybrid and parametric calibrators: identify the geometric
// parameters from the measurements so far.
#pragma once

#include <vector>

#include "twincal/calib/measurement.h"
#include "twincal/calib/residual_model.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// What the calibrator's parametric step estimates besides the geometry.
struct ParametricStepOptions {
  /// kNonlinear: Ceres nonlinear least squares (CalibrateNonlinear). kLinearized: the
  /// Kalibrot-style iterated linearized least squares (CalibrateLinearized, pseudo-inverse
  /// form), which takes the measurement frame and marker as known (identity, zero).
  enum class Method { kNonlinear, kLinearized };
  Method method = Method::kNonlinear;
  bool estimate_encoder_offsets = true;
  bool estimate_X_meas_base = false;    ///< the tracker's pose, unknown to the calibrator
  bool estimate_p_tool_marker = false;  ///< the marker's offset on the tool
  double huber_delta = 0.0;             ///< Huber loss scale (whitened units); 0: squared loss
};

/// Geometric identification (Ceres nonlinear least squares over the identifiable DH or origin
/// parameters, calibrate_nonlinear in parametric_calibration.h) of `nominal` on
/// `measurements`. The estimated measurement frame and marker offset are folded into the
/// first joint's origin and the tool transform, so that ToolPose of the result predicts the
/// measurement X_meas_tool directly. Returns `current` unchanged when the measurements are
/// too few to determine the parameters (fewer residuals than twice the parameter count) or
/// the solver fails.
kinematics::RobotModel IdentifyParametric(const kinematics::RobotModel& nominal,
                                          const kinematics::RobotModel& current,
                                          const std::vector<Measurement>& measurements,
                                          const ParametricStepOptions& options = {});

}  // namespace twincal::calib
