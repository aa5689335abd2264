// SPDX-License-Identifier: MIT
// Pose algebra: URDF xyz/rpy origins, rotation-vector (log map) errors, and tool poses as
// position + Hamilton quaternion whose sign is kept continuous along a sequence.
#pragma once

#include <Eigen/Geometry>
#include <vector>

namespace twincal::kinematics {

/// 6-vector [linear; angular]: linear part in m, angular part in rad.
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// URDF origin: X = Trans(xyz) * Rz(yaw) * Ry(pitch) * Rx(roll), xyz in m, rpy in rad.
Eigen::Isometry3d IsometryFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);

/// Roll, pitch, yaw (rad) of R = Rz(yaw) Ry(pitch) Rx(roll); pitch in [-pi/2, pi/2].
Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& R);

/// Rotation vector (axis * angle, angle in [0, pi]) of R: the SO(3) log map.
Eigen::Vector3d RotationLog(const Eigen::Matrix3d& R);

/// Rotation matrix of the rotation vector w (rad): the SO(3) exp map.
Eigen::Matrix3d RotationExp(const Eigen::Vector3d& w);

/// Error of pose X_base_a relative to X_base_b, both in the base frame:
/// [p_a - p_b (m); Log(R_a * R_b^T) (rad, base frame)]. Zero iff the poses are equal;
/// X_base_a = (Exp(e.tail) R_b, p_b + e.head) to first order.
Vector6d PoseError(const Eigen::Isometry3d& X_base_a, const Eigen::Isometry3d& X_base_b);

/// Tool pose as the paper's F: position (m) and unit quaternion (w, x, y, z), Hamilton.
struct PoseVector {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector4d quaternion_wxyz = Eigen::Vector4d(1, 0, 0, 0);
};

/// Converts a pose; the quaternion has w >= 0 unless `previous` is given, in which case its
/// sign is chosen so that its dot product with *previous is non-negative.
PoseVector ToPoseVector(const Eigen::Isometry3d& X, const Eigen::Vector4d* previous = nullptr);

/// Converts a sequence of poses with the quaternion sign kept continuous: each quaternion is
/// the one of q, -q closer to its predecessor, the first with w >= 0. This is the continuous
/// conversion that makes quaternion components smooth functions along a path.
std::vector<PoseVector> ToContinuousPoseVectors(const std::vector<Eigen::Isometry3d>& poses);

}  // namespace twincal::kinematics
