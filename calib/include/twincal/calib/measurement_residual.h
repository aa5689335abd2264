// SPDX-License-Identifier: MIT
// The residual of one measurement shared by the linearized and the nonlinear calibrators,
// its first-order map from a tool-pose perturbation, and the error statistics of a model.
//
// Residual of one measurement (sigma = 0 means weight 1):
//   position:  r_p = (p_meas_marker_predicted - p_meas_marker_measured) / sigma_position   (3)
//   rotation:  r_w = Log(R_meas_tool_predicted R_meas_tool_measured^T) / sigma_rotation   (3,
//              full-pose measurements only)
// with the prediction in the measurement frame
//   X_meas_tool_predicted = X_meas_base * X_base_tool(q_eff; geometric parameters),
//   p_meas_marker_predicted = X_meas_tool_predicted * p_tool_marker,
// and the cost 0.5 * sum of squared residuals (Ceres' convention). The tracked point of a
// full-pose measurement is the marker, its orientation the tool frame's.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <vector>

#include "twincal/calib/measurement.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// Whitening weights (1 / sigma, or 1 when sigma = 0) and the residual count (3 or 6).
double PositionWeight(const Measurement& m);
double RotationWeight(const Measurement& m);
int NumResiduals(const Measurement& m);

/// The whitened residual r of one measurement (3 or 6, layout above) and the matrix T mapping
/// a first-order perturbation [dp_tool (m); dtheta (rad)] of X_base_tool (base frame, at the
/// tool origin) to it: dr = T * [dp; dtheta]. With `identification` the rotation rows are
/// those at zero rotation error (no J_l^-1(phi) factor): the classical identification
/// Jacobian, which depends on the poses and sensor set-up but not on the measured values.
struct PoseResidual {
  Eigen::VectorXd r;                                        ///< 3 or 6
  Eigen::Matrix<double, Eigen::Dynamic, 6> T;               ///< 3 or 6 rows
  Eigen::Vector3d phi = Eigen::Vector3d::Zero();            ///< unweighted rotation error, rad
  Eigen::Vector3d p_meas_marker = Eigen::Vector3d::Zero();  ///< predicted marker, m
};
PoseResidual EvaluatePoseResidual(const Measurement& m, const Eigen::Isometry3d& X_base_tool,
                                  const Eigen::Isometry3d& X_meas_base,
                                  const Eigen::Vector3d& p_tool_marker,
                                  bool identification = false);

/// Position (m) and rotation (rad) errors of `model` against measurements, with a known
/// measurement frame and marker and no compliance: the summary's RMS figures.
struct ResidualStatistics {
  double rms_position = 0, max_position = 0, rms_rotation = 0;
};
ResidualStatistics ComputeResidualStatistics(
    const kinematics::RobotModel& model, const std::vector<Measurement>& measurements,
    const Eigen::Isometry3d& X_meas_base = Eigen::Isometry3d::Identity(),
    const Eigen::Vector3d& p_tool_marker = Eigen::Vector3d::Zero());

/// The same unweighted statistics from any prediction q -> X_meas_tool (translation at the
/// marker), called once per measurement in order. `measurements` must not be empty.
ResidualStatistics ComputeResidualStatistics(
    const std::vector<Measurement>& measurements,
    const std::function<Eigen::Isometry3d(const Eigen::VectorXd& q)>& predict);

}  // namespace twincal::calib
