// SPDX-License-Identifier: MIT
#include "twincal/calib/gaussian_process.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "test_data.h"
#include "twincal/calib/multi_output_gp.h"

namespace twincal::calib {
namespace {

constexpr double kTolClosedForm = 1e-13;
constexpr double kTolIncremental = 1e-10;
constexpr double kTolNlml = 1e-9;  // relative
constexpr std::uint64_t kSeed = 7;

using testing::SmoothTargets;
using testing::UniformInputs;

TEST(GaussianProcessTest, OneObservationClosedForm) {
  Kernel k = Kernel::SquaredExponential(1);
  k.SetNoiseStd(0.1);
  GaussianProcess gp(k);
  Eigen::MatrixXd X(1, 1);
  X << 0.0;
  Eigen::MatrixXd Y(1, 1);
  Y << 2.0;
  ASSERT_TRUE(gp.Fit(X, Y).ok);
  Eigen::MatrixXd Xs(1, 3);
  Xs << 0.0, 0.5, 3.0;
  const GpPrediction p = gp.Predict(Xs);
  for (int j = 0; j < 3; ++j) {
    const double kx = std::exp(-0.5 * Xs(0, j) * Xs(0, j));
    EXPECT_NEAR(p.mean(j, 0), kx * 2.0 / 1.01, kTolClosedForm);
    EXPECT_NEAR(p.variance(j), 1.0 - kx * kx / 1.01, kTolClosedForm);
  }
}

TEST(GaussianProcessTest, EmptyGpGivesThePrior) {
  Kernel k = Kernel::Matern52(2);
  k.SetSignalStd(3.0);
  GaussianProcess gp(k);
  const GpPrediction p = gp.Predict(Eigen::MatrixXd::Zero(2, 4));
  EXPECT_EQ(p.mean.norm(), 0.0);
  EXPECT_NEAR(p.variance.minCoeff(), 9.0, kTolClosedForm);
}

TEST(GaussianProcessTest, NlmlMatchesDenseComputation) {
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = UniformInputs(4, 40, rng);
  const Eigen::MatrixXd Y = SmoothTargets(X, 2, 1e-4, rng) * 1e3;
  Kernel k = Kernel::SquaredExponential(4, true);
  k.SetNoiseStd(0.05);
  GaussianProcess gp(k, 2);
  ASSERT_TRUE(gp.Fit(X, Y).ok);
  const Eigen::MatrixXd A = k.Gram(X);
  const Eigen::MatrixXd Ainv = A.inverse();
  const double dense = 0.5 * (Y.transpose() * Ainv * Y).trace() +
                       0.5 * 2.0 * std::log(A.determinant()) +
                       0.5 * 2.0 * 40.0 * std::log(2.0 * std::numbers::pi);
  EXPECT_NEAR(gp.NegLogMarginalLikelihood(), dense, kTolNlml * std::abs(dense));
}

TEST(GaussianProcessTest, IncrementalEqualsBatch) {
  std::mt19937_64 rng(kSeed);
  constexpr int kN0 = 40, kN = 120;
  const Eigen::MatrixXd X = UniformInputs(6, kN, rng);
  const Eigen::MatrixXd Y = SmoothTargets(X, 3, 1e-5, rng) * 1e3;
  for (KernelType type : {KernelType::kSquaredExponential, KernelType::kMatern52}) {
    Kernel k(type, 6, true);
    k.SetNoiseStd(0.01);
    GaussianProcess inc(k, 3), batch(k, 3);
    ASSERT_TRUE(inc.Fit(X.leftCols(kN0), Y.topRows(kN0)).ok);
    for (int j = kN0; j < kN; ++j) {
      const FactorReport r = inc.Add(X.col(j), Y.row(j).transpose());
      ASSERT_TRUE(r.ok);
      EXPECT_FALSE(r.refactorized);
    }
    ASSERT_TRUE(batch.Fit(X, Y).ok);
    EXPECT_LE((inc.cholesky() - batch.cholesky()).cwiseAbs().maxCoeff(), kTolIncremental);
    EXPECT_LE((inc.beta() - batch.beta()).cwiseAbs().maxCoeff(), kTolIncremental);
    const Eigen::MatrixXd Xs = UniformInputs(6, 50, rng);
    const GpPrediction pi = inc.Predict(Xs), pb = batch.Predict(Xs);
    EXPECT_LE((pi.mean - pb.mean).cwiseAbs().maxCoeff(), kTolIncremental);
    EXPECT_LE((pi.variance - pb.variance).cwiseAbs().maxCoeff(), kTolIncremental);
    EXPECT_NEAR(inc.NegLogMarginalLikelihood(), batch.NegLogMarginalLikelihood(),
                kTolIncremental * std::abs(batch.NegLogMarginalLikelihood()));
  }
}

TEST(GaussianProcessTest, AddToEmptyGp) {
  Kernel k = Kernel::SquaredExponential(2);
  GaussianProcess inc(k), batch(k);
  Eigen::MatrixXd X(2, 2);
  X << 0.1, 0.4, -0.3, 0.2;
  Eigen::MatrixXd Y(2, 1);
  Y << 1.0, -1.0;
  inc.Add(X.col(0), Y.row(0));
  inc.Add(X.col(1), Y.row(1));
  batch.Fit(X, Y);
  EXPECT_LE((inc.cholesky() - batch.cholesky()).cwiseAbs().maxCoeff(), kTolIncremental);
}

TEST(GaussianProcessTest, DuplicateInputsEscalateJitterAndReportIt) {
  std::mt19937_64 rng(kSeed);
  Eigen::MatrixXd X = UniformInputs(3, 10, rng);
  X.col(5) = X.col(2);
  X.col(7) = X.col(2);
  const Eigen::MatrixXd Y = SmoothTargets(X, 1, 0.0, rng) * 1e3;
  Kernel k = Kernel::SquaredExponential(3);
  k.SetNoiseStd(1e-9);  // sn^2 = 1e-18: numerically no noise
  GaussianProcess gp(k);
  const FactorReport r = gp.Fit(X, Y);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_GT(r.jitter, 0.0);
  EXPECT_GT(r.attempts, 1);
  EXPECT_FALSE(r.message.empty());
  const GpPrediction p = gp.Predict(X);
  EXPECT_TRUE(p.mean.allFinite());
  EXPECT_TRUE(p.variance.allFinite());
  EXPECT_NEAR(p.mean(2, 0), Y(2, 0), 1e-3);

  // The same duplicate arriving incrementally: the GP refactorises with jitter.
  GaussianProcess inc(k);
  ASSERT_TRUE(inc.Fit(X.leftCols(5), Y.topRows(5)).ok);
  EXPECT_EQ(inc.jitter(), 0.0);
  const FactorReport a = inc.Add(X.col(5), Y.row(5));
  EXPECT_TRUE(a.ok);
  EXPECT_TRUE(a.refactorized);
  EXPECT_GT(a.jitter, 0.0);
  EXPECT_TRUE(inc.Predict(X).mean.allFinite());
}

TEST(GaussianProcessTest, HopelessMatrixIsAReportNotANaN) {
  Kernel k = Kernel::SquaredExponential(1);
  k.SetNoiseStd(1e-9);
  GpOptions opt;
  opt.jitter_max = 1e-20;  // forbid any useful jitter
  GaussianProcess gp(k, 1, opt);
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(1, 3);
  const FactorReport r = gp.Fit(X, Eigen::MatrixXd::Ones(3, 1));
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.message.empty());
  EXPECT_THROW(gp.Predict(X), std::logic_error);
}

// Kernel variances of +-1e308 make scale = sf^2 + sn^2 infinite or zero (or NaN): the jitter
// escalation must stop at once instead of looping with a jitter stuck at 0 or inf.
TEST(GaussianProcessTest, JitterStopsForNonFiniteOrZeroScale) {
  const Eigen::MatrixXd K = Eigen::MatrixXd::Ones(3, 3);  // singular
  const double inf = std::numeric_limits<double>::infinity();
  for (double scale : {inf, 0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    Eigen::MatrixXd A;
    double jitter = -1;
    int attempts = 0;
    EXPECT_FALSE(JitteredCholesky(K, scale, GpOptions{}, &A, &jitter, &attempts)) << scale;
    EXPECT_EQ(attempts, 1) << scale;
  }
  Eigen::MatrixXd K_inf = Eigen::MatrixXd::Identity(2, 2);
  K_inf(0, 1) = K_inf(1, 0) = inf;
  Eigen::MatrixXd A;
  double jitter = 0;
  int attempts = 0;
  EXPECT_FALSE(JitteredCholesky(K_inf, 1.0, GpOptions{}, &A, &jitter, &attempts));
}

TEST(GaussianProcessTest, WrongSizesThrowWithValues) {
  GaussianProcess gp(Kernel::SquaredExponential(6), 7);
  try {
    gp.Fit(Eigen::MatrixXd::Zero(6, 10), Eigen::MatrixXd::Zero(10, 6));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("10 x 6"), std::string::npos) << e.what();
  }
  EXPECT_THROW(gp.Add(Eigen::VectorXd::Zero(5), Eigen::VectorXd::Zero(7)), std::invalid_argument);
  EXPECT_THROW(gp.SetKernel(Kernel::SquaredExponential(5)), std::invalid_argument);
}

TEST(MultiOutputGpTest, SharedKernelEqualsPerOutputWithEqualKernels) {
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = UniformInputs(6, 60, rng);
  const Eigen::MatrixXd Y = SmoothTargets(X, 7, 1e-5, rng);
  Kernel k = Kernel::SquaredExponential(6);
  k.SetLengthscale(1.3);
  MultiOutputGpOptions shared_opt;
  shared_opt.shared_kernel = true;
  MultiOutputGp per(k, 7), shared(k, 7, shared_opt);
  ASSERT_TRUE(per.Fit(X, Y).ok);
  ASSERT_TRUE(shared.Fit(X, Y).ok);
  EXPECT_EQ(per.num_groups(), 7);
  EXPECT_EQ(shared.num_groups(), 1);
  const Eigen::MatrixXd Xs = UniformInputs(6, 30, rng);
  const MultiOutputPrediction a = per.Predict(Xs), b = shared.Predict(Xs);
  EXPECT_LE((a.mean - b.mean).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LE((a.variance - b.variance).cwiseAbs().maxCoeff(), 1e-18);
  // Normalisation round trip: the posterior mean at training inputs is near the targets.
  const MultiOutputPrediction t = per.Predict(X);
  EXPECT_LE((t.mean - Y).cwiseAbs().maxCoeff(), 1e-4);
  // Incremental adds keep the frozen normalisation and agree between the two layouts.
  const Eigen::MatrixXd X2 = UniformInputs(6, 5, rng);
  const Eigen::MatrixXd Y2 = SmoothTargets(X2, 7, 1e-5, rng);
  for (int j = 0; j < 5; ++j) {
    per.Add(X2.col(j), Y2.row(j).transpose());
    shared.Add(X2.col(j), Y2.row(j).transpose());
  }
  EXPECT_LE((per.Predict(Xs).mean - shared.Predict(Xs).mean).cwiseAbs().maxCoeff(), 1e-14);
}

// The groups of a per-output GP factorised or appended to on several threads (Fit, SetKernels,
// Add) give the same bits as on one: each group's work is its own and BLAS runs
// single-threaded.
TEST(MultiOutputGpTest, GroupsOnSeveralThreadsGiveTheSameBits) {
  constexpr int kOutputs = 5;
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = UniformInputs(6, 80, rng);
  const Eigen::MatrixXd Y = SmoothTargets(X, kOutputs, 1e-5, rng);
  std::vector<Kernel> kernels;
  for (int o = 0; o < kOutputs; ++o) {
    Kernel k = Kernel::SquaredExponential(6);
    k.SetLengthscale(0.8 + 0.2 * o);
    kernels.push_back(k);
  }
  MultiOutputGp one(kernels.front(), kOutputs), three(kernels.front(), kOutputs);
  ASSERT_TRUE(one.Fit(X, Y, kernels, 1).ok);
  ASSERT_TRUE(three.Fit(X, Y, kernels, 3).ok);
  const Eigen::MatrixXd Xs = UniformInputs(6, 40, rng);
  MultiOutputPrediction a = one.Predict(Xs), b = three.Predict(Xs);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.variance, b.variance);
  for (Kernel& k : kernels) k.SetLengthscale(1.7);
  ASSERT_TRUE(one.SetKernels(kernels, 1).ok);
  ASSERT_TRUE(three.SetKernels(kernels, 3).ok);
  a = one.Predict(Xs);
  b = three.Predict(Xs);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.variance, b.variance);
  // Appends (Add) with the groups on several threads: the same factor and targets.
  const Eigen::MatrixXd Xa = UniformInputs(6, 10, rng);
  const Eigen::MatrixXd Ya = SmoothTargets(Xa, kOutputs, 1e-5, rng);
  for (int j = 0; j < Xa.cols(); ++j) {
    ASSERT_TRUE(one.Add(Xa.col(j), Ya.row(j).transpose(), 1).ok);
    ASSERT_TRUE(three.Add(Xa.col(j), Ya.row(j).transpose(), 3).ok);
  }
  ASSERT_EQ(three.size(), 90);
  for (int o = 0; o < kOutputs; ++o) {
    EXPECT_EQ(one.group(o).cholesky(), three.group(o).cholesky()) << "output " << o;
    EXPECT_EQ(one.group(o).beta(), three.group(o).beta()) << "output " << o;
  }
  a = one.Predict(Xs);
  b = three.Predict(Xs);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.variance, b.variance);
}

}  // namespace
}  // namespace twincal::calib
