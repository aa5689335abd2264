// SPDX-License-Identifier: MIT
// Arguments and results of the Python module: joint vectors checked against a robot, poses
// as 4 x 4 NumPy arrays.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>
#include <string>

#include "twincal/kinematics/robot_model.h"

namespace twincal::python {

/// q as a vector of the robot's size, finite. Throws std::invalid_argument (ValueError)
/// "`what`: expected N joint values, got M" or "`what`[i] = v is not finite".
Eigen::VectorXd JointVector(const Eigen::Ref<const Eigen::VectorXd>& q,
                            const kinematics::RobotModel& robot, const std::string& what = "q");

/// The homogeneous 4 x 4 matrix of X.
Eigen::Matrix4d Matrix(const Eigen::Isometry3d& X);

/// X from a 4 x 4 homogeneous matrix or from a position (3) and rotation matrix (3 x 3).
/// Throws std::invalid_argument when the rotation is not orthonormal (1e-6) or a value is
/// not finite.
Eigen::Isometry3d Isometry(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation,
                           const std::string& what);

}  // namespace twincal::python
