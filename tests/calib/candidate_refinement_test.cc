// SPDX-License-Identifier: MIT
// Local refinement of the candidate pool: centre choice, box and safety filtering,
// determinism in (seed, round), the spread of the perturbations.
#include "twincal/calib/candidate_refinement.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace twincal::calib {
namespace {

constexpr std::uint64_t kSeed = 17;
constexpr int kDim = 3;
// Relative tolerance on the sample standard deviation of the perturbations: with 4000 draws
// per joint its relative standard error is 1 / sqrt(2 * 4000) = 1.1%, so 6% is > 5 sigma.
constexpr double kStdRelTol = 0.06;

Eigen::MatrixXd Box() {
  Eigen::MatrixXd box(kDim, 2);
  box << -1.0, 1.0, -2.0, 2.0, 0.0, 0.5;
  return box;
}

// A 3 x 5 pool inside Box() and a score that ranks candidate 3 first, then 1, 4, 0, 2.
struct Fixture {
  Eigen::MatrixXd pool;
  Eigen::VectorXd score;
  std::vector<bool> taken;
  Fixture() : pool(kDim, 5), score(5), taken(5, false) {
    pool << -0.9, -0.5, 0.0, 0.5, 0.95,  //
        -1.5, -1.0, 0.0, 1.0, 1.9,       //
        0.05, 0.1, 0.25, 0.3, 0.45;
    score << 0.4, 0.8, 0.1, 0.9, 0.6;
  }
};

PoolRefinementOptions Options(int centers, int per_center, double radius) {
  PoolRefinementOptions o;
  o.enabled = true;
  o.centers = centers;
  o.per_center = per_center;
  o.radius = radius;
  return o;
}

bool InBox(const Eigen::VectorXd& q, const Eigen::MatrixXd& box) {
  return (q.array() >= box.col(0).array()).all() && (q.array() <= box.col(1).array()).all();
}

TEST(BestUntakenTest, OrdersByScoreSkipsTakenAndNonFiniteBreaksTiesByIndex) {
  Fixture f;
  EXPECT_EQ(BestUntaken(f.score, f.taken, 3), (std::vector<int>{3, 1, 4}));
  f.taken[3] = true;
  f.score[1] = std::numeric_limits<double>::quiet_NaN();
  f.score[0] = 0.6;  // tie with candidate 4: the lower index first
  EXPECT_EQ(BestUntaken(f.score, f.taken, 10), (std::vector<int>{0, 4, 2}));
  EXPECT_TRUE(BestUntaken(f.score, f.taken, 0).empty());
  EXPECT_THROW(BestUntaken(f.score, std::vector<bool>(4, false), 1), std::invalid_argument);
}

TEST(RefineCandidatesTest, KeepsOnlyInBoxAndSafeDrawsAndCountsTheRest) {
  const Fixture f;
  const Eigen::MatrixXd box = Box();
  auto safe = [](const Eigen::VectorXd& q) { return q[0] < 0.6; };
  // A wide radius around candidates close to the box's faces: many draws leave it.
  const RefinedCandidates r =
      RefineCandidates(f.pool, f.score, f.taken, box, Options(3, 200, 0.2), kSeed, 1, safe);
  EXPECT_EQ(r.centers, (std::vector<int>{3, 1, 4}));
  EXPECT_EQ(r.drawn, 600);
  EXPECT_GT(r.rejected_out_of_box, 0);
  EXPECT_GT(r.rejected_unsafe, 0);
  EXPECT_GT(r.q.cols(), 0);
  EXPECT_EQ(r.q.cols() + r.rejected_out_of_box + r.rejected_unsafe, r.drawn);
  for (Eigen::Index j = 0; j < r.q.cols(); ++j) {
    EXPECT_TRUE(InBox(r.q.col(j), box)) << r.q.col(j).transpose();
    EXPECT_TRUE(safe(r.q.col(j))) << r.q.col(j).transpose();
  }
}

TEST(RefineCandidatesTest, DeterministicInSeedAndRound) {
  const Fixture f;
  const PoolRefinementOptions o = Options(2, 16, 0.05);
  const RefinedCandidates a = RefineCandidates(f.pool, f.score, f.taken, Box(), o, kSeed, 4, {});
  const RefinedCandidates b = RefineCandidates(f.pool, f.score, f.taken, Box(), o, kSeed, 4, {});
  const RefinedCandidates other_round =
      RefineCandidates(f.pool, f.score, f.taken, Box(), o, kSeed, 5, {});
  const RefinedCandidates other_seed =
      RefineCandidates(f.pool, f.score, f.taken, Box(), o, kSeed + 1, 4, {});
  ASSERT_EQ(a.q.cols(), b.q.cols());
  EXPECT_TRUE(a.q.isApprox(b.q, 0.0));  // bit-identical: a resumed run refines the same way
  EXPECT_FALSE(other_round.q.cols() == a.q.cols() && other_round.q.isApprox(a.q, 0.0));
  EXPECT_FALSE(other_seed.q.cols() == a.q.cols() && other_seed.q.isApprox(a.q, 0.0));
}

TEST(RefineCandidatesTest, PerturbationStdIsRadiusTimesTheJointRange) {
  constexpr int kDraws = 4000;
  constexpr double kRadius = 0.01;  // small: draws around the centre stay in the box
  Eigen::MatrixXd pool(kDim, 1);
  pool << 0.0, 0.0, 0.25;
  const Eigen::VectorXd score = Eigen::VectorXd::Ones(1);
  const Eigen::MatrixXd box = Box();
  const RefinedCandidates r = RefineCandidates(pool, score, std::vector<bool>(1, false), box,
                                               Options(1, kDraws, kRadius), kSeed, 1, {});
  ASSERT_EQ(r.q.cols(), kDraws);
  const Eigen::MatrixXd d = r.q.colwise() - pool.col(0);
  for (int i = 0; i < kDim; ++i) {
    const double expected = kRadius * (box(i, 1) - box(i, 0));
    const double sample = std::sqrt(d.row(i).squaredNorm() / kDraws);
    EXPECT_NEAR(sample / expected, 1.0, kStdRelTol) << "joint " << i;
  }
}

TEST(RefineCandidatesTest, BadOptionsAndSizesThrow) {
  const Fixture f;
  EXPECT_THROW(RefineCandidates(f.pool, f.score, f.taken, Box(), Options(0, 8, 0.05), kSeed, 1, {}),
               std::invalid_argument);
  EXPECT_THROW(RefineCandidates(f.pool, f.score, f.taken, Box(), Options(4, 0, 0.05), kSeed, 1, {}),
               std::invalid_argument);
  EXPECT_THROW(RefineCandidates(f.pool, f.score, f.taken, Box(), Options(4, 8, 0.0), kSeed, 1, {}),
               std::invalid_argument);
  EXPECT_THROW(RefineCandidates(f.pool, f.score, f.taken, Box(), Options(4, 8, 1.5), kSeed, 1, {}),
               std::invalid_argument);
  EXPECT_THROW(
      RefineCandidates(f.pool, f.score.head(4), f.taken, Box(), Options(4, 8, 0.05), kSeed, 1, {}),
      std::invalid_argument);
  PoolRefinementOptions off = Options(0, 0, -1.0);
  off.enabled = false;
  EXPECT_NO_THROW(CheckRefinementOptions(off));  // not checked while disabled
}

}  // namespace
}  // namespace twincal::calib
