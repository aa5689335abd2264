// SPDX-License-Identifier: MIT
#include "twincal/kinematics/pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "test_support.h"

namespace twincal::kinematics {
namespace {

constexpr double kTol = 1e-12;
constexpr int kNumTrials = 1000;

TEST(PoseTest, RotationLogOfKnownRotations) {
  EXPECT_LT(RotationLog(Eigen::Matrix3d::Identity()).norm(), kTol);
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  for (double angle : {1e-9, 0.1, 1.0, 2.5, M_PI - 1e-6}) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    EXPECT_TRUE(testing::MatrixNear(RotationLog(R), axis * angle, 1e-9)) << angle;
  }
  // A rotation of -0.7 rad about z is the vector (0, 0, -0.7).
  EXPECT_TRUE(testing::MatrixNear(
      RotationLog(Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix()),
      Eigen::Vector3d(0, 0, -0.7), kTol));
  // Half a turn has norm pi.
  EXPECT_NEAR(RotationLog(Eigen::AngleAxisd(M_PI, axis).toRotationMatrix()).norm(), M_PI, 1e-9);
}

TEST(PoseTest, ExpLogRoundTrip) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < kNumTrials; ++t) {
    Eigen::Vector3d w(u(rng), u(rng), u(rng));
    w *= (M_PI - 1e-3) * std::abs(u(rng)) / w.norm();
    EXPECT_TRUE(testing::MatrixNear(RotationLog(RotationExp(w)), w, 1e-9));
  }
}

TEST(PoseTest, PoseErrorIsFirstOrderPerturbation) {
  const Eigen::Isometry3d X_b = IsometryFromXyzRpy({0.1, 0.2, 0.3}, {0.4, -0.5, 0.6});
  const Eigen::Vector3d dw(1e-3, -2e-3, 0.5e-3), dp(1e-3, 0, -1e-3);
  Eigen::Isometry3d X_a = X_b;
  X_a.linear() = RotationExp(dw) * X_b.linear();
  X_a.translation() += dp;
  const Vector6d e = PoseError(X_a, X_b);
  EXPECT_TRUE(testing::MatrixNear(e.head<3>(), dp, kTol));
  EXPECT_TRUE(testing::MatrixNear(e.tail<3>(), dw, 1e-12));
}

TEST(PoseTest, RpyRoundTrip) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-3.0, 3.0), pitch(-1.5, 1.5);
  for (int t = 0; t < kNumTrials; ++t) {
    const Eigen::Vector3d rpy(angle(rng), pitch(rng), angle(rng));
    const Eigen::Isometry3d X = IsometryFromXyzRpy(Eigen::Vector3d::Zero(), rpy);
    EXPECT_TRUE(testing::MatrixNear(RpyFromRotation(X.linear()), rpy, 1e-9));
  }
}

TEST(PoseTest, QuaternionSignStaysContinuousAcrossTheFlip) {
  // A full turn about z: the canonical (w >= 0) quaternion jumps at pi; the continuous one
  // does not.
  std::vector<Eigen::Isometry3d> path;
  constexpr int kSteps = 200;
  for (int k = 0; k <= kSteps; ++k) {
    path.push_back(IsometryFromXyzRpy(Eigen::Vector3d::Zero(), {0, 0, 2.0 * M_PI * k / kSteps}));
  }
  const auto continuous = ToContinuousPoseVectors(path);
  double max_step = 0.0, max_canonical_step = 0.0;
  for (int k = 1; k <= kSteps; ++k) {
    max_step = std::max(max_step,
                        (continuous[k].quaternion_wxyz - continuous[k - 1].quaternion_wxyz).norm());
    max_canonical_step = std::max(
        max_canonical_step,
        (ToPoseVector(path[k]).quaternion_wxyz - ToPoseVector(path[k - 1]).quaternion_wxyz).norm());
    // Same rotation either way.
    const Eigen::Vector4d& q = continuous[k].quaternion_wxyz;
    EXPECT_TRUE(testing::PoseNear(
        Eigen::Isometry3d(Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix()), path[k],
        kTol, 1e-9));
  }
  constexpr double kStepBound = 2.0 * M_PI / kSteps;  // |dq| <= dtheta / 2 * 2
  EXPECT_LT(max_step, kStepBound);
  EXPECT_GT(max_canonical_step, 1.9);  // the sign flip the continuous form removes
  EXPECT_LT(continuous.back().quaternion_wxyz[0], -0.99);  // ends at -1 after a full turn
}

}  // namespace
}  // namespace twincal::kinematics
