// SPDX-License-Identifier: MIT
// The geometric parameter vector a calibration estimates: a robot's DH table or its joint
// origins, behind one set of accessors.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// Which geometric parameters a calibration estimates.
enum class ParameterSet {
  kAuto,    ///< kDh when the model has a DH table, else kOrigin
  kDh,      ///< 4 n: [d (m), a (m), alpha (rad), theta offset (rad)] per joint
  kOrigin,  ///< 7 n + 6: [x y z (m) roll pitch yaw (rad) offset] per joint, then the tool's 6
};

/// kAuto resolved for `model`. Throws std::invalid_argument for kDh without a DH table.
ParameterSet ResolveParameterSet(const kinematics::RobotModel& model, ParameterSet set);

/// Size of the parameter vector of `set` (resolved) for `model`.
int NumGeometricParameters(const kinematics::RobotModel& model, ParameterSet set);

/// Current parameter values (layout of ParameterSet).
Eigen::VectorXd GetGeometricParameters(const kinematics::RobotModel& model, ParameterSet set);

/// Sets the parameters. kOrigin on a DH model drops the model's DH table (RobotModel).
void SetGeometricParameters(const Eigen::Ref<const Eigen::VectorXd>& params, ParameterSet set,
                            kinematics::RobotModel* model);

/// Names such as "j2.alpha" (kDh) or "j2.yaw", "tool.z" (kOrigin).
std::vector<std::string> GeometricParameterNames(const kinematics::RobotModel& model,
                                                 ParameterSet set);

/// True for the entries that are joint (encoder) offsets: "theta" (kDh) or "offset" (kOrigin).
std::vector<bool> EncoderOffsetEntries(const kinematics::RobotModel& model, ParameterSet set);

/// d PoseError(X_base_tool(p + dp), X_base_tool(p)) / d dp at joint values q:
/// 6 x NumGeometricParameters, rows [tool position (m); rotation vector (rad)], base frame.
/// X_deflection (size n, or empty for the rigid chain): constant link deflections applied
/// after each joint's motion (RobotModel::DhParameterJacobian).
Eigen::MatrixXd GeometricParameterJacobian(
    const kinematics::RobotModel& model, ParameterSet set,
    const Eigen::Ref<const Eigen::VectorXd>& q,
    const std::vector<Eigen::Isometry3d>& X_deflection = {});

}  // namespace twincal::calib
