// SPDX-License-Identifier: MIT
// Accuracy regression: the paper's 2R arm (scenarios/planar2r.yaml: Table I DH errors, pose
// sensor, nonparametric GP, 30 measurements, Bullet twin), GP-UCB against random selection on
// the same seeds (paired: same twin, pool and test set per seed).
#include "regression_support.h"

namespace twincal::regression {
namespace {

// Seeds 1..10, the full budget of 30 (a run takes ~0.4 s); pool 2000 and 200 hold-out poses
// as shipped.
const std::vector<int> kSeeds = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};

// Measured (twincal 2026-12, seeds 1..10): GP-UCB median hold-out position RMS 3.41 mm
// (per seed 2.99 7.79 3.99 2.56 1.07 3.82 1.76 168.8 2.03 114.0 mm; seeds 11..20 give a
// median of 4.15 mm). Random on seeds 1..10: median 10.44 mm (seeds 11..20: 9.35 mm).
// Threshold: 1.76 x the measured 3.41 mm, well below random's 9.35-10.44 mm.
constexpr double kMaxGpUcbMedianM = 6.0e-3;
// Measured: GP-UCB beats random on 8 of seeds 1..10 (10 of seeds 11..20).
constexpr int kMinPairedWins = 7;
// Measured: the median of the per-seed ratio GP-UCB / random is 0.48 (seeds 1..10).
constexpr double kMaxMedianRatio = 0.7;

TEST(Planar2rRegression, GpUcbBeatsRandomAndReachesMillimetres) {
  const RunSpec ucb{"scenarios/planar2r.yaml", "gp-ucb"};
  const RunSpec rnd{"scenarios/planar2r.yaml", "random"};
  const std::vector<double> u = FinalPositionRms("planar2r", ucb, kSeeds);
  const std::vector<double> r = FinalPositionRms("planar2r", rnd, kSeeds);
  int wins = 0;
  std::vector<double> ratio;
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (u[i] < r[i]) ++wins;
    ratio.push_back(u[i] / r[i]);
  }
  const double med = Median(u);
  std::cout << "GP-UCB median " << med * 1e3 << " mm, random median " << Median(r) * 1e3
            << " mm, paired wins " << wins << "/" << u.size() << ", median ratio " << Median(ratio)
            << "\n";
  EXPECT_LE(med, kMaxGpUcbMedianM) << "GP-UCB median hold-out position RMS (m)";
  EXPECT_GE(wins, kMinPairedWins) << "seeds on which GP-UCB beats random";
  EXPECT_LE(Median(ratio), kMaxMedianRatio) << "median per-seed ratio GP-UCB / random";
}

}  // namespace
}  // namespace twincal::regression
