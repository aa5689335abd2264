// SPDX-License-Identifier: MIT
// The hold-out prediction cache against the GP's own batched prediction: equal bit for bit
// while the GP grows by appends, after new hyperparameters, after the data are replaced, with
// per-output and shared kernels; base poses recomputed exactly when the version changes.
#include "twincal/calib/prediction_cache.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <stdexcept>

#include "test_data.h"

namespace twincal::calib {
namespace {

constexpr std::uint64_t kSeed = 23;
constexpr int kJoints = 4;
constexpr int kOutputs = 3;
constexpr double kNoise = 1e-4;  // target noise (m)

// Exact equality: the cache promises the GP's values, not values close to them.
void ExpectSameMean(PredictionCache& cache, const MultiOutputGp& gp) {
  const Eigen::MatrixXd direct = gp.Predict(cache.queries(), PredictWhat::kMeanOnly).mean;
  const Eigen::MatrixXd cached = cache.Mean(gp);
  ASSERT_EQ(cached.rows(), direct.rows());
  ASSERT_EQ(cached.cols(), direct.cols());
  EXPECT_EQ((cached - direct).cwiseAbs().maxCoeff(), 0.0) << "at N = " << gp.size();
}

void GrowAndCompare(bool shared_kernel) {
  std::mt19937_64 rng(kSeed);
  MultiOutputGpOptions options;
  options.shared_kernel = shared_kernel;
  Kernel k = Kernel::SquaredExponential(kJoints);
  k.SetNoiseStd(0.05);
  MultiOutputGp gp(k, kOutputs, options);
  const Eigen::MatrixXd X = testing::UniformInputs(kJoints, 40, rng);
  const Eigen::MatrixXd Y = testing::SmoothTargets(X, kOutputs, kNoise, rng);
  PredictionCache cache(testing::UniformInputs(kJoints, 37, rng));
  ASSERT_TRUE(gp.Fit(X.leftCols(5), Y.topRows(5)).ok);
  ExpectSameMean(cache, gp);
  for (int i = 5; i < 30; ++i) {  // appends: only the new rows are evaluated
    ASSERT_TRUE(gp.Add(X.col(i), Y.row(i).transpose()).ok);
    ExpectSameMean(cache, gp);
  }
  // New hyperparameters: the blocks are evaluated again.
  std::vector<Kernel> kernels;
  for (int g = 0; g < gp.num_groups(); ++g) {
    Kernel kg = gp.group(g).kernel();
    kg.SetLengthscale(0.7 + 0.1 * g);
    kernels.push_back(kg);
  }
  ASSERT_TRUE(gp.SetKernels(kernels).ok);
  ExpectSameMean(cache, gp);
  // Replaced data of the same size: the inputs differ, so the blocks are evaluated again.
  ASSERT_TRUE(gp.Fit(X.rightCols(30), Y.bottomRows(30), kernels).ok);
  ExpectSameMean(cache, gp);
  // Fewer points than the cache has rows for.
  ASSERT_TRUE(gp.Fit(X.leftCols(3), Y.topRows(3), kernels).ok);
  ExpectSameMean(cache, gp);
}

TEST(PredictionCacheTest, MeanEqualsBatchedPredictionPerOutputKernels) { GrowAndCompare(false); }

TEST(PredictionCacheTest, MeanEqualsBatchedPredictionSharedKernel) { GrowAndCompare(true); }

TEST(PredictionCacheTest, NoQueriesGiveAnEmptyMean) {
  std::mt19937_64 rng(kSeed);
  MultiOutputGp gp(Kernel::SquaredExponential(kJoints), kOutputs);
  const Eigen::MatrixXd X = testing::UniformInputs(kJoints, 4, rng);
  ASSERT_TRUE(gp.Fit(X, testing::SmoothTargets(X, kOutputs, kNoise, rng)).ok);
  PredictionCache cache(Eigen::MatrixXd(kJoints, 0));
  const Eigen::MatrixXd mean = cache.Mean(gp);
  EXPECT_EQ(mean.rows(), 0);
  EXPECT_EQ(mean.cols(), kOutputs);
}

TEST(PredictionCacheTest, WrongInputDimensionThrows) {
  std::mt19937_64 rng(kSeed);
  MultiOutputGp gp(Kernel::SquaredExponential(kJoints), kOutputs);
  const Eigen::MatrixXd X = testing::UniformInputs(kJoints, 4, rng);
  ASSERT_TRUE(gp.Fit(X, testing::SmoothTargets(X, kOutputs, kNoise, rng)).ok);
  PredictionCache cache(testing::UniformInputs(kJoints + 1, 3, rng));
  EXPECT_THROW(cache.Mean(gp), std::invalid_argument);
}

TEST(PredictionCacheTest, BasePosesFollowTheVersion) {
  std::mt19937_64 rng(kSeed);
  PredictionCache cache(testing::UniformInputs(kJoints, 5, rng));
  int calls = 0;
  double offset = 0.0;
  auto pose = [&](Eigen::Index j) {
    ++calls;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation().x() = offset + static_cast<double>(j);
    return X;
  };
  const std::uint64_t v1 = NextModelVersion();
  EXPECT_EQ(cache.BasePoses(v1, pose)[4].translation().x(), 4.0);
  EXPECT_EQ(calls, 5);
  offset = 10.0;  // a change the version does not announce is not seen: the version is the key
  EXPECT_EQ(cache.BasePoses(v1, pose)[4].translation().x(), 4.0);
  EXPECT_EQ(calls, 5);
  const std::uint64_t v2 = NextModelVersion();
  EXPECT_NE(v1, v2);
  EXPECT_EQ(cache.BasePoses(v2, pose)[4].translation().x(), 14.0);
  EXPECT_EQ(calls, 10);
}

}  // namespace
}  // namespace twincal::calib
