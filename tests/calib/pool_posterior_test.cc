// SPDX-License-Identifier: MIT
#include "twincal/calib/pool_posterior.h"

#include <gtest/gtest.h>

#include <random>

#include "test_data.h"
#include "twincal/calib/multi_output_gp.h"

namespace twincal::calib {
namespace {

constexpr double kTolPool = 1e-9;       // output units (mean) and units^2 (variance), float64
constexpr double kTolPoolFloat = 1e-5;  // relative to the prior std / variance, float32
constexpr std::uint64_t kSeed = 11;
constexpr int kDim = 6, kOutputs = 7, kN0 = 30, kAdds = 40, kPool = 700;

using testing::SmoothTargets;
using testing::UniformInputs;

struct Fixture {
  Eigen::MatrixXd X, Y, pool;
};

Fixture MakeData() {
  std::mt19937_64 rng(kSeed);
  Fixture f;
  f.X = UniformInputs(kDim, kN0 + kAdds, rng);
  f.Y = SmoothTargets(f.X, kOutputs, 1e-5, rng);
  f.pool = UniformInputs(kDim, kPool, rng);
  return f;
}

void ExpectMatchesDirect(const PoolPosterior& pool, const MultiOutputGp& gp, double tol_mean,
                         double tol_var) {
  const MultiOutputPrediction direct = gp.Predict(pool.candidates());
  EXPECT_LE((pool.mean() - direct.mean).cwiseAbs().maxCoeff(), tol_mean);
  EXPECT_LE((pool.variance() - direct.variance).cwiseAbs().maxCoeff(), tol_var);
}

// A Matern 5/2 ARD GP on the fixture's first kN0 points, per-output or shared kernel.
MultiOutputGp FittedGp(const Fixture& f, bool shared) {
  MultiOutputGpOptions opt;
  opt.shared_kernel = shared;
  Kernel k = Kernel::Matern52(kDim, true);
  k.SetLengthscale(1.1);
  MultiOutputGp gp(k, kOutputs, opt);
  EXPECT_TRUE(gp.Fit(f.X.leftCols(kN0), f.Y.topRows(kN0)).ok);
  return gp;
}

class PoolPosteriorTest : public ::testing::TestWithParam<std::tuple<bool, int>> {};

TEST_P(PoolPosteriorTest, IncrementalUpdatesEqualDirectPrediction) {
  const auto [shared, threads] = GetParam();
  const Fixture f = MakeData();
  MultiOutputGp gp = FittedGp(f, shared);
  PoolPosteriorOptions popt;
  popt.num_threads = threads;
  PoolPosterior pool(f.pool, popt);
  EXPECT_TRUE(pool.Update(gp).rebuilt);
  ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);
  for (int j = kN0; j < kN0 + kAdds; ++j) {
    ASSERT_TRUE(gp.Add(f.X.col(j), f.Y.row(j).transpose()).ok);
    const PoolUpdateReport r = pool.Update(gp);
    ASSERT_TRUE(r.ok);
    EXPECT_FALSE(r.rebuilt);
  }
  EXPECT_EQ(pool.size(), kN0 + kAdds);
  ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);

  // New hyperparameters: the pool notices and rebuilds.
  std::vector<Kernel> kernels;
  for (int g = 0; g < gp.num_groups(); ++g) {
    Kernel kg = gp.group(g).kernel();
    kg.SetLengthscale(0.8 + 0.1 * g);
    kernels.push_back(kg);
  }
  ASSERT_TRUE(gp.SetKernels(kernels).ok);
  EXPECT_TRUE(pool.Update(gp).rebuilt);
  ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);
}

// New targets for the same inputs (a new normalisation, the hybrid's new base model) keep the
// factor, so the pool keeps V and recomputes only mean and variance; an append in the same
// step follows; new hyperparameters for one group rebuild that group alone.
TEST_P(PoolPosteriorTest, NewTargetsAndOneNewKernelReuseV) {
  const auto [shared, threads] = GetParam();
  const Fixture f = MakeData();
  MultiOutputGp gp = FittedGp(f, shared);
  PoolPosteriorOptions popt;
  popt.num_threads = threads;
  PoolPosterior pool(f.pool, popt);
  ASSERT_TRUE(pool.Update(gp).rebuilt);
  const Eigen::VectorXd v_before = pool.VRow(0, kN0 - 1);

  // Targets scaled and shifted (other normaliser, other beta), same inputs.
  const Eigen::MatrixXd Y2 = (3.0 * f.Y.array() + 1e-3).matrix();
  gp.SetTargets(Y2.topRows(kN0));
  PoolUpdateReport r = pool.Update(gp);
  ASSERT_TRUE(r.ok);
  EXPECT_FALSE(r.rebuilt);
  EXPECT_EQ((pool.VRow(0, kN0 - 1) - v_before).cwiseAbs().maxCoeff(), 0.0);
  ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);

  // An append, then new targets for all N + 1 rows, then one update.
  ASSERT_TRUE(gp.Add(f.X.col(kN0), Y2.row(kN0).transpose()).ok);
  gp.SetTargets(f.Y.topRows(kN0 + 1));
  r = pool.Update(gp);
  EXPECT_FALSE(r.rebuilt);
  EXPECT_EQ(pool.size(), kN0 + 1);
  ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);

  // The same kernels again: nothing to refactorise, nothing to rebuild.
  std::vector<Kernel> kernels;
  for (int g = 0; g < gp.num_groups(); ++g) kernels.push_back(gp.group(g).kernel());
  const std::uint64_t version = gp.factor_version();
  ASSERT_TRUE(gp.SetKernels(kernels).ok);
  EXPECT_EQ(gp.factor_version(), version);
  EXPECT_FALSE(pool.Update(gp).rebuilt);

  // A new kernel for the last group only: that group is rebuilt, the others keep V.
  kernels.back().SetLengthscale(0.7);
  ASSERT_TRUE(gp.SetKernels(kernels).ok);
  const Eigen::VectorXd v0 = pool.VRow(0, kN0);
  EXPECT_TRUE(pool.Update(gp).rebuilt);
  if (gp.num_groups() > 1) {
    EXPECT_EQ((pool.VRow(0, kN0) - v0).cwiseAbs().maxCoeff(), 0.0);
  }
  ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);
}

INSTANTIATE_TEST_SUITE_P(Layouts, PoolPosteriorTest,
                         ::testing::Combine(::testing::Bool(), ::testing::Values(1, 2)));

TEST(PoolPosteriorFloatTest, Float32StorageStaysClose) {
  const Fixture f = MakeData();
  MultiOutputGp gp(Kernel::SquaredExponential(kDim), kOutputs);
  ASSERT_TRUE(gp.Fit(f.X.leftCols(kN0), f.Y.topRows(kN0)).ok);
  PoolPosteriorOptions popt;
  popt.storage = PoolStorage::kFloat32;
  popt.capacity = kN0 + kAdds;
  PoolPosterior pool(f.pool, popt);
  pool.Update(gp);
  for (int j = kN0; j < kN0 + kAdds; ++j) {
    gp.Add(f.X.col(j), f.Y.row(j).transpose());
    pool.Update(gp);
  }
  EXPECT_EQ(pool.storage_bytes(), std::size_t{kOutputs} * (kN0 + kAdds) * kPool * 4);
  const double s = gp.normalizer().scale.maxCoeff();
  ExpectMatchesDirect(pool, gp, kTolPoolFloat * s, kTolPoolFloat * s * s);
}

// A pool wider than one accumulator chunk (12288 candidates): each thread's range is cut into
// several equal chunks, and every candidate of every chunk follows the appends (a skipped or
// overlapping chunk would leave candidates at the previous posterior, far beyond kTolPool).
TEST(PoolPosteriorChunkTest, WidePoolsAreCutIntoChunksThatAllFollowTheAppends) {
  constexpr int kWidePool = 27001;  // 3 chunks on one thread, 2 on each of two
  constexpr int kN = 12, kWideAdds = 6;
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = UniformInputs(kDim, kN + kWideAdds, rng);
  const Eigen::MatrixXd Y = SmoothTargets(X, kOutputs, 1e-5, rng);
  const Eigen::MatrixXd candidates = UniformInputs(kDim, kWidePool, rng);
  for (int threads : {1, 2}) {
    MultiOutputGp gp(Kernel::SquaredExponential(kDim, true), kOutputs);
    ASSERT_TRUE(gp.Fit(X.leftCols(kN), Y.topRows(kN)).ok);
    PoolPosteriorOptions popt;
    popt.num_threads = threads;
    PoolPosterior pool(candidates, popt);
    ASSERT_TRUE(pool.Update(gp).rebuilt);
    for (int j = kN; j < kN + kWideAdds; ++j) {
      ASSERT_TRUE(gp.Add(X.col(j), Y.row(j).transpose()).ok);
      ASSERT_FALSE(pool.Update(gp).rebuilt);
    }
    SCOPED_TRACE("threads " + std::to_string(threads));
    ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);
  }
}

TEST(PoolPosteriorFloatTest, AddingANewPointBeyondCapacityGrows) {
  const Fixture f = MakeData();
  MultiOutputGp gp(Kernel::SquaredExponential(kDim), kOutputs);
  gp.Fit(f.X.leftCols(2), f.Y.topRows(2));
  PoolPosterior pool(f.pool);
  pool.Update(gp);
  for (int j = 2; j < kN0 + kAdds; ++j) {
    gp.Add(f.X.col(j), f.Y.row(j).transpose());
    EXPECT_FALSE(pool.Update(gp).rebuilt);
  }
  ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);
}

// Candidates appended between observations (AddCandidates) are kept current by the later
// O(N M) updates like the initial ones; a small column capacity forces reallocations.
class PoolPosteriorAppendTest : public ::testing::TestWithParam<std::tuple<bool, int>> {};

TEST_P(PoolPosteriorAppendTest, AppendedCandidatesEqualDirectPrediction) {
  constexpr int kChunk = 90;  // candidates per append
  constexpr int kAppends = 4;
  const auto [shared, threads] = GetParam();
  const Fixture f = MakeData();
  std::mt19937_64 rng(kSeed + 1);
  const Eigen::MatrixXd extra = UniformInputs(kDim, kChunk * kAppends, rng);
  MultiOutputGpOptions opt;
  opt.shared_kernel = shared;
  MultiOutputGp gp(Kernel::Matern52(kDim, true), kOutputs, opt);
  ASSERT_TRUE(gp.Fit(f.X.leftCols(kN0), f.Y.topRows(kN0)).ok);
  PoolPosteriorOptions popt;
  popt.num_threads = threads;
  popt.column_capacity = kPool + kChunk + 1;  // room for one append, then growth
  PoolPosterior pool(f.pool, popt);
  EXPECT_EQ(pool.column_capacity(), kPool + kChunk + 1);
  ASSERT_TRUE(pool.Update(gp).rebuilt);
  int j = kN0;
  for (int a = 0; a < kAppends; ++a) {
    const PoolUpdateReport r = pool.AddCandidates(extra.middleCols(a * kChunk, kChunk), gp);
    ASSERT_TRUE(r.ok);
    EXPECT_FALSE(r.rebuilt);
    EXPECT_EQ(pool.num_candidates(), kPool + (a + 1) * kChunk);
    EXPECT_GE(pool.column_capacity(), pool.num_candidates());
    ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);
    for (int step = 0; step < kAdds / kAppends; ++step, ++j) {
      ASSERT_TRUE(gp.Add(f.X.col(j), f.Y.row(j).transpose()).ok);
      EXPECT_FALSE(pool.Update(gp).rebuilt);
    }
    ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);
  }
  EXPECT_EQ(pool.size(), kN0 + kAdds);
  EXPECT_TRUE(pool.candidates().rightCols(kChunk).isApprox(extra.rightCols(kChunk), 0.0));
  for (int g = 0; g < gp.num_groups(); ++g) {
    EXPECT_EQ(pool.VRow(g, kN0 + kAdds - 1).size(), pool.num_candidates());
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, PoolPosteriorAppendTest,
                         ::testing::Combine(::testing::Bool(), ::testing::Values(1, 2)));

TEST(PoolPosteriorAppendEdgeTest, StaleOrUnbuiltPoolsAppendThenRebuild) {
  constexpr int kChunk = 50;
  const Fixture f = MakeData();
  MultiOutputGp gp(Kernel::SquaredExponential(kDim), kOutputs);
  ASSERT_TRUE(gp.Fit(f.X.leftCols(kN0), f.Y.topRows(kN0)).ok);
  PoolPosterior pool(f.pool.leftCols(kPool - 2 * kChunk));
  // Before any update: only stored, the first update builds everything.
  EXPECT_FALSE(pool.AddCandidates(f.pool.middleCols(kPool - 2 * kChunk, kChunk), gp).rebuilt);
  EXPECT_TRUE(pool.Update(gp).rebuilt);
  ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);
  // The GP moved on without the pool: the append rebuilds over all candidates.
  ASSERT_TRUE(gp.Add(f.X.col(kN0), f.Y.row(kN0).transpose()).ok);
  EXPECT_TRUE(pool.AddCandidates(f.pool.rightCols(kChunk), gp).rebuilt);
  EXPECT_EQ(pool.num_candidates(), kPool);
  ExpectMatchesDirect(pool, gp, kTolPool, kTolPool);
  EXPECT_FALSE(pool.AddCandidates(Eigen::MatrixXd(kDim, 0), gp).rebuilt);
  EXPECT_THROW(pool.AddCandidates(Eigen::MatrixXd::Zero(kDim + 1, 3), gp), std::invalid_argument);
}

TEST(PoolPosteriorFloatTest, Float32StorageCoversAppendedCandidates) {
  constexpr int kChunk = 120;
  const Fixture f = MakeData();
  std::mt19937_64 rng(kSeed + 2);
  const Eigen::MatrixXd extra = UniformInputs(kDim, 2 * kChunk, rng);
  MultiOutputGp gp(Kernel::SquaredExponential(kDim), kOutputs);
  ASSERT_TRUE(gp.Fit(f.X.leftCols(kN0), f.Y.topRows(kN0)).ok);
  PoolPosteriorOptions popt;
  popt.storage = PoolStorage::kFloat32;
  popt.capacity = kN0 + kAdds;
  PoolPosterior pool(f.pool, popt);  // no spare columns: the first append grows
  pool.Update(gp);
  pool.AddCandidates(extra.leftCols(kChunk), gp);
  for (int j = kN0; j < kN0 + kAdds; ++j) {
    gp.Add(f.X.col(j), f.Y.row(j).transpose());
    pool.Update(gp);
    if (j == kN0 + kAdds / 2) pool.AddCandidates(extra.rightCols(kChunk), gp);
  }
  EXPECT_EQ(pool.num_candidates(), kPool + 2 * kChunk);
  EXPECT_EQ(pool.storage_bytes(),
            std::size_t{kOutputs} * (kN0 + kAdds) * pool.column_capacity() * 4);
  const double s = gp.normalizer().scale.maxCoeff();
  ExpectMatchesDirect(pool, gp, kTolPoolFloat * s, kTolPoolFloat * s * s);
}

TEST(PoolPosteriorFloatTest, MismatchedDimensionThrows) {
  MultiOutputGp gp(Kernel::SquaredExponential(3), 2);
  PoolPosterior pool(Eigen::MatrixXd::Zero(4, 10));
  EXPECT_THROW(pool.Update(gp), std::invalid_argument);
  EXPECT_THROW(PoolPosterior(Eigen::MatrixXd::Zero(4, 0)), std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
