// SPDX-License-Identifier: MIT
#include "twincal/calib/kernel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "test_data.h"

namespace twincal::calib {
namespace {

constexpr double kTolClosedForm = 1e-14;
constexpr double kTolGradient = 1e-6;  // relative, central differences with step 1e-5
constexpr double kTolSameContraction = 1e-13;  // relative: the same sums, kernel values reused
constexpr double kFdStep = 1e-5;
constexpr std::uint64_t kSeed = 42;

using testing::UniformMatrix;
Eigen::MatrixXd RandomInputs(int d, int n, std::mt19937_64& rng) {
  return testing::UniformInputs(d, n, rng);
}

TEST(KernelTest, SquaredExponentialOneDimensionClosedForm) {
  Kernel k = Kernel::SquaredExponential(1);
  k.SetLengthscale(0.5);
  k.SetSignalStd(2.0);
  Eigen::VectorXd a(1), b(1);
  a << 0.3;
  b << -0.2;
  // r = 0.5 = one lengthscale: k = sf^2 exp(-1/2).
  EXPECT_NEAR(k.Eval(a, b), 4.0 * std::exp(-0.5), kTolClosedForm);
  EXPECT_NEAR(k.Eval(a, a), 4.0, kTolClosedForm);
}

TEST(KernelTest, Matern52OneDimensionClosedForm) {
  Kernel k = Kernel::Matern52(1);
  k.SetLengthscale(2.0);
  k.SetSignalStd(1.5);
  Eigen::VectorXd a(1), b(1);
  a << 1.0;
  b << 0.0;
  const double s = std::sqrt(5.0) * 0.5;
  EXPECT_NEAR(k.Eval(a, b), 2.25 * (1.0 + s + s * s / 3.0) * std::exp(-s), kTolClosedForm);
}

TEST(KernelTest, ArdUsesOneLengthscalePerDimension) {
  Kernel k = Kernel::SquaredExponential(2, true);
  Eigen::VectorXd l(2);
  l << 1.0, 10.0;
  k.SetLengthscales(l);
  Eigen::VectorXd a = Eigen::VectorXd::Zero(2), b(2);
  b << 1.0, 1.0;
  EXPECT_NEAR(k.Eval(a, b), std::exp(-0.5 * (1.0 + 0.01)), kTolClosedForm);
  EXPECT_DOUBLE_EQ(k.lengthscale(1), 10.0);
}

TEST(KernelTest, GramAddsNoiseOnDiagonalOnly) {
  std::mt19937_64 rng(kSeed);
  Kernel k = Kernel::SquaredExponential(3);
  k.SetNoiseStd(0.2);
  const Eigen::MatrixXd X = RandomInputs(3, 5, rng);
  const Eigen::MatrixXd K = k.Gram(X);
  const Eigen::MatrixXd C = k.Cross(X, X);
  EXPECT_NEAR((K - C).diagonal().minCoeff(), 0.04, kTolClosedForm);
  EXPECT_NEAR(((K - C).array().abs().sum()), 5 * 0.04, 1e-12);
  EXPECT_NEAR((K - K.transpose()).norm(), 0.0, kTolClosedForm);
}

// The marginal likelihood's lower-triangle Gram matrix (its own vectorised exponential) against
// Gram and against the closed form, for both kernels; pairs beyond r2 = 1416 give ~0.
TEST(KernelTest, GramLowerIntoMatchesGram) {
  constexpr double kTolUlps = 8e-16;  // relative: a few ulp of the exponential
  std::mt19937_64 rng(kSeed);
  for (KernelType type : {KernelType::kSquaredExponential, KernelType::kMatern52}) {
    Kernel k(type, 3, true);
    k.set_log_params(UniformMatrix(k.num_params(), 1, rng) * 0.5);
    Eigen::MatrixXd X = RandomInputs(3, 70, rng);  // 70: vector body and scalar tails
    X.col(69) << 400.0, 0.0, 0.0;                  // far from every other point
    const Eigen::MatrixXd K = k.Gram(X);
    Eigen::MatrixXd L(2, 2);
    L.setConstant(5.0);
    k.GramLowerInto(X, &L);
    ASSERT_EQ(L.rows(), 70);
    double worst = 0.0;
    for (int j = 0; j < 70; ++j) {
      for (int i = j; i < 70; ++i) worst = std::max(worst, std::abs(L(i, j) - K(i, j)) / K(j, j));
      for (int i = 0; i < j; ++i) EXPECT_EQ(L(i, j), 0.0);  // resized: upper zeroed
    }
    EXPECT_LE(worst, kTolUlps) << "type " << static_cast<int>(type);
  }
  // 1-D SE at known distances: sf^2 exp(-d^2 / 2 l^2) to a few ulp, down to exp(-700).
  Kernel se = Kernel::SquaredExponential(1);
  se.SetNoiseStd(1e-3);
  Eigen::MatrixXd X(1, 60);
  for (int j = 0; j < 60; ++j) X(0, j) = 0.63 * j;
  Eigen::MatrixXd L;
  se.GramLowerInto(X, &L);
  for (int j = 1; j < 60; ++j) {
    const double r2 = X(0, j) * X(0, j);
    const double expected = std::exp(-0.5 * r2);
    EXPECT_LE(std::abs(L(j, 0) - expected), kTolUlps * expected) << "r2 " << r2;
  }
}

// Every log-hyperparameter gradient against central finite differences, for both kernels,
// isotropic and ARD; and the contraction against the explicit matrices.
TEST(KernelTest, GramGradientsMatchFiniteDifferences) {
  std::mt19937_64 rng(kSeed);
  for (KernelType type : {KernelType::kSquaredExponential, KernelType::kMatern52}) {
    for (bool ard : {false, true}) {
      Kernel k(type, 3, ard);
      Eigen::VectorXd theta = UniformMatrix(k.num_params(), 1, rng) * 0.5;
      k.set_log_params(theta);
      const Eigen::MatrixXd X = RandomInputs(3, 6, rng);
      const Eigen::MatrixXd U = UniformMatrix(6, 6, rng);
      const Eigen::MatrixXd W = U + U.transpose();  // the contraction's contract: symmetric
      const Eigen::VectorXd g = k.ContractGramGradients(X, W);
      // With the Gram matrix at hand (the marginal likelihood's path), the same contraction.
      const Eigen::MatrixXd gram = k.Gram(X);
      const Eigen::VectorXd g_from_gram = k.ContractGramGradients(X, W, &gram);
      EXPECT_LE((g_from_gram - g).norm(), kTolSameContraction * std::max(1.0, g.norm()))
          << "type " << static_cast<int>(type) << " ard " << ard;
      for (int p = 0; p < k.num_params(); ++p) {
        const auto [kp, km] = testing::CentralStepKernels(k, theta, p, kFdStep);
        const Eigen::MatrixXd fd = (kp.Gram(X) - km.Gram(X)) / (2.0 * kFdStep);
        const Eigen::MatrixXd an = k.GramGradient(X, p);
        EXPECT_LE((fd - an).norm(), kTolGradient * std::max(1.0, an.norm()))
            << "type " << static_cast<int>(type) << " ard " << ard << " p " << p;
        EXPECT_NEAR(g(p), (W.array() * an.array()).sum(), 1e-10 * std::max(1.0, std::abs(g(p))));
      }
    }
  }
}

TEST(KernelTest, WrongSizesThrowWithValues) {
  Kernel k = Kernel::SquaredExponential(6);
  const Eigen::MatrixXd X = Eigen::MatrixXd::Zero(5, 3);
  try {
    k.Cross(X, X);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("6 x N"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("5 x 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(k.set_log_params(Eigen::VectorXd::Zero(4)), std::invalid_argument);
  EXPECT_THROW(k.SetNoiseStd(-1.0), std::invalid_argument);
  EXPECT_THROW(Kernel(KernelType::kMatern52, 0, false), std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
