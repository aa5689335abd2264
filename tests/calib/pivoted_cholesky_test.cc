// SPDX-License-Identifier: MIT
// Inducing-row selection by pivoted Cholesky (pivoted_cholesky.h): the same rows as a dense
// pivoted Cholesky of K computed here, the early stop on represented rows, and through the
// inducing GP: every row gives the exact GP, fewer rows a closer posterior than strided ones.
#include "twincal/calib/pivoted_cholesky.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

#include "test_data.h"
#include "twincal/calib/inducing_gp.h"
#include "twincal/calib/multi_output_gp.h"

namespace twincal::calib {
namespace {

// m = N against the exact GP, as calib_inducing_gp_test's kAllRowsTolerance (the two
// factorisations round differently; K_mm's condition number is about 1e7 here).
constexpr double kAllRowsTolerance = 1e-7;  // relative to the largest |mean|; variance / sf^2
constexpr std::uint64_t kSeed = 41;

Kernel TestKernel(int d, bool ard) {
  Kernel k = Kernel::SquaredExponential(d, ard);
  Eigen::VectorXd l(k.num_lengthscales());
  for (int i = 0; i < l.size(); ++i) l(i) = 0.5 + 0.1 * i;
  k.SetLengthscales(l);
  k.SetSignalStd(1.3);
  k.SetNoiseStd(0.1);
  return k;
}

// LAPACK's dpstrf rule on the dense N x N matrix K: at each step the largest remaining
// diagonal of the Schur complement (the lowest index among equal ones), then a rank-1
// elimination of the whole complement.
std::vector<int> DensePivotedCholesky(Eigen::MatrixXd S, int count) {
  std::vector<int> rows;
  std::vector<bool> taken(S.rows(), false);
  for (int k = 0; k < count; ++k) {
    int p = -1;
    for (int i = 0; i < S.rows(); ++i)
      if (!taken[i] && (p < 0 || S(i, i) > S(p, p))) p = i;
    const Eigen::VectorXd l = S.col(p) / std::sqrt(S(p, p));
    S -= l * l.transpose();
    taken[p] = true;
    rows.push_back(p);
  }
  return rows;
}

TEST(PivotedCholeskyRowsTest, SameRowsAsADensePivotedCholesky) {
  std::mt19937_64 rng(kSeed);
  for (bool ard : {false, true}) {
    SCOPED_TRACE(ard);
    // 200 steps: several panels of the blocked update (pivoted_cholesky.cc), so rows found
    // among each panel's candidates and rows outside them are both taken.
    const Eigen::MatrixXd X = testing::UniformInputs(3, 400, rng);
    const Kernel k = TestKernel(3, ard);
    const std::vector<int> dense = DensePivotedCholesky(k.Cross(X, X), 200);
    EXPECT_EQ(PivotedCholeskyRows(k, X, 200), dense);
    // A prefix of a longer selection, and the first row the lowest index (equal diagonals).
    EXPECT_EQ(PivotedCholeskyRows(k, X, 10), std::vector<int>(dense.begin(), dense.begin() + 10));
    EXPECT_EQ(dense.front(), 0);
  }
  const Kernel matern = Kernel::Matern52(2, false);
  const Eigen::MatrixXd X = testing::UniformInputs(2, 50, rng);
  EXPECT_EQ(PivotedCholeskyRows(matern, X, 20), DensePivotedCholesky(matern.Cross(X, X), 20));
}

TEST(PivotedCholeskyRowsTest, StopsWhenEveryRowIsRepresented) {
  std::mt19937_64 rng(kSeed + 1);
  const Kernel k = TestKernel(2, false);
  Eigen::MatrixXd X(2, 40);  // 20 inputs, each twice: the second copy adds nothing
  X << testing::UniformInputs(2, 20, rng), Eigen::MatrixXd::Zero(2, 20);
  X.rightCols(20) = X.leftCols(20);
  const std::vector<int> rows = PivotedCholeskyRows(k, X, 40);
  ASSERT_EQ(rows.size(), 20u);
  std::set<int> inputs;
  for (int r : rows) inputs.insert(r % 20);
  EXPECT_EQ(inputs.size(), 20u);
  EXPECT_TRUE(PivotedCholeskyRows(k, X, 0).empty());
  EXPECT_TRUE(PivotedCholeskyRows(k, Eigen::MatrixXd(2, 0), 5).empty());
  EXPECT_THROW(PivotedCholeskyRows(k, Eigen::MatrixXd::Zero(3, 4), 2), std::invalid_argument);
}

TEST(PivotedCholeskyRowsTest, EveryRowInducingIsTheExactGp) {
  std::mt19937_64 rng(kSeed + 2);
  const int d = 3, n = 60, p = 3;
  const Eigen::MatrixXd X = testing::UniformInputs(d, n, rng);
  const Eigen::MatrixXd Y = testing::SmoothTargets(X, p, 1e-4, rng) * 1e3;
  const Eigen::MatrixXd Xs = testing::UniformInputs(d, 40, rng);
  std::vector<Kernel> kernels;
  for (int g = 0; g < p; ++g) {
    kernels.push_back(TestKernel(d, true));
    kernels.back().SetLengthscale(0.5 + 0.05 * g);  // each group its own pivots
  }
  MultiOutputGp exact(kernels.front(), p, {});
  ASSERT_TRUE(exact.Fit(X, Y, kernels).ok);
  InducingMultiOutputGp sparse(kernels.front(), p, {});
  const FactorReport r = sparse.Fit(X, Y, kernels, n, 2, InducingSelection::kPivotedCholesky);
  ASSERT_TRUE(r.ok) << r.message;
  for (int g = 0; g < p; ++g) {
    ASSERT_EQ(sparse.group(g).num_inducing(), n);
    ASSERT_EQ(sparse.group(g).jitter(), 0.0);  // else the comparison is with K_mm + jitter I
  }
  const MultiOutputPrediction e = exact.Predict(Xs), s = sparse.Predict(Xs);
  EXPECT_LE(testing::RelativeDifference(s.mean, e.mean), kAllRowsTolerance);
  EXPECT_LE(testing::RelativeDifference(s.variance, e.variance), kAllRowsTolerance);
}

TEST(PivotedCholeskyRowsTest, CloserToTheExactGpThanStridedRowsOnAClusteredLog) {
  // A log that dwells: 150 rows near one pose, then 50 spread over the workspace. Strided
  // rows spend most of m on the cluster; the pivots cover the spread rows.
  std::mt19937_64 rng(kSeed + 3);
  const int d = 2, n = 200, m = 60;
  Eigen::MatrixXd X(d, n);
  X << 0.1 * testing::UniformInputs(d, 150, rng), testing::UniformInputs(d, 50, rng);
  const Eigen::MatrixXd Y = testing::SmoothTargets(X, 1, 1e-4, rng) * 1e3;
  const Eigen::MatrixXd Xs = testing::UniformInputs(d, 60, rng);
  const std::vector<Kernel> kernels{TestKernel(d, false)};
  MultiOutputGp exact(kernels.front(), 1, {});
  ASSERT_TRUE(exact.Fit(X, Y, kernels).ok);
  const Eigen::MatrixXd e = exact.Predict(Xs).mean;
  double gap[2];
  for (InducingSelection sel : {InducingSelection::kStrided, InducingSelection::kPivotedCholesky}) {
    InducingMultiOutputGp sparse(kernels.front(), 1, {});
    ASSERT_TRUE(sparse.Fit(X, Y, kernels, m, 1, sel).ok);
    gap[static_cast<int>(sel)] = testing::RelativeDifference(sparse.Predict(Xs).mean, e);
  }
  EXPECT_LT(gap[1], 0.01 * gap[0]) << "strided " << gap[0] << ", pivoted " << gap[1];
}

TEST(InducingSelectionTest, NamesRoundTrip) {
  for (InducingSelection s : {InducingSelection::kStrided, InducingSelection::kPivotedCholesky}) {
    InducingSelection parsed = s == InducingSelection::kStrided
                                   ? InducingSelection::kPivotedCholesky
                                   : InducingSelection::kStrided;
    ASSERT_TRUE(ParseInducingSelection(ToString(s), &parsed));
    EXPECT_EQ(parsed, s);
  }
  InducingSelection untouched = InducingSelection::kStrided;
  EXPECT_FALSE(ParseInducingSelection("pivoted", &untouched));
  EXPECT_EQ(untouched, InducingSelection::kStrided);
}

}  // namespace
}  // namespace twincal::calib
