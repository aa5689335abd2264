// SPDX-License-Identifier: MIT
// Accuracy regression on non-DH distortions of the OceanWATERS lander arm in the Bullet twin,
// hybrid model, GP-UCB, reduced to 40 measurements, a pool of 2000 and 100 hold-out poses:
// compliant links sagging under gravity (scenarios/lander_bending.yaml) and a position-only
// laser tracker at an unknown placement with encoder offsets (scenarios/lander_tracker.yaml).
// Then the bending links again with the physical model, ivr in batches of 5
// (tests/regression/scenarios/lander_bending_physical.yaml).
#include <algorithm>
#include <iostream>

#include "regression_support.h"

namespace twincal::regression {
namespace {

// Seeds 2, 8 and 12 are left out: with the build of 2026-12-14 06:20 their Table I draws made
// the twin report the OceanWATERS line's first point as self-colliding (link2 / link4).
const std::vector<int> kSeeds = {1, 3, 4, 5, 6, 7, 9, 10, 11, 13};

// Bending. Measured (seeds above, 2026-12-15, parametric step warm-started from the previous
// identification): 0.180 0.119 0.171 0.271 0.118 0.166 0.146 0.157 0.139 0.152 mm, median
// 0.155 mm; initial (nominal) 132-159 mm. Restarting every identification from the nominal
// gave a median of 3.49 mm and a worst seed of 15.0 mm. Thresholds ~3 x the median and worst.
constexpr double kMaxBendingMedianM = 0.5e-3;
constexpr double kMaxBendingWorstM = 0.8e-3;

// Tracker. Measured (seeds above): 7.4 10.4 7.1 10.4 8.3 9.9 7.9 9.4 8.9 6.6 um, median
// 8.6 um; initial ~2.1 m (the tracker frame is unknown). Restarting from the nominal gave a
// median of 1.52 mm and a worst seed of 7.3 mm. Thresholds ~3.5 x the median and worst.
constexpr double kMaxTrackerMedianM = 30e-6;
constexpr double kMaxTrackerWorstM = 40e-6;

// Median and worst seed of one scenario, printed per seed (mm) for the record.
void ExpectWithin(const std::string& tag, const RunSpec& spec, const std::vector<int>& seeds,
                  double max_median_m, double max_worst_m) {
  const std::vector<double> v = FinalPositionRms(tag, spec, seeds);
  std::cout << tag << " per seed (mm):";
  for (double x : v) std::cout << " " << x * 1e3;
  const double med = Median(v), worst = *std::max_element(v.begin(), v.end());
  std::cout << "\n" << tag << " median " << med * 1e3 << " mm, worst " << worst * 1e3 << " mm\n";
  EXPECT_LE(med, max_median_m) << tag << ": median hold-out position RMS (m)";
  EXPECT_LE(worst, max_worst_m) << tag << ": worst seed's hold-out position RMS (m)";
}

TEST(LanderHybridRegression, BendingLinks) {
  ExpectWithin("lander_bending", {"scenarios/lander_bending.yaml", "gp-ucb", 40, 2000, 100}, kSeeds,
               kMaxBendingMedianM, kMaxBendingWorstM);
}

// Bending with the physical model, 60 measurements, the scenario's pool and hold-out set.
// Measured 2026-12-22, seeds 1-5: 6.34 5.92 5.40 3.80 8.77 um, median 5.92 um. Before each
// refresh restarted the physical terms from the prior (parametric_refresh.h): 5.26 8.25 111.4
// 6.14 5.87 um, seed 3's fit holding 0.04 kg with first moments of 0.2 kg m from measurement
// 20 on. Thresholds about 2x the median and 2.3x the worst.
const std::vector<int> kPhysicalSeeds = {1, 2, 3, 4, 5};
constexpr double kMaxPhysicalMedianM = 12e-6;
constexpr double kMaxPhysicalWorstM = 20e-6;

TEST(LanderHybridRegression, BendingLinksPhysicalModelIvrBatches) {
  ExpectWithin("lander_bending_physical",
               {"tests/regression/scenarios/lander_bending_physical.yaml", "ivr"}, kPhysicalSeeds,
               kMaxPhysicalMedianM, kMaxPhysicalWorstM);
}

// The lander arm from its URDF with joint-origin errors up to 1 mm and 2 mrad, bending and
// backlash on joints 2 to 4 (tests/regression/scenarios/lander_urdf_origin.yaml), ivr at the
// scenario's 100. Measured 2026-12-22, seeds 1-5: 39.0 23.0 27.6 46.1 43.1 um, median 39.0 um;
// random 24.0 143 20.5 174 49.9 um. Thresholds about 2x the median and the worst.
constexpr double kMaxUrdfOriginMedianM = 80e-6;
constexpr double kMaxUrdfOriginWorstM = 100e-6;

TEST(LanderHybridRegression, UrdfArmWithOriginErrorsIvr) {
  ExpectWithin("lander_urdf_origin", {"tests/regression/scenarios/lander_urdf_origin.yaml", "ivr"},
               kPhysicalSeeds, kMaxUrdfOriginMedianM, kMaxUrdfOriginWorstM);
}

TEST(LanderHybridRegression, PositionOnlyTracker) {
  ExpectWithin("lander_tracker", {"scenarios/lander_tracker.yaml", "gp-ucb", 40, 2000, 100}, kSeeds,
               kMaxTrackerMedianM, kMaxTrackerWorstM);
}

}  // namespace
}  // namespace twincal::regression
