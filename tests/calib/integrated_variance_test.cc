// SPDX-License-Identifier: MIT
#include "twincal/calib/integrated_variance.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "test_data.h"
#include "twincal/calib/strategy.h"

namespace twincal::calib {
namespace {

// Scores and cross-covariances are O(1) in normalised units; these bound rounding only.
constexpr double kTolScore = 1e-10;        // IVR against a brute-force recomputation
constexpr double kTolIncremental = 1e-10;  // rank-one updated cross-covariance vs a rebuild
constexpr double kTolDense = 1e-9;         // IVR with an extra term vs dense conditioning
constexpr std::uint64_t kSeed = 23;

using testing::SmoothTargets;
using testing::UniformInputs;

MultiOutputGp FittedGp(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, bool shared,
                       double lengthscale) {
  MultiOutputGpOptions opt;
  opt.shared_kernel = shared;
  Kernel k = Kernel::SquaredExponential(static_cast<int>(X.rows()));
  k.SetLengthscale(lengthscale);
  k.SetNoiseStd(0.05);
  MultiOutputGp gp(k, static_cast<int>(Y.cols()), opt);
  EXPECT_TRUE(gp.Fit(X, Y).ok);
  return gp;
}

// Sum over the reference set of the latent variance (normalised units), every output.
double IntegratedVarianceOf(const MultiOutputGp& gp, const Eigen::MatrixXd& reference) {
  const MultiOutputPrediction p = gp.Predict(reference);
  double sum = 0.0;
  for (int o = 0; o < gp.num_outputs(); ++o) {
    const double s = gp.normalizer().scale(o);
    sum += p.variance.col(o).sum() / (s * s);
  }
  return sum;
}

TEST(IntegratedVarianceTest, OneDimensionalScoresEqualBruteForceReduction) {
  std::mt19937_64 rng(kSeed);
  // Data on the right half of [-1.5, 1.5], the reference set on [-1, -0.2]: the best
  // candidate must reduce the variance there, not merely have a large variance itself.
  const Eigen::MatrixXd X = (UniformInputs(1, 6, rng).array() * 0.5 + 0.75).matrix();
  const Eigen::MatrixXd Y = SmoothTargets(X, 1, 1e-4, rng);
  const Eigen::MatrixXd pool = Eigen::RowVectorXd::LinSpaced(61, -1.5, 1.5);
  const Eigen::MatrixXd reference = Eigen::RowVectorXd::LinSpaced(25, -1.0, -0.2);
  const MultiOutputGp gp = FittedGp(X, Y, false, 0.4);
  PoolPosterior posterior(pool);
  ASSERT_TRUE(posterior.Update(gp).ok);
  IntegratedVariance ivr(reference);
  EXPECT_TRUE(ivr.Sync(gp, posterior).rebuilt);
  const Eigen::VectorXd score = ivr.Scores(gp, posterior);

  const double before = IntegratedVarianceOf(gp, reference);
  Eigen::VectorXd brute(pool.cols());
  for (Eigen::Index j = 0; j < pool.cols(); ++j) {
    MultiOutputGp with = gp;
    ASSERT_TRUE(with.Add(pool.col(j), Eigen::VectorXd::Constant(1, 0.123)).ok);
    brute[j] = (before - IntegratedVarianceOf(with, reference)) / reference.cols();
  }
  EXPECT_LE((score - brute).cwiseAbs().maxCoeff(), kTolScore);
  Eigen::Index best, best_brute;
  score.maxCoeff(&best);
  brute.maxCoeff(&best_brute);
  EXPECT_EQ(best, best_brute);
  // The reference set decides: the pick is near it, while the largest posterior variance is
  // at the far left face of the box.
  EXPECT_GT(pool(0, best), -1.1);
  EXPECT_LT(pool(0, best), -0.1);
  Eigen::Index most_uncertain;
  posterior.variance().col(0).maxCoeff(&most_uncertain);
  EXPECT_LT(pool(0, most_uncertain), -1.3);

  const std::vector<bool> none(pool.cols(), false);
  EXPECT_EQ(ivr.SelectBatch(gp, posterior, none, 1), std::vector<int>{static_cast<int>(best)});
}

class IntegratedVarianceLayout : public ::testing::TestWithParam<bool> {};

TEST_P(IntegratedVarianceLayout, IncrementalCrossCovarianceEqualsRebuild) {
  const bool shared = GetParam();
  std::mt19937_64 rng(kSeed + 1);
  constexpr int kDim = 4, kOutputs = 3, kN0 = 10, kAdds = 25, kPool = 300, kRef = 40;
  const Eigen::MatrixXd X = UniformInputs(kDim, kN0 + kAdds, rng);
  const Eigen::MatrixXd Y = SmoothTargets(X, kOutputs, 1e-4, rng);
  const Eigen::MatrixXd pool = UniformInputs(kDim, kPool, rng);
  const Eigen::MatrixXd reference = UniformInputs(kDim, kRef, rng);
  MultiOutputGp gp = FittedGp(X.leftCols(kN0), Y.topRows(kN0), shared, 1.2);
  PoolPosterior posterior(pool);
  posterior.Update(gp);
  IntegratedVariance ivr(reference);
  EXPECT_TRUE(ivr.Sync(gp, posterior).rebuilt);
  for (int j = kN0; j < kN0 + kAdds; ++j) {
    ASSERT_TRUE(gp.Add(X.col(j), Y.row(j).transpose()).ok);
    ASSERT_FALSE(posterior.Update(gp).rebuilt);
    EXPECT_FALSE(ivr.Sync(gp, posterior).rebuilt);
  }
  // Grown pool: only the new columns are computed.
  posterior.AddCandidates(UniformInputs(kDim, 17, rng), gp);
  EXPECT_FALSE(ivr.Sync(gp, posterior).rebuilt);

  IntegratedVariance fresh(reference);
  EXPECT_TRUE(fresh.Sync(gp, posterior).rebuilt);
  ASSERT_EQ(gp.num_groups(), shared ? 1 : kOutputs);
  for (int g = 0; g < gp.num_groups(); ++g) {
    ASSERT_EQ(ivr.cross(g).cols(), kPool + 17);
    EXPECT_LE((ivr.cross(g) - fresh.cross(g)).cwiseAbs().maxCoeff(), kTolIncremental) << g;
  }
  EXPECT_LE((ivr.Scores(gp, posterior) - fresh.Scores(gp, posterior)).cwiseAbs().maxCoeff(),
            kTolIncremental);
}

TEST_P(IntegratedVarianceLayout, BatchFantasyEqualsSequentialSelection) {
  const bool shared = GetParam();
  std::mt19937_64 rng(kSeed + 2);
  constexpr int kDim = 3, kOutputs = 2, kN0 = 8, kPool = 400, kRef = 60, kBatch = 6;
  const Eigen::MatrixXd X = UniformInputs(kDim, kN0, rng);
  const Eigen::MatrixXd Y = SmoothTargets(X, kOutputs, 1e-4, rng);
  const Eigen::MatrixXd pool = UniformInputs(kDim, kPool, rng);
  const Eigen::MatrixXd reference = UniformInputs(kDim, kRef, rng);
  MultiOutputGp gp = FittedGp(X, Y, shared, 0.9);
  PoolPosterior posterior(pool);
  posterior.Update(gp);
  IntegratedVariance ivr(reference);
  ivr.Sync(gp, posterior);
  std::vector<bool> taken(kPool, false);
  taken[5] = taken[17] = true;
  const std::vector<int> batch = ivr.SelectBatch(gp, posterior, taken, kBatch);
  ASSERT_EQ(batch.size(), static_cast<size_t>(kBatch));

  // Sequentially, with real observations (any value: the variance ignores it) and the same
  // hyperparameters.
  std::vector<int> sequential;
  for (int step = 0; step < kBatch; ++step) {
    const std::vector<int> pick = ivr.SelectBatch(gp, posterior, taken, 1);
    ASSERT_EQ(pick.size(), 1u);
    sequential.push_back(pick[0]);
    taken[pick[0]] = true;
    ASSERT_TRUE(gp.Add(pool.col(pick[0]), Eigen::VectorXd::Constant(kOutputs, 1e-3 * step)).ok);
    posterior.Update(gp);
    ivr.Sync(gp, posterior);
  }
  EXPECT_EQ(batch, sequential);
}

INSTANTIATE_TEST_SUITE_P(SharedKernel, IntegratedVarianceLayout, ::testing::Bool());

// With an extra covariance (a bias term of variance c0 and a linear term in q_0), scores and
// batch picks equal greedy conditioning of the dense joint covariance of [R, C].
TEST(IntegratedVarianceTest, ExtraCovarianceMatchesDenseConditioning) {
  std::mt19937_64 rng(kSeed + 3);
  constexpr int kDim = 2, kN = 7, kPool = 80, kRef = 30, kBatch = 4;
  constexpr double kBias = 0.3, kSlope = 0.2;
  const Eigen::MatrixXd X = UniformInputs(kDim, kN, rng);
  const Eigen::MatrixXd Y = SmoothTargets(X, 1, 1e-4, rng);
  const Eigen::MatrixXd pool = UniformInputs(kDim, kPool, rng);
  const Eigen::MatrixXd reference = UniformInputs(kDim, kRef, rng);
  const MultiOutputGp gp = FittedGp(X, Y, false, 0.7);
  auto extra_dense = [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    return (Eigen::MatrixXd::Constant(a.cols(), b.cols(), kBias) +
            kSlope * a.row(0).transpose() * b.row(0))
        .eval();
  };
  ExtraCovarianceFn extra = [&](int, const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    ExtraCovariance e;
    e.cross = extra_dense(a, b);
    e.variance = (kBias + kSlope * b.row(0).array().square()).matrix().transpose();
    return e;
  };
  PoolPosterior posterior(pool);
  posterior.Update(gp);
  IntegratedVariance ivr(reference, extra);
  ivr.Sync(gp, posterior);

  // Dense: GP posterior covariance over Z = [R, C] in normalised units, plus the extra term.
  Eigen::MatrixXd Z(kDim, kRef + kPool);
  Z << reference, pool;
  const Kernel& k = gp.group(0).kernel();
  const double noise = gp.group(0).diagonal_offset();
  Eigen::MatrixXd Kxx = k.Cross(X, X);
  Kxx.diagonal().array() += noise;
  const Eigen::MatrixXd Kxz = k.Cross(X, Z);
  Eigen::MatrixXd S = k.Cross(Z, Z) - Kxz.transpose() * Eigen::LLT<Eigen::MatrixXd>(Kxx).solve(Kxz) +
                      extra_dense(Z, Z);
  auto dense_scores = [&](const Eigen::MatrixXd& cov) {
    Eigen::VectorXd sc(kPool);
    for (int c = 0; c < kPool; ++c)
      sc[c] = cov.block(0, kRef + c, kRef, 1).squaredNorm() / (cov(kRef + c, kRef + c) + noise) / kRef;
    return sc;
  };
  EXPECT_LE((ivr.Scores(gp, posterior) - dense_scores(S)).cwiseAbs().maxCoeff(), kTolDense);

  std::vector<int> dense_picks;
  std::vector<bool> mask(kPool, false);
  for (int step = 0; step < kBatch; ++step) {
    const Eigen::VectorXd sc = dense_scores(S);
    int best = -1;
    for (int c = 0; c < kPool; ++c)
      if (!mask[c] && (best < 0 || sc[c] > sc[best])) best = c;
    dense_picks.push_back(best);
    mask[best] = true;
    const Eigen::VectorXd col = S.col(kRef + best);
    S -= col * col.transpose() / (S(kRef + best, kRef + best) + noise);
  }
  const std::vector<bool> none(kPool, false);
  EXPECT_EQ(ivr.SelectBatch(gp, posterior, none, kBatch), dense_picks);
}

TEST(IntegratedVarianceTest, StaleOrMismatchedPoolIsRefused) {
  std::mt19937_64 rng(kSeed + 4);
  const Eigen::MatrixXd X = UniformInputs(2, 5, rng);
  MultiOutputGp gp = FittedGp(X, SmoothTargets(X, 1, 0.0, rng), false, 1.0);
  PoolPosterior posterior(UniformInputs(2, 20, rng));
  posterior.Update(gp);
  IntegratedVariance wrong_dim(UniformInputs(3, 4, rng));
  EXPECT_THROW(wrong_dim.Sync(gp, posterior), std::logic_error);
  IntegratedVariance ivr(UniformInputs(2, 4, rng));
  gp.Add(UniformInputs(2, 1, rng).col(0), Eigen::VectorXd::Zero(1));  // pool not updated
  EXPECT_THROW(ivr.Sync(gp, posterior), std::logic_error);
}

TEST(IvrReferenceSetTest, DrawnFromThePoolTheBoxOrGiven) {
  std::mt19937_64 rng(kSeed + 5);
  const Eigen::MatrixXd pool = UniformInputs(3, 500, rng);
  StrategyOptions o;
  o.name = "ivr";
  o.ivr.reference_size = 64;
  const Eigen::MatrixXd from_pool = IvrReferenceSet(o, pool);
  ASSERT_EQ(from_pool.cols(), 64);
  std::vector<int> found;
  for (Eigen::Index j = 0; j < from_pool.cols(); ++j) {
    int idx = -1;
    for (Eigen::Index i = 0; i < pool.cols(); ++i)
      if (pool.col(i) == from_pool.col(j)) idx = static_cast<int>(i);
    ASSERT_GE(idx, 0) << "reference point " << j << " is not a pool candidate";
    EXPECT_EQ(std::count(found.begin(), found.end(), idx), 0) << "drawn twice";
    found.push_back(idx);
  }
  EXPECT_EQ(IvrReferenceSet(o, pool), from_pool);  // seeded
  o.seed = 2;
  EXPECT_NE(IvrReferenceSet(o, pool), from_pool);

  o.ivr.box.resize(3, 2);
  o.ivr.box << 0.1, 0.2, -1.0, 1.0, 2.0, 2.0;
  const Eigen::MatrixXd in_box = IvrReferenceSet(o, pool);
  ASSERT_EQ(in_box.cols(), 64);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(in_box.row(i).minCoeff(), o.ivr.box(i, 0));
    EXPECT_LE(in_box.row(i).maxCoeff(), o.ivr.box(i, 1));
  }
  o.ivr.reference = pool.leftCols(7);
  EXPECT_EQ(IvrReferenceSet(o, pool), pool.leftCols(7));
  o.ivr.reference = UniformInputs(2, 7, rng);
  EXPECT_THROW(IvrReferenceSet(o, pool), std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
