// SPDX-License-Identifier: MIT
// The parametric part's predictive variance for selection (parametric_posterior.h): its
// Jacobian against central differences of the prediction, the Kalman update against the batch
// posterior, the reuse of J when only Sigma changes, and ivr's integrated reduction against
// its definition.
#include "twincal/calib/parametric_posterior.h"

#include <gtest/gtest.h>

#include <random>

#include "parametric_test_util.h"
#include "twincal/kinematics/pose.h"

namespace twincal::calib {
namespace {

using testing::LoadDhArm;
using testing::RandomConfigurations;

constexpr double kStep = 1e-6;         // central-difference step (every unit)
constexpr double kJacobianTol = 1e-6;  // absolute, m per unit of the parameter
constexpr double kRelativeTol = 1e-9;  // a product with the same factors
// Kalman update against the batch posterior: both subtract nearly equal terms of a covariance
// whose entries span 10 orders of magnitude (prior-held against measured directions).
constexpr double kUpdateTol = 1e-4;

// A MAP estimate of the WAM with joint compliance, payload and backlash, from 30 position
// measurements of a perturbed arm.
ParametricEstimate Estimate(const kinematics::RobotModel& wam) {
  std::mt19937_64 rng(5);
  testing::SensorSetup sensor;
  sensor.position_only = true;
  sensor.sigma_position = 1e-5;
  const std::vector<Measurement> ms =
      testing::Measure(wam, RandomConfigurations(wam, 30, rng), sensor, rng);
  ParametricStepOptions step;
  step.use_priors = true;
  step.physics.joint_compliance = step.physics.payload = step.physics.backlash = true;
  step.estimate_X_meas_base = true;
  ParametricEstimate e = IdentifyParametric(wam, NominalEstimate(wam, step), ms, step);
  // Nonzero physical terms, so that their columns are exercised away from zero.
  const PhysicalLayout lay{wam.num_joints()};
  for (int j = 0; j < wam.num_joints(); ++j) {
    e.physics[lay.joint_compliance(j)] = 1e-5;
    e.physics[lay.backlash(j)] = 5e-4;
  }
  e.physics[lay.payload(0)] = 1.5;
  e.all_values.tail(lay.size()) = e.physics;
  return e;
}

// The configurations as the columns of one n x M matrix.
Eigen::MatrixXd Columns(const std::vector<Eigen::VectorXd>& qs) {
  Eigen::MatrixXd Q(qs.front().size(), static_cast<Eigen::Index>(qs.size()));
  for (size_t j = 0; j < qs.size(); ++j) Q.col(static_cast<Eigen::Index>(j)) = qs[j];
  return Q;
}

// The prediction with entry i of all_values moved by h.
Eigen::Vector3d Moved(ParametricEstimate e, int i, double h, const Eigen::VectorXd& q) {
  const int P = static_cast<int>(e.parameters.size());
  if (i < P) {
    e.parameters[i] += h;
    SetGeometricParameters(e.parameters, e.parameter_set, &e.model);
  } else if (i < P + 3) {
    e.X_meas_base.translation()[i - P] += h;
  } else if (i < P + 6) {
    Eigen::Vector3d w = kinematics::RotationLog(e.X_meas_base.linear());
    w[i - P - 3] += h;
    e.X_meas_base.linear() = kinematics::RotationExp(w);
  } else if (i < P + 9) {
    e.p_tool_marker[i - P - 6] += h;
  } else {
    e.physics[i - P - 9] += h;
  }
  return e.PredictMeasurement(q).translation();
}

TEST(ParametricPosterior, PredictionJacobianMatchesCentralDifferences) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const ParametricEstimate e = Estimate(wam);
  std::mt19937_64 rng(6);
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(wam, 3, rng);
  const Eigen::MatrixXd Q = Columns(qs);
  const Eigen::MatrixXd J = e.PredictionJacobians(Q, /*position_only=*/true);
  ASSERT_EQ(J.rows(), 9);
  ASSERT_EQ(J.cols(), e.all_values.size());
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < J.cols(); ++i) {
      const Eigen::Vector3d d =
          (Moved(e, i, kStep, qs[j]) - Moved(e, i, -kStep, qs[j])) / (2 * kStep);
      EXPECT_LT((J.block(3 * j, i, 3, 1) - d).cwiseAbs().maxCoeff(), kJacobianTol)
          << e.all_names[i] << " at configuration " << j;
    }
  }
}

TEST(ParametricPosterior, ObservationMatchesTheBatchPosterior) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const ParametricEstimate e = Estimate(wam);
  std::mt19937_64 rng(7);
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(wam, 4, rng);
  const Eigen::MatrixXd Q = Columns(qs);
  ParametricPosterior post;
  post.Reset(e, Q, 3);
  const Eigen::MatrixXd before = post.variance();
  Measurement m;
  m.q = qs[0];
  m.position_only = true;
  m.sigma_position = 1e-5;
  post.Observe(m);
  // Batch form: (Sigma^-1 + J^T R^-1 J)^-1 with J at the observed pose, on the other poses.
  const Eigen::MatrixXd J = e.PredictionJacobians(Q, true);
  const Eigen::MatrixXd J0 = J.topRows(3);
  const Eigen::MatrixXd S = e.covariance;
  const Eigen::MatrixXd G = J0 * S * J0.transpose() +
                            m.sigma_position * m.sigma_position * Eigen::MatrixXd::Identity(3, 3);
  const Eigen::MatrixXd S_post = S - S * J0.transpose() * G.inverse() * J0 * S;
  for (int j = 0; j < 4; ++j) {
    for (int r = 0; r < 3; ++r) {
      const Eigen::RowVectorXd row = J.row(3 * j + r);
      const double expected = row * S_post * row.transpose();
      EXPECT_NEAR(post.variance()(j, r), expected, kUpdateTol * before(j, r));
      EXPECT_LE(post.variance()(j, r), before(j, r) * (1 + kRelativeTol));
    }
  }
  // The observed pose itself ends below the sensor's variance per axis.
  EXPECT_LT(post.variance().row(0).maxCoeff(), m.sigma_position * m.sigma_position);
}

TEST(ParametricPosterior, ResetKeepsJacobiansWhenOnlyTheCovarianceChanges) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  ParametricEstimate e = Estimate(wam);
  std::mt19937_64 rng(8);
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(wam, 5, rng);
  const Eigen::MatrixXd Q = Columns(qs);
  ParametricPosterior post;
  post.Reset(e, Q, 3);
  const Eigen::MatrixXd v1 = post.variance();
  e.covariance *= 2.0;
  post.Reset(e, Q, 3);
  EXPECT_TRUE(post.variance().isApprox(2.0 * v1, kRelativeTol));
  // An estimate without covariance (not identified yet) gives zero variance.
  ParametricEstimate none = NominalEstimate(wam, ParametricStepOptions{});
  post.Reset(none, Q, 3);
  EXPECT_TRUE(post.empty());
  EXPECT_EQ(post.variance().rows(), 5);
  EXPECT_EQ(post.variance().maxCoeff(), 0.0);
}


// The integrated reduction of candidate x against its definition: condition Sigma on a
// measurement at x with noise D_x (the Kalman step), then sum the drop of the weighted
// variance over the reference set.
TEST(ParametricPosterior, IntegratedReductionIsTheDropOfTheReferenceVariance) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const ParametricEstimate e = Estimate(wam);
  std::mt19937_64 rng(9);
  const Eigen::MatrixXd C = Columns(RandomConfigurations(wam, 6, rng));  // candidates
  const Eigen::MatrixXd R = Columns(RandomConfigurations(wam, 4, rng));  // reference
  ParametricPosterior post;
  post.Reset(e, C, 3);
  const Eigen::Vector3d weights(1.0 / 4e-6, 1.0 / 9e-6, 1.0 / 1e-6);  // 1 / s_o^2
  Eigen::MatrixXd other(6, 3);
  for (int i = 0; i < 6; ++i) other.row(i) = Eigen::RowVector3d(1e-10, 2e-10, 4e-10) * (i + 1);
  const Eigen::VectorXd got = post.IntegratedReduction(R, weights, other);
  const Eigen::MatrixXd Jc = e.PredictionJacobians(C, true);
  const Eigen::MatrixXd Jr = e.PredictionJacobians(R, true);
  const Eigen::MatrixXd& S = e.covariance;
  auto weighted_variance = [&](const Eigen::MatrixXd& Sigma) {
    double sum = 0;
    for (int r = 0; r < 4; ++r) {
      const Eigen::MatrixXd J = Jr.middleRows(3 * r, 3);
      sum += (weights.asDiagonal() * (J * Sigma * J.transpose())).trace();
    }
    return sum / 4;
  };
  const double before = weighted_variance(S);
  for (int i = 0; i < 6; ++i) {
    const Eigen::MatrixXd Jx = Jc.middleRows(3 * i, 3);
    Eigen::MatrixXd Sx = Jx * S * Jx.transpose();
    Sx.diagonal() += other.row(i).transpose();
    const Eigen::MatrixXd S_post = S - S * Jx.transpose() * Sx.inverse() * Jx * S;
    const double expected = before - weighted_variance(S_post);
    EXPECT_NEAR(got[i], expected, kUpdateTol * expected) << "candidate " << i;
    EXPECT_GT(got[i], 0.0);
  }
  // More noise at a candidate, less to learn there.
  Eigen::MatrixXd noisier = other;
  noisier.row(2) *= 100.0;
  EXPECT_LT(post.IntegratedReduction(R, weights, noisier)[2], got[2]);
  // Without a covariance there is nothing to reduce.
  post.Reset(NominalEstimate(wam, ParametricStepOptions{}), C, 3);
  EXPECT_EQ(post.IntegratedReduction(R, weights, other).maxCoeff(), 0.0);
}

}  // namespace
}  // namespace twincal::calib
