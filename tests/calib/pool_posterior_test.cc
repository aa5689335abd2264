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

class PoolPosteriorTest : public ::testing::TestWithParam<std::tuple<bool, int>> {};

TEST_P(PoolPosteriorTest, IncrementalUpdatesEqualDirectPrediction) {
  const auto [shared, threads] = GetParam();
  const Fixture f = MakeData();
  MultiOutputGpOptions opt;
  opt.shared_kernel = shared;
  Kernel k = Kernel::Matern52(kDim, true);
  k.SetLengthscale(1.1);
  MultiOutputGp gp(k, kOutputs, opt);
  ASSERT_TRUE(gp.Fit(f.X.leftCols(kN0), f.Y.topRows(kN0)).ok);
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

TEST(PoolPosteriorFloatTest, MismatchedDimensionThrows) {
  MultiOutputGp gp(Kernel::SquaredExponential(3), 2);
  PoolPosterior pool(Eigen::MatrixXd::Zero(4, 10));
  EXPECT_THROW(pool.Update(gp), std::invalid_argument);
  EXPECT_THROW(PoolPosterior(Eigen::MatrixXd::Zero(4, 0)), std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
