// SPDX-License-Identifier: MIT
#include "twincal/calib/dense_cholesky.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <random>
#include <stdexcept>

#include "test_data.h"

namespace twincal::calib {
namespace {

constexpr double kTolFactor = 1e-12;   // relative to ||A||, well-conditioned SPD matrices
constexpr double kTolInverse = 1e-10;  // relative to ||A^-1||, condition number below 1e3
constexpr std::uint64_t kSeed = 11;

// A = B B^T + n I: symmetric positive definite with a condition number of a few hundred.
Eigen::MatrixXd RandomSpd(int n, std::mt19937_64& rng) {
  const Eigen::MatrixXd B = testing::UniformMatrix(n, n, rng);
  return B * B.transpose() + n * Eigen::MatrixXd::Identity(n, n);
}

// Sizes around OpenBLAS's blocking thresholds, and the size the GP refits use.
TEST(DenseCholeskyTest, FactorAndInverseMatchEigen) {
  std::mt19937_64 rng(kSeed);
  for (int n : {1, 7, 64, 257, 600}) {
    const Eigen::MatrixXd A = RandomSpd(n, rng);
    Eigen::MatrixXd F = A;
    F.triangularView<Eigen::StrictlyUpper>().setConstant(-7.0);  // must be left untouched
    ASSERT_TRUE(CholeskyLowerInPlace(F)) << "n " << n;
    const Eigen::MatrixXd L = F.triangularView<Eigen::Lower>();
    const Eigen::MatrixXd L_eigen = A.llt().matrixL();
    EXPECT_LE((L - L_eigen).norm(), kTolFactor * A.norm()) << "n " << n;
    bool upper_untouched = true;
    for (int j = 1; j < n; ++j)
      for (int i = 0; i < j; ++i) upper_untouched = upper_untouched && F(i, j) == -7.0;
    EXPECT_TRUE(upper_untouched) << "n " << n;
    ASSERT_TRUE(InverseFromCholeskyInPlace(F)) << "n " << n;
    Eigen::MatrixXd inv = F.triangularView<Eigen::Lower>();
    inv.triangularView<Eigen::StrictlyUpper>() = inv.transpose();
    const Eigen::MatrixXd inv_eigen = A.inverse();
    EXPECT_LE((inv - inv_eigen).norm(), kTolInverse * inv_eigen.norm()) << "n " << n;
  }
}

// B L^-T against Eigen's triangular solve, with L a block of a larger matrix (outer stride).
TEST(DenseCholeskyTest, RightTransposedSolveMatchesEigen) {
  std::mt19937_64 rng(kSeed + 1);
  const int n = 300, k = 70;
  const Eigen::MatrixXd A = RandomSpd(n + 20, rng);
  Eigen::MatrixXd F = A;
  ASSERT_TRUE(CholeskyLowerInPlace(F));
  const Eigen::Ref<const Eigen::MatrixXd> L = F.topLeftCorner(n, n);
  const Eigen::MatrixXd B = testing::UniformMatrix(k, n, rng);
  Eigen::MatrixXd X = B;
  SolveTransposedLowerFromRightInPlace(L, X);
  const Eigen::MatrixXd L_dense = Eigen::MatrixXd(L).triangularView<Eigen::Lower>();
  EXPECT_LE((X * L_dense.transpose() - B).norm(), kTolFactor * B.norm() * L_dense.norm());
  Eigen::MatrixXd wrong(k, n + 1);
  EXPECT_THROW(SolveTransposedLowerFromRightInPlace(L, wrong), std::invalid_argument);
}

TEST(DenseCholeskyTest, IndefiniteMatrixIsRefused) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(3, 3);
  A(2, 2) = -1.0;
  EXPECT_FALSE(CholeskyLowerInPlace(A));
}

TEST(DenseCholeskyTest, NonSquareThrowsWithSizes) {
  Eigen::MatrixXd A(2, 3);
  try {
    CholeskyLowerInPlace(A);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("2 x 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(InverseFromCholeskyInPlace(A), std::invalid_argument);
}

// The inducing GP's A = I + B B^T / sn^2 (dsyrk on the lower triangle, B a block of columns).
TEST(DenseCholeskyTest, ScaledGramUpdateMatchesEigenOnTheLowerTriangle) {
  std::mt19937_64 rng(kSeed + 3);
  for (int k : {1, 9, 130}) {
    const Eigen::MatrixXd B_all = testing::UniformMatrix(k, 300, rng);
    const auto B = B_all.middleCols(20, 250);  // a block with its parent's stride
    Eigen::MatrixXd C = RandomSpd(k, rng);
    const Eigen::MatrixXd expected = C + 0.25 * B * B.transpose();
    C.triangularView<Eigen::StrictlyUpper>().setConstant(-7.0);  // must be left untouched
    AddScaledGramLowerInPlace(B, 0.25, C);
    const Eigen::MatrixXd lower = C.triangularView<Eigen::Lower>();
    const Eigen::MatrixXd lower_expected = expected.triangularView<Eigen::Lower>();
    EXPECT_LE((lower - lower_expected).norm(), kTolFactor * expected.norm()) << "k " << k;
    EXPECT_EQ(Eigen::MatrixXd(C.triangularView<Eigen::StrictlyUpper>()).sum(),
              -7.0 * k * (k - 1) / 2)
        << "k " << k;
  }
  Eigen::MatrixXd C(3, 3);
  EXPECT_THROW(AddScaledGramLowerInPlace(Eigen::MatrixXd::Zero(2, 5), 1.0, C),
               std::invalid_argument);
}

TEST(DenseCholeskyTest, ScaledProductMatchesEigenOnBlocksAndRows) {
  std::mt19937_64 rng(kSeed + 4);
  const Eigen::MatrixXd A_all = testing::UniformMatrix(200, 60, rng);
  const Eigen::MatrixXd B_all = testing::UniformMatrix(40, 60, rng);
  const auto A = A_all.block(5, 3, 150, 50);  // blocks with their parents' strides
  const auto B = B_all.block(2, 3, 30, 50);
  Eigen::MatrixXd C = testing::UniformMatrix(150, 30, rng);
  const Eigen::MatrixXd expected = C - 0.5 * A * B.transpose();
  AddScaledProductInPlace(A, B, -0.5, C);
  EXPECT_LE((C - expected).norm(), kTolFactor * expected.norm());
  // A row of a column-major matrix as B: a matrix-vector product.
  Eigen::VectorXd c = testing::UniformMatrix(150, 1, rng);
  const Eigen::VectorXd c_expected = c + A * B_all.row(7).segment(3, 50).transpose();
  AddScaledProductInPlace(A, B_all.row(7).segment(3, 50), 1.0, c);
  EXPECT_LE((c - c_expected).norm(), kTolFactor * c_expected.norm());
  EXPECT_THROW(AddScaledProductInPlace(A, B.leftCols(49), 1.0, C), std::invalid_argument);
  EXPECT_THROW(AddScaledProductInPlace(A, B, 1.0, c), std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
