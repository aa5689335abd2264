// SPDX-License-Identifier: MIT
#include "twincal/calib/measurement_residual.h"

#include <algorithm>
#include <cmath>

#include "calibration_checks.h"
#include "twincal/kinematics/pose.h"
#include "twincal/kinematics/so3.h"

namespace twincal::calib {

double PositionWeight(const Measurement& m) {
  return m.sigma_position > 0 ? 1.0 / m.sigma_position : 1.0;
}
double RotationWeight(const Measurement& m) {
  return m.sigma_rotation > 0 ? 1.0 / m.sigma_rotation : 1.0;
}
int NumResiduals(const Measurement& m) { return m.position_only ? 3 : 6; }

PoseResidual EvaluatePoseResidual(const Measurement& m, const Eigen::Isometry3d& X_base_tool,
                                  const Eigen::Isometry3d& X_meas_base,
                                  const Eigen::Vector3d& p_tool_marker, bool identification) {
  using kinematics::Skew;
  PoseResidual out;
  const int k = NumResiduals(m);
  const double wp = PositionWeight(m), wr = RotationWeight(m);
  const Eigen::Matrix3d& R_mb = X_meas_base.linear();
  const Eigen::Matrix3d& R_bt = X_base_tool.linear();
  const Eigen::Vector3d p_base_marker = X_base_tool * p_tool_marker;
  out.p_meas_marker = X_meas_base * p_base_marker;
  out.r.resize(k);
  out.T.setZero(k, 6);
  out.r.head<3>() = wp * (out.p_meas_marker - m.X_meas_tool.translation());
  out.T.block<3, 3>(0, 0) = wp * R_mb;
  out.T.block<3, 3>(0, 3) = -wp * R_mb * Skew(R_bt * p_tool_marker);
  if (!m.position_only) {
    out.phi = kinematics::RotationLog(R_mb * R_bt * m.X_meas_tool.linear().transpose());
    out.r.tail<3>() = wr * out.phi;
    out.T.block<3, 3>(3, 3) =
        identification ? Eigen::Matrix3d(wr * R_mb)
                       : Eigen::Matrix3d(wr * kinematics::SO3LeftJacobianInverse(out.phi) * R_mb);
  }
  return out;
}

ResidualStatistics ComputeResidualStatistics(
    const std::vector<Measurement>& measurements,
    const std::function<Eigen::Isometry3d(const Eigen::VectorXd& q)>& predict) {
  ResidualStatistics s;
  double sp = 0, sr = 0;
  int nr = 0;
  for (const Measurement& m : measurements) {
    const Eigen::Isometry3d X = predict(m.q);
    const kinematics::Vector6d e = kinematics::PoseError(X, m.X_meas_tool);
    const double ep = e.head<3>().norm();
    sp += ep * ep;
    s.max_position = std::max(s.max_position, ep);
    if (!m.position_only) {
      sr += e.tail<3>().squaredNorm();
      ++nr;
    }
  }
  s.rms_position = std::sqrt(sp / static_cast<double>(measurements.size()));
  s.rms_rotation = nr > 0 ? std::sqrt(sr / nr) : 0.0;
  return s;
}

ResidualStatistics ComputeResidualStatistics(const kinematics::RobotModel& model,
                                             const std::vector<Measurement>& measurements,
                                             const Eigen::Isometry3d& X_meas_base,
                                             const Eigen::Vector3d& p_tool_marker) {
  internal::CheckMeasurements(model, measurements, "ComputeResidualStatistics");
  return ComputeResidualStatistics(measurements, [&](const Eigen::VectorXd& q) {
    Eigen::Isometry3d X = X_meas_base * model.ToolPose(q);
    X.translation() = X * p_tool_marker;
    return X;
  });
}

}  // namespace twincal::calib
