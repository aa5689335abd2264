// SPDX-License-Identifier: MIT
#include "twincal/calib/hyperparameter_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "test_data.h"
#include "twincal/calib/multi_output_gp.h"

namespace twincal::calib {
namespace {

constexpr double kTolNlml = 1e-10;     // relative, against the dense formula
constexpr double kTolGradient = 1e-5;  // relative, against central differences
constexpr double kFdStep = 1e-5;
constexpr double kTolRecovery = 5e-5;  // m, RMS error of the recovered function (signal ~1e-3)
constexpr std::uint64_t kSeed = 2024;

using testing::SmoothTargets;
using testing::UniformInputs;
using testing::UniformMatrix;

// Central difference of the NLML in log-hyperparameter p at theta.
double CentralDifference(const Kernel& k, const Eigen::VectorXd& theta, int p,
                         const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y) {
  const auto [kp, km] = testing::CentralStepKernels(k, theta, p, kFdStep);
  return (EvaluateNlml(kp, X, Y, false).value - EvaluateNlml(km, X, Y, false).value) /
         (2.0 * kFdStep);
}

TEST(HyperparameterFitTest, NlmlMatchesDenseFormula) {
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = UniformInputs(3, 30, rng);
  const Eigen::MatrixXd Y = UniformMatrix(30, 2, rng);
  Kernel k = Kernel::Matern52(3, true);
  k.set_log_params(UniformMatrix(k.num_params(), 1, rng) * 0.5);
  const NlmlEvaluation e = EvaluateNlml(k, X, Y, false);
  ASSERT_TRUE(e.ok);
  const Eigen::MatrixXd A = k.Gram(X);
  const double dense = 0.5 * (Y.transpose() * A.inverse() * Y).trace() + std::log(A.determinant()) +
                       30.0 * std::log(2.0 * std::numbers::pi);
  EXPECT_NEAR(e.value, dense, kTolNlml * std::abs(dense));
  GaussianProcess gp(k, 2);
  gp.Fit(X, Y);
  EXPECT_NEAR(gp.NegLogMarginalLikelihood(), dense, kTolNlml * std::abs(dense));
}

TEST(HyperparameterFitTest, NlmlGradientMatchesFiniteDifferences) {
  std::mt19937_64 rng(kSeed);
  for (KernelType type : {KernelType::kSquaredExponential, KernelType::kMatern52}) {
    for (bool ard : {false, true}) {
      const Eigen::MatrixXd X = UniformInputs(4, 25, rng);
      const Eigen::MatrixXd Y = UniformMatrix(25, 3, rng);
      Kernel k(type, 4, ard);
      Eigen::VectorXd theta = UniformMatrix(k.num_params(), 1, rng) * 0.4;
      k.set_log_params(theta);
      const NlmlEvaluation e = EvaluateNlml(k, X, Y, true);
      ASSERT_TRUE(e.ok);
      for (int p = 0; p < k.num_params(); ++p) {
        const double fd = CentralDifference(k, theta, p, X, Y);
        EXPECT_NEAR(e.gradient(p), fd, kTolGradient * std::max(1.0, std::abs(fd)))
            << "type " << static_cast<int>(type) << " ard " << ard << " p " << p;
      }
    }
  }
}

// At N above the inverse's recursion leaf (32) and with several recursion levels, for the
// ARD squared exponential the refits use: the gradient against central differences.
TEST(HyperparameterFitTest, NlmlGradientMatchesFiniteDifferencesAtLargerN) {
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = UniformInputs(6, 150, rng);
  const Eigen::MatrixXd Y = SmoothTargets(X, 1, 1e-3, rng) * 1e3;
  Kernel k = Kernel::SquaredExponential(6, true);
  Eigen::VectorXd theta = UniformMatrix(k.num_params(), 1, rng) * 0.4;
  theta(k.noise_index()) = std::log(0.05);
  k.set_log_params(theta);
  NlmlWorkspace ws;
  const NlmlEvaluation e = EvaluateNlml(k, X, Y, true, {}, &ws);
  ASSERT_TRUE(e.ok);
  const NlmlEvaluation again = EvaluateNlml(k, X, Y, true, {}, &ws);  // reused buffers
  EXPECT_EQ(again.value, e.value);
  EXPECT_EQ(again.gradient, e.gradient);
  for (int p = 0; p < k.num_params(); ++p) {
    const double fd = CentralDifference(k, theta, p, X, Y);
    EXPECT_NEAR(e.gradient(p), fd, kTolGradient * std::max(1.0, std::abs(fd))) << "p " << p;
  }
}

// Inputs 100 lengthscales apart make K = (sf^2 + sn^2) I, whose NLML has the closed-form
// minimum N/2 (log(2 pi s) + 1) at s = sf^2 + sn^2 = |y|^2 / N: the fit, from a start far
// from it, reaches that value.
TEST(HyperparameterFitTest, FitReachesClosedFormOptimum) {
  constexpr double kTolOptimum = 1e-9;  // relative, on the NLML
  constexpr int kN = 80;
  std::mt19937_64 rng(kSeed);
  Eigen::MatrixXd X = 100.0 * UniformMatrix(2, kN, rng);
  for (int j = 0; j < kN; ++j) X(0, j) = 100.0 * j;  // at least 100 apart
  std::normal_distribution<double> g(0.0, 0.7);
  Eigen::MatrixXd Y(kN, 1);
  for (int j = 0; j < kN; ++j) Y(j, 0) = g(rng);
  const double s = Y.squaredNorm() / kN;
  const double optimum = 0.5 * kN * (std::log(2.0 * std::numbers::pi * s) + 1.0);
  HyperparameterFitOptions opt;
  opt.num_starts = 1;
  opt.bounds.lengthscale_max = 1.0;
  Kernel start = Kernel::SquaredExponential(2, true);
  start.SetSignalStd(0.05);
  start.SetNoiseStd(0.02);
  const HyperparameterFitResult r = FitHyperparameters(start, X, Y, opt);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.nlml, optimum, kTolOptimum * std::abs(optimum));
  EXPECT_NEAR(r.kernel.signal_variance() + r.kernel.noise_variance(), s, 1e-4 * s);
}

// A GP fitted to noisy samples of a known smooth function of 6 joint angles recovers it on
// fresh configurations, with hyperparameters from the marginal likelihood (ARD, 3 starts).
TEST(HyperparameterFitTest, RecoversKnownSmoothFunction) {
  std::mt19937_64 rng(kSeed);
  constexpr int kTrain = 250, kTest = 400, kOutputs = 2;
  constexpr double kNoise = 1e-5;  // m
  const Eigen::MatrixXd X = UniformInputs(6, kTrain, rng, 1.2);
  const Eigen::MatrixXd Y = SmoothTargets(X, kOutputs, kNoise, rng);
  MultiOutputGp gp(Kernel::SquaredExponential(6, true), kOutputs);
  ASSERT_TRUE(gp.Fit(X, Y).ok);
  HyperparameterFitOptions opt;
  opt.num_starts = 3;
  opt.seed = kSeed;
  FactorReport report;
  const auto results = FitHyperparameters(gp, opt, &report);
  ASSERT_TRUE(report.ok) << report.message;
  ASSERT_EQ(results.size(), 2u);
  for (const auto& r : results) {
    EXPECT_TRUE(r.ok) << r.message;
    EXPECT_LE(r.nlml, r.initial_nlml);
    // q4..q6 do not enter the function: their lengthscales grow past the active ones.
    EXPECT_GT(r.kernel.lengthscale(4), 2.0 * r.kernel.lengthscale(0));
  }
  const Eigen::MatrixXd Xt = UniformInputs(6, kTest, rng, 1.0);
  const Eigen::MatrixXd Yt = SmoothTargets(Xt, kOutputs, 0.0, rng);
  const MultiOutputPrediction p = gp.Predict(Xt);
  for (int o = 0; o < kOutputs; ++o) {
    const double rms = std::sqrt((p.mean.col(o) - Yt.col(o)).squaredNorm() / kTest);
    EXPECT_LT(rms, kTolRecovery) << "output " << o;
  }
  // A warm-started refit from the fitted values moves little and needs few evaluations.
  HyperparameterFitOptions warm = opt;
  warm.num_starts = 1;
  const auto again = FitHyperparameters(gp, warm);
  for (std::size_t g = 0; g < again.size(); ++g) {
    EXPECT_NEAR(again[g].nlml, results[g].nlml, 1e-3 * std::abs(results[g].nlml) + 1e-6);
    EXPECT_LT(again[g].evaluations, 40);
  }
}

TEST(HyperparameterFitTest, SeededStartsAreReproducible) {
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = UniformInputs(2, 40, rng);
  const Eigen::MatrixXd Y = SmoothTargets(X, 1, 1e-4, rng) * 1e3;
  HyperparameterFitOptions opt;
  opt.num_starts = 3;
  opt.seed = 99;
  const auto a = FitHyperparameters(Kernel::Matern52(2), X, Y, opt);
  const auto b = FitHyperparameters(Kernel::Matern52(2), X, Y, opt);
  EXPECT_EQ(a.kernel.log_params(), b.kernel.log_params());
  EXPECT_EQ(a.nlml, b.nlml);
}

// Coarse-to-fine starts: every start minimised on coarse_rows strided points, then polished
// on all of them, reaches the optimum the starts reach on all points, with fewer evaluations
// on all of them; below 3 coarse_rows points nothing changes, to the bit.
TEST(HyperparameterFitTest, CoarseStartsReachTheFullDataOptimum) {
  constexpr double kTolSameOptimum = 1e-6;  // relative, on the NLML
  constexpr int kN = 450, kCoarse = 150;
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = UniformInputs(3, kN, rng, 1.2);
  const Eigen::MatrixXd Y = SmoothTargets(X, 1, 1e-5, rng) * 1e3;
  HyperparameterFitOptions opt;
  opt.num_starts = 3;
  opt.seed = kSeed;
  const Kernel start = Kernel::SquaredExponential(3, true);
  const HyperparameterFitResult full = FitHyperparameters(start, X, Y, opt);
  opt.coarse_rows = kCoarse;
  const HyperparameterFitResult coarse = FitHyperparameters(start, X, Y, opt);
  ASSERT_TRUE(full.ok && coarse.ok) << full.message << coarse.message;
  EXPECT_EQ(full.coarse_evaluations, 0);
  EXPECT_GT(coarse.coarse_evaluations, 0);
  EXPECT_LT(coarse.evaluations, full.evaluations);
  EXPECT_NEAR(coarse.nlml, full.nlml, kTolSameOptimum * std::abs(full.nlml));
  EXPECT_EQ(coarse.initial_nlml, full.initial_nlml);  // on all points either way

  opt.coarse_rows = kN / 3 + 1;  // 3 coarse_rows > N: off
  const HyperparameterFitResult off = FitHyperparameters(start, X, Y, opt);
  EXPECT_EQ(off.coarse_evaluations, 0);
  EXPECT_EQ(off.kernel.log_params(), full.kernel.log_params());
  EXPECT_EQ(off.nlml, full.nlml);
}

TEST(HyperparameterFitTest, BadOptionsThrow) {
  HyperparameterFitOptions opt;
  opt.num_starts = 0;
  std::string error;
  EXPECT_FALSE(opt.IsValid(&error));
  EXPECT_NE(error.find("num_starts"), std::string::npos);
  opt.num_starts = 1;
  opt.coarse_rows = -1;
  EXPECT_FALSE(opt.IsValid(&error));
  EXPECT_EQ(error, "coarse_rows must be >= 0, got -1");
  opt.num_starts = 0;
  EXPECT_THROW(FitHyperparameters(Kernel::SquaredExponential(2), Eigen::MatrixXd::Zero(2, 3),
                                  Eigen::MatrixXd::Zero(3, 1), opt),
               std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
