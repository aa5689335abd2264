// SPDX-License-Identifier: MIT
// Accuracy regression: the paper's 2R arm (scenarios/planar2r.yaml: Table I DH errors, pose
// sensor, nonparametric GP, 30 measurements, Bullet twin), GP-UCB and integrated variance
// reduction (ivr) against random selection on the same seeds (paired: same twin, pool and
// test set per seed).
#include <algorithm>

#include "regression_support.h"

namespace twincal::regression {
namespace {

// Seeds 1..10, the full budget of 30 (a run takes ~0.4 s); pool 2000 and 200 hold-out poses
// as shipped.
const std::vector<int> kSeeds = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};

// Measured (twincal 2026-12-15, seeds 1..10, residual lengthscale floor 0.3 rad): GP-UCB
// median hold-out position RMS 3.51 mm (per seed 2.99 7.87 5.74 2.56 1.19 4.03 1.35 8.98
// 2.03 7.92 mm; seeds 11..20: median 4.09 mm, worst 7.98 mm). Random on seeds 1..10: median
// 10.44 mm (seeds 11..20: 9.35 mm). Threshold: 1.7 x the measured 3.51 mm, well below
// random's 9.35-10.44 mm.
constexpr double kMaxGpUcbMedianM = 6.0e-3;
// The worst seed: 8.98 mm measured. Without the lengthscale floor the marginal likelihood's
// memorising optimum (lengthscale 0.06-0.1 rad) left seeds 8 and 10 at 169 and 114 mm.
constexpr double kMaxGpUcbWorstM = 20e-3;
// Measured: GP-UCB beats random on 10 of seeds 1..10 (10 of seeds 11..20).
constexpr int kMinPairedWins = 8;
// Measured: the median of the per-seed ratio GP-UCB / random is 0.39 (seeds 1..10; 0.44
// on seeds 11..20).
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
  EXPECT_LE(*std::max_element(u.begin(), u.end()), kMaxGpUcbWorstM)
      << "GP-UCB worst seed's hold-out position RMS (m)";
  EXPECT_GE(wins, kMinPairedWins) << "seeds on which GP-UCB beats random";
  EXPECT_LE(Median(ratio), kMaxMedianRatio) << "median per-seed ratio GP-UCB / random";
}

// Integrated variance reduction (strategy ivr, default reference set: 256 pool candidates)
// against random on the same seeds. Measured (twincal 2026-12-16, seeds 1..10): ivr median
// 4.20 mm, worst 8.78 mm, beats random on 10 of 10 seeds, median per-seed ratio ivr / random
// 0.37; seeds 11..20: median 3.20 mm, worst 6.40 mm, 10 of 10, ratio 0.33. Thresholds as
// for GP-UCB: 1.7 x the measured median, the worst seed and the ratio with a wide margin.
constexpr double kMaxIvrMedianM = 7.0e-3;
constexpr double kMaxIvrWorstM = 20e-3;
constexpr double kMaxIvrMedianRatio = 0.7;

TEST(Planar2rRegression, IvrBeatsRandom) {
  const RunSpec ivr{"scenarios/planar2r.yaml", "ivr"};
  const RunSpec rnd{"scenarios/planar2r.yaml", "random"};
  const std::vector<double> v = FinalPositionRms("planar2r", ivr, kSeeds);
  const std::vector<double> r = FinalPositionRms("planar2r", rnd, kSeeds);
  int wins = 0;
  std::vector<double> ratio;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] < r[i]) ++wins;
    ratio.push_back(v[i] / r[i]);
  }
  std::cout << "ivr median " << Median(v) * 1e3 << " mm, random median " << Median(r) * 1e3
            << " mm, paired wins " << wins << "/" << v.size() << ", median ratio " << Median(ratio)
            << "\n";
  EXPECT_LE(Median(v), kMaxIvrMedianM) << "ivr median hold-out position RMS (m)";
  EXPECT_LE(*std::max_element(v.begin(), v.end()), kMaxIvrWorstM)
      << "ivr worst seed's hold-out position RMS (m)";
  EXPECT_GE(wins, kMinPairedWins) << "seeds on which ivr beats random";
  EXPECT_LE(Median(ratio), kMaxIvrMedianRatio) << "median per-seed ratio ivr / random";
}

}  // namespace
}  // namespace twincal::regression
