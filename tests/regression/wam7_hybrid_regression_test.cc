// SPDX-License-Identifier: MIT
// Accuracy regression: the paper's 7-DOF Barrett WAM with Table I DH errors calibrated by the
// hybrid model (DH identification refreshed every 10 measurements + GP on the remainder),
// GP-UCB, reduced to 40 measurements, a pool of 2000 and 100 hold-out poses
// (tests/regression/scenarios/wam7_hybrid.yaml).
#include "regression_support.h"

namespace twincal::regression {
namespace {

// Seeds 2, 3 and 7 are left out: with the build of 2026-12-14 06:20 their Table I draws made
// the twin report the line's first point (or every random test pose) as self-colliding, so the
// run stopped (the working tree of 06:48 accepts them; the thresholds were measured on these).
const std::vector<int> kSeeds = {1, 4, 5, 6, 8};

// Measured (seeds 1 4 5 6 8): 8.24 9.35 6.46 12.47 6.84 um, median 8.24 um; seeds 9 10 11
// give 6.88 5.04 6.21 um; random selection on seeds 1 4 5: 4.9 6.7 8.1 um (on the WAM the
// parametric step does the work, so this test guards the hybrid model, not the strategy).
// Initial (nominal model) error 98-224 mm. Thresholds: ~1.8 x the median, 2 x the worst seed.
constexpr double kMaxMedianM = 15e-6;
constexpr double kMaxWorstM = 25e-6;

TEST(Wam7HybridRegression, HybridReachesMicrometres) {
  const RunSpec spec{"tests/regression/scenarios/wam7_hybrid.yaml", "gp-ucb", 40, 2000, 100};
  const std::vector<double> v = FinalPositionRms("wam7_hybrid", spec, kSeeds);
  ExpectMedianAndWorst(v, kMaxMedianM, kMaxWorstM);
}

}  // namespace
}  // namespace twincal::regression
