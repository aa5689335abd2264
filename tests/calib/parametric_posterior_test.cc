// SPDX-License-Identifier: MIT
// The parametric part's predictive variance for selection (parametric_posterior.h): its
// Jacobian against central differences of the prediction, the Kalman update against the batch
// posterior, the reuse of J when only Sigma changes, and ivr's integrated reduction against
// its definition.
#include "twincal/calib/parametric_posterior.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "parametric_test_util.h"
#include "twincal/calib/physical_model.h"
#include "twincal/calib/pool_posterior.h"
#include "twincal/calib/residual_model.h"
#include "twincal/calib/strategy.h"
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
// A batch conditioned on its picks leaves at most this fraction of the variance that three
// copies of one pose leave (IvrBatchConditionsOnEachPick: 0.63 on the parametric model and
// 0.69 on the hybrid with g++, 0.69 and 0.82 in the clang sanitizer build; 1.0 on both with
// the conditioning removed).
constexpr double kBatchGain = 0.9;

// A position-only sensor with noise sigma (m) per axis.
testing::SensorSetup PositionSensor(double sigma) {
  testing::SensorSetup sensor;
  sensor.position_only = true;
  sensor.sigma_position = sigma;
  return sensor;
}

// A MAP estimate of the WAM with joint compliance, payload and backlash, from 30 position
// measurements of a perturbed arm.
ParametricEstimate Estimate(const kinematics::RobotModel& wam) {
  std::mt19937_64 rng(5);
  const testing::SensorSetup sensor = PositionSensor(1e-5);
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

// ivr over a given reference set (n x R configurations, rad).
StrategyOptions IvrOptions(const Eigen::MatrixXd& reference) {
  StrategyOptions so;
  so.name = "ivr";
  so.ivr.reference = reference;
  return so;
}

// A residual model of the position outputs.
ResidualModelOptions PositionResiduals() {
  ResidualModelOptions ro;
  ro.outputs = ResidualOutputs::kPosition;
  return ro;
}

// What ivr sees with a parametric part: the whole posterior of `post` over the candidates C,
// the model a hybrid (or, with parametric_only, a parametric one), a sensor of noise sigma (m).
SelectionContext IvrContext(const ResidualModel& model, const PoolPosterior& pool,
                            const Eigen::MatrixXd& C, const std::vector<bool>& taken,
                            const ParametricPosterior& post, bool parametric_only, double sigma) {
  SelectionContext ctx;
  ctx.model = &model;
  ctx.posterior = &pool;
  ctx.pool = &C;
  ctx.taken = &taken;
  ctx.extra_variance = &post.variance();
  ctx.parametric = &post;
  ctx.parametric_only = parametric_only;
  ctx.noise_variance = Eigen::Vector3d::Constant(sigma * sigma);
  return ctx;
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

// Near a backlash switch (a gravity torque within its spread of zero) the selection's J sees
// that the side is uncertain: the position variance there grows by the play's share; far from
// every switch J is the MAP prediction's.
TEST(ParametricPosterior, SideUncertaintyNearABacklashSwitch) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  ParametricEstimate e = Estimate(wam);
  const int P = static_cast<int>(e.parameters.size());
  const PhysicalLayout lay{7};
  const int payload = P + 9 + lay.payload(0);
  for (int j : {0, 4, 5, 6}) {  // not there, not estimated
    e.physics[lay.backlash(j)] = 0.0;
    e.covariance.row(P + 9 + lay.backlash(j)).setZero();
    e.covariance.col(P + 9 + lay.backlash(j)).setZero();
  }
  e.all_values.tail(lay.size()) = e.physics;
  const Eigen::Matrix4d S_pi = e.covariance.block<4, 4>(payload, payload);
  std::mt19937_64 rng(10);
  // Joint 2's torque relative to its spread, over random poses: keep the nearest to a switch
  // and the farthest from any. Play on joints 2 to 4 only, as on scenarios/wam7_real.yaml.
  const BeamGeometry beams = BeamGeometry::Of(e.load_model);
  double near_z = 1e300, far_z = 0;
  Eigen::VectorXd q_near, q_far;
  for (const Eigen::VectorXd& q : RandomConfigurations(wam, 400, rng)) {
    const PoseLoads loads = ComputeLoads(e.load_model, beams, q, e.gravity_base, nullptr, &wam);
    const Eigen::VectorXd sd = TorqueStddev(loads, S_pi);
    const Eigen::VectorXd tau = loads.tau0 + loads.A_tau * e.physics.segment<4>(lay.payload(0));
    const double z = std::abs(tau[1]) / sd[1];
    double z_min = 1e300;
    for (int j = 1; j < 4; ++j) z_min = std::min(z_min, std::abs(tau[j]) / sd[j]);
    // Near: within the spread, but outside the MAP side's own rounding (where its tanh is flat).
    if (z < near_z && std::abs(tau[1]) > 5 * kBacklashTorqueScale) near_z = z, q_near = q;
    if (z_min > far_z) far_z = z_min, q_far = q;
  }
  ASSERT_LT(near_z, 0.5);
  ASSERT_GT(far_z, 8.0);
  const Eigen::MatrixXd Q = Columns({q_near, q_far});
  const Eigen::MatrixXd J_map = e.PredictionJacobians(Q, true, false);
  const Eigen::MatrixXd J_mean = e.PredictionJacobians(Q, true, true);
  auto trace = [&](const Eigen::MatrixXd& J, int j) {
    const Eigen::MatrixXd Jj = J.middleRows(3 * j, 3);
    return (Jj * e.covariance * Jj.transpose()).trace();
  };
  // The side's variance 4 phi(z)^2 (linearised) times the play's effect (beta J_2)^2, up to
  // the payload's correlations with the other terms.
  const int beta2 = P + 9 + lay.backlash(1);
  const PoseLoads loads = ComputeLoads(e.load_model, beams, q_near, e.gravity_base, nullptr, &wam);
  const double side = std::tanh(
      (loads.tau0 + loads.A_tau * e.physics.segment<4>(lay.payload(0)))[1] / kBacklashTorqueScale);
  const double lever = J_map.block(0, beta2, 3, 1).norm() / std::abs(side);  // |J_2|, m/rad
  const double phi = std::exp(-0.5 * near_z * near_z) / std::sqrt(2 * std::numbers::pi);
  const double expected = std::pow(e.physics[lay.backlash(1)] * lever * 2 * phi, 2);
  const double grown = trace(J_mean, 0) - trace(J_map, 0);
  EXPECT_GT(grown, 0.5 * expected);
  EXPECT_LT(grown, 2.0 * expected);
  EXPECT_GT(trace(J_mean, 0), 10 * trace(J_map, 0));
  EXPECT_NEAR(trace(J_mean, 1), trace(J_map, 1), kRelativeTol * trace(J_map, 1));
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
  const Eigen::MatrixXd J = e.PredictionJacobians(Q, true, /*expected_side=*/true);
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
  const Eigen::MatrixXd Jc = e.PredictionJacobians(C, true, /*expected_side=*/true);
  const Eigen::MatrixXd Jr = e.PredictionJacobians(R, true, /*expected_side=*/true);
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

// ivr on a parametric model (SelectionContext::parametric_only): the GP plays no part in the
// prediction, so it plays none in the score. The acquisition is the drop of the parametric
// reference variance a measurement with the sensor's noise would bring, in units of that noise,
// whatever the GP has learnt.
TEST(ParametricPosterior, IvrOnAParametricModelScoresTheParametricReductionAlone) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const ParametricEstimate e = Estimate(wam);
  constexpr double kSigma = 1e-5;  // m, the sensor's
  std::mt19937_64 rng(11);
  const Eigen::MatrixXd C = Columns(RandomConfigurations(wam, 12, rng));  // candidates
  const StrategyOptions so = IvrOptions(Columns(RandomConfigurations(wam, 5, rng)));
  ParametricPosterior post;
  post.Reset(e, C, 3);
  const ResidualModelOptions ro = PositionResiduals();
  const testing::SensorSetup sensor = PositionSensor(kSigma);
  const std::vector<Measurement> ms =
      testing::Measure(wam, RandomConfigurations(wam, 20, rng), sensor, rng);
  std::vector<bool> taken(C.cols(), false);
  auto scores = [&](int num_measurements, bool parametric_only) {
    ResidualModel model(wam, ro);
    for (int i = 0; i < num_measurements; ++i) model.Add(ms[i]);
    PoolPosterior pool(C);
    EXPECT_TRUE(pool.Update(*model.gp()).ok);
    const SelectionContext ctx = IvrContext(model, pool, C, taken, post, parametric_only, kSigma);
    return *MakeStrategy(so)->Acquisition(ctx);
  };
  const Eigen::VectorXd few = scores(4, true), more = scores(20, true);
  EXPECT_TRUE(few.isApprox(more, kRelativeTol));
  const Eigen::MatrixXd other = Eigen::MatrixXd::Constant(12, 3, kSigma * kSigma);
  const Eigen::VectorXd expected = post.IntegratedReduction(
      so.ivr.reference, Eigen::Vector3d::Constant(1.0 / (kSigma * kSigma)), other);
  EXPECT_TRUE(few.isApprox(expected, kRelativeTol));
  // A hybrid's score counts the GP's variance and reduction: not the same.
  EXPECT_FALSE(scores(4, false).isApprox(few, 1e-3));
}

// A batch of ivr picks on the whole posterior (ctx.parametric): the first is the single pick,
// and each later one is scored after the parametric posterior (and, for a hybrid, the GP) has
// been conditioned on the earlier ones. With every configuration offered three times, the
// single-pick ranking puts three copies of one pose first; the batch leaves less parametric
// variance over the reference set, and on a parametric model takes three distinct poses.
TEST(ParametricPosterior, IvrBatchConditionsOnEachPick) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const ParametricEstimate e = Estimate(wam);
  constexpr double kSigma = 1e-5;  // m, the sensor's
  constexpr int kBases = 8, kCopies = 3, kBatch = 3;
  constexpr double kCopyOffset = 1e-6;  // rad between copies of a pose
  std::mt19937_64 rng(13);
  const Eigen::MatrixXd bases = Columns(RandomConfigurations(wam, kBases, rng));
  Eigen::MatrixXd C(bases.rows(), kBases * kCopies);  // candidate c is a copy of base c / kCopies
  for (int c = 0; c < C.cols(); ++c) {
    C.col(c) = bases.col(c / kCopies).array() + kCopyOffset * (c % kCopies);
  }
  const StrategyOptions so = IvrOptions(Columns(RandomConfigurations(wam, 5, rng)));
  ParametricPosterior post;
  post.Reset(e, C, 3);
  const ResidualModelOptions ro = PositionResiduals();
  const testing::SensorSetup sensor = PositionSensor(kSigma);
  // The GP has measured every base pose, so that its share of the hybrid's score is small and
  // the batch is decided by the parametric part, whose conditioning the test is about.
  std::vector<Eigen::VectorXd> measured = RandomConfigurations(wam, 6, rng);
  for (int b = 0; b < kBases; ++b) measured.push_back(bases.col(b));
  ResidualModel model(wam, ro);
  for (const Measurement& m : testing::Measure(wam, measured, sensor, rng)) model.Add(m);
  PoolPosterior pool(C);
  ASSERT_TRUE(pool.Update(*model.gp()).ok);
  std::vector<bool> taken(C.cols(), false);
  // What is left of the parametric variance over the reference set after measuring `picks`,
  // in units of the sensor's variance.
  auto left_after = [&](const std::vector<int>& picks) {
    ParametricPosterior ref;
    ref.Reset(e, so.ivr.reference, 3);
    Measurement m;
    m.position_only = true;
    m.sigma_position = kSigma;
    for (int j : picks) {
      m.q = C.col(j);
      ref.Observe(m);
    }
    return ref.variance().sum() / (kSigma * kSigma);
  };
  for (bool parametric_only : {true, false}) {
    SCOPED_TRACE(parametric_only ? "parametric model" : "hybrid model");
    const SelectionContext ctx = IvrContext(model, pool, C, taken, post, parametric_only, kSigma);
    const Eigen::VectorXd score = *MakeStrategy(so)->Acquisition(ctx);
    std::vector<int> top(C.cols());
    for (int c = 0; c < C.cols(); ++c) top[c] = c;
    std::sort(top.begin(), top.end(), [&](int a, int b) { return score[a] > score[b]; });
    top.resize(kBatch);
    // The design of the test: the single-pick ranking's best three are copies of one pose.
    ASSERT_EQ(top[0] / kCopies, top[kBatch - 1] / kCopies);
    const std::vector<int> batch = MakeStrategy(so)->Select(ctx, kBatch);
    ASSERT_EQ(batch.size(), static_cast<size_t>(kBatch));
    EXPECT_EQ(batch[0], MakeStrategy(so)->Select(ctx, 1).at(0));
    EXPECT_EQ(batch[0], top[0]);
    EXPECT_LT(left_after(batch), kBatchGain * left_after(top));
    if (!parametric_only) continue;  // a GP with a large noise estimate may repeat a pose
    std::vector<int> poses;
    for (int j : batch) poses.push_back(j / kCopies);
    std::sort(poses.begin(), poses.end());
    EXPECT_EQ(std::unique(poses.begin(), poses.end()) - poses.begin(), kBatch);
  }
}

}  // namespace
}  // namespace twincal::calib
