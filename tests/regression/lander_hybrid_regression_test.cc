// SPDX-License-Identifier: MIT
// Accuracy regression on non-DH distortions of the OceanWATERS lander arm in the Bullet twin,
// hybrid model, GP-UCB, reduced to 40 measurements, a pool of 2000 and 100 hold-out poses:
// compliant links sagging under gravity (scenarios/lander_bending.yaml) and a position-only
// laser tracker at an unknown placement with encoder offsets (scenarios/lander_tracker.yaml).
#include "regression_support.h"

namespace twincal::regression {
namespace {

// Seeds 2, 8 and 12 are left out: with the build of 2026-12-14 06:20 their Table I draws made
// the twin report the OceanWATERS line's first point as self-colliding (link2 / link4).
const std::vector<int> kSeeds = {1, 3, 4, 5, 6, 7, 9, 10, 11, 13};

// Bending. Measured (seeds above): 0.52 1.03 3.40 9.42 0.85 15.0 1.55 7.26 3.58 12.2 mm,
// median 3.49 mm; initial (nominal) 132-159 mm. The spread between seeds is wide (a budget of
// 80 does not narrow it: 1.19 0.96 2.52 7.29 0.74 mm on seeds 1 3 4 5 6). Threshold ~1.7 x.
constexpr double kMaxBendingMedianM = 6.0e-3;

// Tracker. Measured (seeds above): 0.98 0.68 2.74 7.31 0.93 2.07 0.91 0.33 6.61 5.90 mm,
// median 1.52 mm; initial ~2.1 m (the tracker frame is unknown). Threshold ~2 x.
constexpr double kMaxTrackerMedianM = 3.0e-3;

TEST(LanderHybridRegression, BendingLinks) {
  const RunSpec spec{"scenarios/lander_bending.yaml", "gp-ucb", 40, 2000, 100};
  const double med = Median(FinalPositionRms("lander_bending", spec, kSeeds));
  std::cout << "bending median " << med * 1e3 << " mm\n";
  EXPECT_LE(med, kMaxBendingMedianM) << "median hold-out position RMS (m)";
}

TEST(LanderHybridRegression, PositionOnlyTracker) {
  const RunSpec spec{"scenarios/lander_tracker.yaml", "gp-ucb", 40, 2000, 100};
  const double med = Median(FinalPositionRms("lander_tracker", spec, kSeeds));
  std::cout << "tracker median " << med * 1e3 << " mm\n";
  EXPECT_LE(med, kMaxTrackerMedianM) << "median hold-out position RMS (m)";
}

}  // namespace
}  // namespace twincal::regression
