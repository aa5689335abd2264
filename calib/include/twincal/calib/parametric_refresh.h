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
/// parameters, calibrate_nonlinear in parametric_calibration.h) on `measurements`, started
/// from `current`: the previous identification in a loop (`nominal` the first time), so that
/// each refresh continues from the last solution as data come in. Restarting every refresh
/// from the nominal fell into distant local minima: on the lander hybrid (budget 60, seeds
/// 1..10) the median hold-out error was 1.2 to 1.6 mm with worst seeds of 12 to 14 mm, against
/// 0.008 to 0.98 mm and at most 1.2 mm warm-started (docs/reproduction.md). The estimated
/// measurement frame and marker offset are folded into the first joint's origin and the tool
/// transform, so that ToolPose of the result predicts the measurement X_meas_tool directly
/// (and the next refresh estimates what remains of them). Returns `current` unchanged when
/// the measurements are too few to determine the parameters (fewer residuals than twice the
/// parameter count) or the solver fails. `nominal` sets the parameter count. The linearized
/// method (the Kalibrot-style baseline) restarts from `nominal` every time, as Kalibrot does.
kinematics::RobotModel IdentifyParametric(const kinematics::RobotModel& nominal,
                                          const kinematics::RobotModel& current,
                                          const std::vector<Measurement>& measurements,
                                          const ParametricStepOptions& options = {});

}  // namespace twincal::calib
