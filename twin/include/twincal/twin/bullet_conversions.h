// SPDX-License-Identifier: MIT
// Conversions between Eigen and Bullet (double precision, BT_USE_DOUBLE_PRECISION) types.
#pragma once

#include <LinearMath/btTransform.h>

#include <Eigen/Geometry>

namespace twincal::twin {

inline btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Eigen::Vector3d ToEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

/// Bullet stores quaternions as (x, y, z, w).
inline btQuaternion ToBtQuat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}

inline btTransform ToBt(const Eigen::Isometry3d& X) {
  btTransform t;
  t.setOrigin(ToBt(Eigen::Vector3d(X.translation())));
  t.setRotation(ToBtQuat(X.linear()));
  return t;
}

/// The basis is copied as is (no quaternion round trip).
inline Eigen::Isometry3d ToEigen(const btTransform& t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = t.getBasis()[r][c];
  }
  X.translation() = ToEigen(t.getOrigin());
  return X;
}

}  // namespace twincal::twin
