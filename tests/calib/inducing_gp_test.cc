// SPDX-License-Identifier: MIT
// The inducing-point GP (inducing_gp.h): with every row as an inducing input it is the exact
// GP; with fewer it is the DTC posterior computed directly from its dense equations.
#include "twincal/calib/inducing_gp.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "test_data.h"

namespace twincal::calib {
namespace {

// m = N against the exact GP: the two factorisations round differently, and the inducing
// path solves with L_m, the factor of K_mm without noise (condition number about 1e7 for the
// data below), so they agree to about eps * cond, far inside this.
constexpr double kAllRowsTolerance = 1e-7;  // relative to the largest |mean|; variance / sf^2
// m < N against dense inverses of the same matrices: both are exact to eps * cond(K_mm).
constexpr double kDenseTolerance = 1e-8;
constexpr std::uint64_t kSeed = 23;

Kernel TestKernel(int d) {
  Kernel k = Kernel::SquaredExponential(d, /*ard=*/true);
  Eigen::VectorXd l(d);
  for (int i = 0; i < d; ++i) l(i) = 0.5 + 0.1 * i;
  k.SetLengthscales(l);
  k.SetSignalStd(1.3);
  k.SetNoiseStd(0.1);
  return k;
}

TEST(StridedRowsTest, EvenStrideAndAllRowsWhenCountReachesN) {
  EXPECT_EQ(StridedRows(10, 4), (std::vector<int>{0, 2, 5, 7}));
  EXPECT_EQ(StridedRows(5, 5), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(StridedRows(5, 9), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_TRUE(StridedRows(5, 0).empty());
  EXPECT_TRUE(StridedRows(0, 3).empty());
}

TEST(GpApproximationTest, NamesRoundTrip) {
  for (GpApproximation a : {GpApproximation::kExact, GpApproximation::kInducing}) {
    GpApproximation parsed =
        a == GpApproximation::kExact ? GpApproximation::kInducing : GpApproximation::kExact;
    ASSERT_TRUE(ParseGpApproximation(ToString(a), &parsed));
    EXPECT_EQ(parsed, a);
  }
  GpApproximation untouched = GpApproximation::kExact;
  EXPECT_FALSE(ParseGpApproximation("sparse", &untouched));
  EXPECT_EQ(untouched, GpApproximation::kExact);
}

TEST(InducingGpTest, EveryRowInducingEqualsTheExactGp) {
  std::mt19937_64 rng(kSeed);
  const int d = 3, n = 60, p = 2;
  const Eigen::MatrixXd X = testing::UniformInputs(d, n, rng);
  const Eigen::MatrixXd Y = testing::SmoothTargets(X, p, 1e-4, rng) * 1e3;
  const Eigen::MatrixXd Xs = testing::UniformInputs(d, 40, rng);
  const Kernel k = TestKernel(d);
  GaussianProcess exact(k, p);
  ASSERT_TRUE(exact.Fit(X, Y).ok);
  ASSERT_EQ(exact.jitter(), 0.0);
  InducingGp sparse(k, p);
  const FactorReport r = sparse.Fit(X, Y, X, k);
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(sparse.jitter(), 0.0);  // else the comparison is with K_mm + jitter I
  EXPECT_EQ(sparse.num_inducing(), n);
  const GpPrediction e = exact.Predict(Xs), s = sparse.Predict(Xs);
  EXPECT_LE(testing::RelativeDifference(s.mean, e.mean), kAllRowsTolerance);
  EXPECT_LE((s.variance - e.variance).cwiseAbs().maxCoeff() / k.signal_variance(),
            kAllRowsTolerance);
  // At the training inputs too, where the variance is smallest.
  const GpPrediction et = exact.Predict(X), st = sparse.Predict(X);
  EXPECT_LE(testing::RelativeDifference(st.mean, et.mean), kAllRowsTolerance);
  EXPECT_LE((st.variance - et.variance).cwiseAbs().maxCoeff() / k.signal_variance(),
            kAllRowsTolerance);
}

TEST(InducingGpTest, FewerInducingPointsMatchTheDenseDtcEquations) {
  std::mt19937_64 rng(kSeed + 1);
  const int d = 4, n = 120, p = 3, m = 25;
  const Eigen::MatrixXd X = testing::UniformInputs(d, n, rng);
  const Eigen::MatrixXd Y = testing::SmoothTargets(X, p, 1e-4, rng) * 1e3;
  const Eigen::MatrixXd Xs = testing::UniformInputs(d, 30, rng);
  const Kernel k = TestKernel(d);
  const std::vector<int> rows = StridedRows(n, m);
  Eigen::MatrixXd Z(d, m);
  for (int i = 0; i < m; ++i) Z.col(i) = X.col(rows[i]);
  InducingGp sparse(k, p);
  ASSERT_TRUE(sparse.Fit(X, Y, Z, k).ok);
  ASSERT_EQ(sparse.jitter(), 0.0);
  // Sigma = (K_mm + sn^-2 K_mn K_nm)^-1, mean = sn^-2 K_*m Sigma K_mn Y,
  // var = k** - K_*m K_mm^-1 K_m* + K_*m Sigma K_m*, with dense inverses.
  const double sn2 = k.noise_variance();
  const Eigen::MatrixXd Kmm = k.Cross(Z, Z), Kmn = k.Cross(Z, X), Ksm = k.Cross(Xs, Z);
  const Eigen::MatrixXd Sigma = (Kmm + Kmn * Kmn.transpose() / sn2).inverse();
  const Eigen::MatrixXd mean = Ksm * Sigma * Kmn * Y / sn2;
  const Eigen::MatrixXd Kmm_inv = Kmm.inverse();
  Eigen::VectorXd var(Xs.cols());
  for (Eigen::Index j = 0; j < Xs.cols(); ++j) {
    const Eigen::VectorXd kj = Ksm.row(j).transpose();
    var(j) = k.signal_variance() - kj.dot(Kmm_inv * kj) + kj.dot(Sigma * kj);
  }
  const GpPrediction s = sparse.Predict(Xs);
  EXPECT_LE(testing::RelativeDifference(s.mean, mean), kDenseTolerance);
  EXPECT_LE((s.variance - var).cwiseAbs().maxCoeff() / k.signal_variance(), kDenseTolerance);
  // The mean-only call gives the same means and no variance.
  const GpPrediction mean_only = sparse.Predict(Xs, PredictWhat::kMeanOnly);
  EXPECT_EQ(mean_only.mean, s.mean);
  EXPECT_EQ(mean_only.variance.size(), 0);
  // A point's mean does not depend on the batch it is predicted in.
  EXPECT_EQ(sparse.Predict(Xs.col(7)).mean.row(0), s.mean.row(7));
  // The approximation is a real one, and it closes on the exact posterior as inducing rows
  // are added: the gap to the exact mean falls with m, to rounding at m = N.
  GaussianProcess exact(k, p);
  ASSERT_TRUE(exact.Fit(X, Y).ok);
  const Eigen::MatrixXd exact_mean = exact.Predict(Xs).mean;
  double previous_gap = std::numeric_limits<double>::infinity();
  for (int count : {m, 60, n}) {
    SCOPED_TRACE(count);
    const std::vector<int> r = StridedRows(n, count);
    Eigen::MatrixXd Zc(d, count);
    for (int i = 0; i < count; ++i) Zc.col(i) = X.col(r[i]);
    InducingGp g(k, p);
    ASSERT_TRUE(g.Fit(X, Y, Zc, k).ok);
    const double gap = testing::RelativeDifference(g.Predict(Xs).mean, exact_mean);
    EXPECT_LT(gap, previous_gap);
    if (count < n) {
      EXPECT_GT(gap, 1e3 * kDenseTolerance);
    } else {
      EXPECT_LE(gap, kAllRowsTolerance);
    }
    previous_gap = gap;
  }
}

TEST(InducingGpTest, RejectsBadSizesAndPredictsOnlyAfterAFit) {
  std::mt19937_64 rng(kSeed + 2);
  const Kernel k = TestKernel(2);
  InducingGp sparse(k, 1);
  EXPECT_THROW(sparse.Predict(Eigen::MatrixXd::Zero(2, 1)), std::logic_error);
  const Eigen::MatrixXd X = testing::UniformInputs(2, 10, rng);
  const Eigen::MatrixXd Y = testing::UniformMatrix(10, 1, rng);
  EXPECT_THROW(sparse.Fit(X, Y, Eigen::MatrixXd::Zero(3, 4), k), std::invalid_argument);
  EXPECT_THROW(sparse.Fit(X, Y, Eigen::MatrixXd::Zero(2, 0), k), std::invalid_argument);
  EXPECT_THROW(sparse.Fit(X, Eigen::MatrixXd::Zero(9, 1), X, k), std::invalid_argument);
  EXPECT_THROW(sparse.Fit(X, Y, X, Kernel::Matern52(2, true)), std::invalid_argument);
  EXPECT_THROW(InducingGp(k, 0), std::invalid_argument);
  ASSERT_TRUE(sparse.Fit(X, Y, X.leftCols(4), k).ok);
  EXPECT_THROW(sparse.Predict(Eigen::MatrixXd::Zero(3, 1)), std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
