// SPDX-License-Identifier: MIT
#include "twincal/kinematics/so3.h"

#include <cmath>

namespace twincal::kinematics {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Eigen::Matrix3d SO3LeftJacobian(const Eigen::Vector3d& phi) {
  const double t = phi.norm();
  const Eigen::Matrix3d P = Skew(phi);
  if (t < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * P + P * P / 6.0;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(t)) / (t * t) * P +
         (t - std::sin(t)) / (t * t * t) * P * P;
}

Eigen::Matrix3d SO3LeftJacobianInverse(const Eigen::Vector3d& phi) {
  const double t = phi.norm();
  const Eigen::Matrix3d P = Skew(phi);
  if (t < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * P + P * P / 12.0;
  return Eigen::Matrix3d::Identity() - 0.5 * P +
         (1 / (t * t) - (1 + std::cos(t)) / (2 * t * std::sin(t))) * P * P;
}

}  // namespace twincal::kinematics
