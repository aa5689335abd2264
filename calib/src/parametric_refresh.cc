// SPDX-License-Identifier: MIT
#include "twincal/calib/parametric_refresh.h"

#include "twincal/calib/parametric_calibration.h"

namespace twincal::calib {

kinematics::RobotModel IdentifyParametric(const kinematics::RobotModel& nominal,
                                          const kinematics::RobotModel& current,
                                          const std::vector<Measurement>& measurements,
                                          const ParametricStepOptions& options) {
  NonlinearCalibrationOptions o;
  o.estimate_encoder_offsets = options.estimate_encoder_offsets;
  o.estimate_X_meas_base = options.estimate_X_meas_base;
  o.estimate_p_tool_marker = options.estimate_p_tool_marker;
  o.huber_delta = options.huber_delta;
  o.max_iterations = 50;
  int residuals = 0;
  for (const Measurement& m : measurements) residuals += m.position_only ? 3 : 6;
  const int unknowns = NumGeometricParameters(nominal, o.parameter_set) +
                       (o.estimate_X_meas_base ? 6 : 0) + (o.estimate_p_tool_marker ? 3 : 0);
  if (residuals < 2 * unknowns) return current;
  if (options.method == ParametricStepOptions::Method::kLinearized) {
    LinearCalibrationOptions lo;
    lo.method = LinearCalibrationOptions::Method::kPseudoInverse;
    const LinearCalibrationResult lin = CalibrateLinearized(nominal, measurements, lo);
    return lin.summary.IsSolutionUsable() ? lin.model : current;
  }
  const NonlinearCalibrationResult r = CalibrateNonlinear(current, measurements, o);
  if (!r.summary.IsSolutionUsable()) return current;
  if (!o.estimate_X_meas_base && !o.estimate_p_tool_marker) return r.model;
  // Fold X_meas_base into joint 1's origin and the marker into the tool transform.
  kinematics::RobotModel folded = r.model;
  Eigen::VectorXd p = folded.OriginParameters();
  const Eigen::Isometry3d X_first = r.X_meas_base * folded.joints().front().Origin();
  p.segment<3>(0) = X_first.translation();
  p.segment<3>(3) = kinematics::RpyFromRotation(X_first.linear());
  Eigen::Isometry3d X_tool = folded.X_last_tool();
  X_tool.translate(r.p_tool_marker);
  const int t = kinematics::RobotModel::kParamsPerJoint * folded.num_joints();
  p.segment<3>(t) = X_tool.translation();
  p.segment<3>(t + 3) = kinematics::RpyFromRotation(X_tool.linear());
  folded.SetOriginParameters(p);
  return folded;
}

}  // namespace twincal::calib
