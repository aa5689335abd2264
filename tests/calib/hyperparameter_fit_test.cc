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
        Kernel kp = k, km = k;
        Eigen::VectorXd tp = theta, tm = theta;
        tp(p) += kFdStep;
        tm(p) -= kFdStep;
        kp.set_log_params(tp);
        km.set_log_params(tm);
        const double fd =
            (EvaluateNlml(kp, X, Y, false).value - EvaluateNlml(km, X, Y, false).value) /
            (2.0 * kFdStep);
        EXPECT_NEAR(e.gradient(p), fd, kTolGradient * std::max(1.0, std::abs(fd)))
            << "type " << static_cast<int>(type) << " ard " << ard << " p " << p;
      }
    }
  }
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

TEST(HyperparameterFitTest, BadOptionsThrow) {
  HyperparameterFitOptions opt;
  opt.num_starts = 0;
  std::string error;
  EXPECT_FALSE(opt.IsValid(&error));
  EXPECT_NE(error.find("num_starts"), std::string::npos);
  EXPECT_THROW(FitHyperparameters(Kernel::SquaredExponential(2), Eigen::MatrixXd::Zero(2, 3),
                                  Eigen::MatrixXd::Zero(3, 1), opt),
               std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
