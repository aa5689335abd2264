// SPDX-License-Identifier: MIT
// The SO(3) Jacobian helpers against their definitions: the hat map is the cross product, the
// left Jacobian matches central differences of the exp map, and the inverse is the inverse
// (including the small-angle series on both sides of its switch).
#include "twincal/kinematics/so3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "test_support.h"
#include "twincal/kinematics/pose.h"

namespace twincal::kinematics {
namespace {

constexpr double kExactTol = 1e-15;    // hat map: the same products, rounding only
constexpr double kDiffStep = 1e-6;     // rad, central differences
constexpr double kDiffTol = 1e-8;      // central differences at step 1e-6 on unit scale
constexpr double kInverseTol = 1e-10;  // J_l * J_l^-1 = I away from |phi| = pi
constexpr int kNumTrials = 200;

Eigen::Vector3d RandomRotationVector(std::mt19937_64& rng, double max_angle) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Vector3d w(u(rng), u(rng), u(rng));
  return w * (max_angle * std::abs(u(rng)) / w.norm());
}

TEST(So3Test, SkewIsTheCrossProduct) {
  std::mt19937_64 rng(11);
  for (int t = 0; t < kNumTrials; ++t) {
    const Eigen::Vector3d v = RandomRotationVector(rng, 3.0), u = RandomRotationVector(rng, 3.0);
    EXPECT_LE((Skew(v) * u - v.cross(u)).norm(), kExactTol * (1 + v.norm() * u.norm()));
  }
}

TEST(So3Test, LeftJacobianMatchesCentralDifferencesOfExp) {
  std::mt19937_64 rng(12);
  for (int t = 0; t < kNumTrials; ++t) {
    const Eigen::Vector3d phi = RandomRotationVector(rng, M_PI - 0.1);
    const Eigen::Matrix3d R = RotationExp(phi);
    Eigen::Matrix3d numeric;
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d d = kDiffStep * Eigen::Vector3d::Unit(c);
      // Exp(phi + d) Exp(phi)^T = Exp(J_l d): the rotation vector of the left increment.
      numeric.col(c) = (RotationLog(RotationExp(phi + d) * R.transpose()) -
                        RotationLog(RotationExp(phi - d) * R.transpose())) /
                       (2 * kDiffStep);
    }
    EXPECT_TRUE(testing::MatrixNear(SO3LeftJacobian(phi), numeric, kDiffTol)) << phi.transpose();
  }
}

TEST(So3Test, InverseIsTheInverseOnBothSidesOfTheSeriesSwitch) {
  std::mt19937_64 rng(13);
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 0.5).normalized();
  for (double angle : {0.0, 1e-9, 9e-7, 1.1e-6, 1e-3, 0.5, 2.0, 3.0}) {
    const Eigen::Vector3d phi = angle * axis;
    EXPECT_TRUE(testing::MatrixNear(SO3LeftJacobian(phi) * SO3LeftJacobianInverse(phi),
                                    Eigen::Matrix3d::Identity(), kInverseTol))
        << angle;
  }
  for (int t = 0; t < kNumTrials; ++t) {
    const Eigen::Vector3d phi = RandomRotationVector(rng, M_PI - 0.1);
    EXPECT_TRUE(testing::MatrixNear(SO3LeftJacobianInverse(phi) * SO3LeftJacobian(phi),
                                    Eigen::Matrix3d::Identity(), kInverseTol));
  }
}

}  // namespace
}  // namespace twincal::kinematics
