// SPDX-License-Identifier: MIT
#include "twincal/kinematics/pose.h"

#include <cmath>

namespace twincal::kinematics {

Eigen::Isometry3d IsometryFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = xyz;
  return X;
}

Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& R) {
  // R = Rz(y) Ry(p) Rx(r): R(2,0) = -sin(p).
  const double sp = std::clamp(-R(2, 0), -1.0, 1.0);
  const double pitch = std::asin(sp);
  double roll, yaw;
  if (std::abs(sp) < 1.0 - 1e-12) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {
    // Gimbal lock: only roll -/+ yaw is defined; put it all in yaw.
    roll = 0.0;
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return {roll, pitch, yaw};
}

Eigen::Vector3d RotationLog(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  double angle = aa.angle();
  Eigen::Vector3d axis = aa.axis();
  if (angle > M_PI) {
    angle = 2.0 * M_PI - angle;
    axis = -axis;
  }
  return axis * angle;
}

Eigen::Matrix3d RotationExp(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

Vector6d PoseError(const Eigen::Isometry3d& X_base_a, const Eigen::Isometry3d& X_base_b) {
  Vector6d e;
  e.head<3>() = X_base_a.translation() - X_base_b.translation();
  e.tail<3>() = RotationLog(X_base_a.linear() * X_base_b.linear().transpose());
  return e;
}

PoseVector ToPoseVector(const Eigen::Isometry3d& X, const Eigen::Vector4d* previous) {
  PoseVector out;
  out.position = X.translation();
  const Eigen::Quaterniond q(X.linear());
  Eigen::Vector4d wxyz(q.w(), q.x(), q.y(), q.z());
  wxyz.normalize();
  const bool flip = previous != nullptr ? wxyz.dot(*previous) < 0.0 : wxyz[0] < 0.0;
  out.quaternion_wxyz = flip ? Eigen::Vector4d(-wxyz) : wxyz;
  return out;
}

std::vector<PoseVector> ToContinuousPoseVectors(const std::vector<Eigen::Isometry3d>& poses) {
  std::vector<PoseVector> out;
  out.reserve(poses.size());
  for (const auto& X : poses) {
    out.push_back(ToPoseVector(X, out.empty() ? nullptr : &out.back().quaternion_wxyz));
  }
  return out;
}

}  // namespace twincal::kinematics
