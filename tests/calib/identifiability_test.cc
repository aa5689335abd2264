// SPDX-License-Identifier: MIT
// Identifiability: rank-revealing QR (dense and SuiteSparseQR), observability indices, and the
// unidentifiable parameters of the paper's arms.
#include "twincal/calib/identifiability.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <algorithm>
#include <random>

#include "parametric_test_util.h"
#include "twincal/calib/geometric_parameters.h"

namespace twincal::calib {
namespace {

constexpr double kTolerance = 1e-9;  // relative, singular values and indices
constexpr uint64_t kSeed = 77;

Eigen::MatrixXd RandomMatrix(int rows, int cols, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd A(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) A(i, j) = g(rng);
  return A;
}

TEST(Identifiability, FullRankIndicesFollowTheirDefinitions) {
  std::mt19937_64 rng(kSeed);
  const int N = 20;  // measurements, 6 rows each
  const Eigen::MatrixXd J =
      RandomMatrix(6 * N, 5, rng) * Eigen::VectorXd::LinSpaced(5, 0.1, 3).asDiagonal();
  const IdentifiabilityReport r = AnalyzeIdentifiability(J, N);
  EXPECT_EQ(r.rank, 5);
  EXPECT_TRUE(r.unidentifiable.empty());
  const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(J).singularValues();
  ASSERT_EQ(r.singular_values.size(), 5);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r.singular_values[i], s[i], kTolerance * s[0]);
  const double prod = s.prod();
  EXPECT_NEAR(r.O1, std::pow(prod, 1.0 / 5) / std::sqrt(N), kTolerance * r.O1);
  EXPECT_NEAR(r.O2, s[4] / s[0], kTolerance);
  EXPECT_NEAR(r.O3, s[4], kTolerance * s[4]);
  EXPECT_NEAR(r.O4, s[4] * s[4] / s[0], kTolerance * r.O4);
  EXPECT_NEAR(r.O5, 1.0 / s.cwiseInverse().sum(), kTolerance * r.O5);
  EXPECT_NEAR(r.condition_number, s[0] / s[4], kTolerance * r.condition_number);
}

TEST(Identifiability, DependentAndZeroColumnsAreReportedByName) {
  std::mt19937_64 rng(kSeed + 1);
  Eigen::MatrixXd J = RandomMatrix(60, 6, rng);
  J.col(3) = 2 * J.col(1) - 0.5 * J.col(0);  // a combination
  J.col(5).setZero();                        // no effect at all
  const std::vector<std::string> names = {"a", "b", "c", "d", "e", "f"};
  const IdentifiabilityReport r = AnalyzeIdentifiability(J, 10, names);
  EXPECT_EQ(r.rank, 4);
  ASSERT_EQ(r.unidentifiable.size(), 2u);
  EXPECT_EQ(r.unidentifiable.back(), 5);
  EXPECT_NE(std::find(r.unidentifiable_names.begin(), r.unidentifiable_names.end(), "f"),
            r.unidentifiable_names.end());
  // The other one is one of the three dependent columns.
  const int other = r.unidentifiable.front();
  EXPECT_TRUE(other == 0 || other == 1 || other == 3) << other;
  EXPECT_NE(r.Report().find("unidentifiable (held fixed)"), std::string::npos);
}

TEST(Identifiability, SparseQrAgreesWithDenseQr) {
  std::mt19937_64 rng(kSeed + 2);
  // A block-sparse stacked Jacobian: 4 shared columns and 3 per-session columns for 5 sessions,
  // with one session column duplicated (unidentifiable).
  const int sessions = 5, rows = 30;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(sessions * rows, 4 + 3 * sessions);
  for (int s = 0; s < sessions; ++s) {
    J.block(s * rows, 0, rows, 4) = RandomMatrix(rows, 4, rng);
    J.block(s * rows, 4 + 3 * s, rows, 3) = RandomMatrix(rows, 3, rng);
  }
  J.col(4 + 3 * 2 + 1) = J.col(4 + 3 * 2);
  const IdentifiabilityReport dense = AnalyzeIdentifiability(J, sessions * 5);
  const IdentifiabilityReport sparse =
      AnalyzeIdentifiability(Eigen::SparseMatrix<double>(J.sparseView()), sessions * 5);
  EXPECT_FALSE(dense.used_sparse_qr);
  EXPECT_TRUE(sparse.used_sparse_qr);
  EXPECT_EQ(dense.rank, J.cols() - 1);
  EXPECT_EQ(sparse.rank, dense.rank);
  ASSERT_EQ(sparse.unidentifiable.size(), 1u);
  EXPECT_TRUE(sparse.unidentifiable[0] == 10 || sparse.unidentifiable[0] == 11);
  ASSERT_EQ(sparse.singular_values.size(), dense.singular_values.size());
  // Same identifiable set up to the choice within the duplicated pair: compare conditioning.
  EXPECT_NEAR(sparse.singular_values[0], dense.singular_values[0], 1e-9 * dense.singular_values[0]);
  // The dense overload switches to SPQR above its threshold.
  IdentifiabilityOptions options;
  options.sparse_threshold = 10;
  EXPECT_TRUE(AnalyzeIdentifiability(J, 25, {}, options).used_sparse_qr);
}

std::vector<std::string> UnidentifiableDh(const std::string& arm, int poses) {
  std::mt19937_64 rng(kSeed + 3);
  const kinematics::RobotModel model = testing::LoadDhArm(arm);
  const auto qs = testing::RandomConfigurations(model, poses, rng);
  Eigen::MatrixXd J(6 * poses, 4 * model.num_joints());
  for (int k = 0; k < poses; ++k) {
    J.middleRows(6 * k, 6) = GeometricParameterJacobian(model, ParameterSet::kDh, qs[k]);
  }
  return AnalyzeIdentifiability(J, poses, model.DhParameterNames()).unidentifiable_names;
}

TEST(Identifiability, PaperArms) {
  // 2R: the two joint axes are parallel (alpha = 0): d1 and d2 both shift along z.
  const auto planar = UnidentifiableDh("planar2r", 30);
  ASSERT_EQ(planar.size(), 1u);
  EXPECT_TRUE(planar[0] == "j1.d" || planar[0] == "j2.d") << planar[0];
  // WAM: consecutive axes perpendicular, every DH parameter identifiable.
  EXPECT_TRUE(UnidentifiableDh("wam7", 30).empty());
  // OceanWATERS: joints 2..6 parallel, so d2..d6 shift along one direction; only d1, d6's
  // effect along the last axis and their sum survive (4 of the parallel d's are held fixed).
  const auto ocean = UnidentifiableDh("oceanwaters6", 30);
  EXPECT_EQ(ocean.size(), 4u);
  for (const auto& n : ocean) EXPECT_EQ(n.substr(n.size() - 2), ".d") << n;
}

TEST(Identifiability, RejectsBadOptions) {
  IdentifiabilityOptions options;
  options.rank_tolerance = 0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("rank_tolerance"), std::string::npos);
  EXPECT_THROW(AnalyzeIdentifiability(Eigen::MatrixXd::Identity(3, 3), 1, {}, options),
               std::invalid_argument);
  EXPECT_THROW(AnalyzeIdentifiability(Eigen::MatrixXd::Identity(3, 3), 1, {"a"}),
               std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
