// SPDX-License-Identifier: MIT
// Accuracy regression: the WAM as a real arm (scenarios/wam7_real.yaml: Table I geometric
// errors, encoder offsets, bending, backlash on joints 1 to 4, a 2 kg payload, a 10 um
// position-only tracker at an unknown placement), calibrated by the hybrid model with the MAP
// parametric step and its physical terms; and the same arm with stiff links and no backlash
// calibrated by a model that knows it (tests/regression/scenarios/wam7_rigid_known.yaml); and
// the WAM from its URDF with joint-origin errors
// (tests/regression/scenarios/wam7_real_urdf_origin.yaml).
#include "regression_support.h"

namespace twincal::regression {
namespace {

const std::vector<int> kSeeds = {1, 2, 3, 4, 5};

// Measured 2026-12-22 (budget 50, pool 2000, 100 + 50 hold-out poses, GP-UCB): 15.8 16.0 28.4
// 19.3 11.3 um, median 16.0 um, with the side's band scaled near the vertical
// (physical_model.h; seed 1 was 12.9 um before); with each refresh restarting the physical terms
// from the prior (parametric_refresh.h; over seeds 1-10 median 12.1 um, worst 28.4, against 11.5
// and 23.9 without); 14.1 11.9 16.3 8.3 9.1 um, median 11.9 um, before that. Before the backlash
// side's uncertainty entered the selection posterior (parametric_posterior.h) and the payload mass
// was bounded at 0: 11.3 25.7 33.4 16.4 31.6 um, median 25.7 (2026-12-16: 30.9). A model without
// the physical terms stops near 1 mm, the loads on the nominal geometry near 0.1 to 0.4 mm
// (docs/calibration.md). Thresholds: about 2x the median and 2x the worst seed.
constexpr double kRealMaxMedianM = 25e-6;
constexpr double kRealMaxWorstM = 35e-6;

TEST(Wam7RealRegression, PhysicalModelReachesTensOfMicrometresAt50) {
  const RunSpec spec{"scenarios/wam7_real.yaml", "gp-ucb", 50, 2000, 100};
  const std::vector<double> v = FinalPositionRms("wam7_real", spec, kSeeds);
  ExpectMedianAndWorst(v, kRealMaxMedianM, kRealMaxWorstM);
}

// The WAM from its URDF with joint-origin errors of up to 1 mm and 2 mrad (the first axis
// tilted by up to 2 mrad), a levelled tracker (calibrator.sensor_level), at 60 of the
// scenario's 100 measurements. Measured 2026-12-22 (GP-UCB): 19.5 28.1 28.2 36.0 60.2 um, median
// 28.2 um (random: 25.6 21.2 115 38.0 142 um). With gravity fixed
// in the base frame and the side's full band on the tilted joint 1, 229 277 277 298 270 um.
constexpr double kUrdfOriginMaxMedianM = 60e-6;
constexpr double kUrdfOriginMaxWorstM = 120e-6;

TEST(Wam7RealRegression, UrdfArmWithOriginErrorsAndALevelledTrackerAt60) {
  const RunSpec spec{"tests/regression/scenarios/wam7_real_urdf_origin.yaml", "gp-ucb", 60};
  const std::vector<double> v = FinalPositionRms("wam7_real_urdf_origin", spec, kSeeds);
  ExpectMedianAndWorst(v, kUrdfOriginMaxMedianM, kUrdfOriginMaxWorstM);
}

// Measured 2026-12-16 (the scenario's budget 50, pool 5000, 300 + 50 hold-out poses, GP-UCB):
// 8.6 8.0 9.2 6.9 8.9 um (seeds 1-10: median 8.3, worst 9.2 um), at the statistical floor of
// 34 unknowns from 150 residuals at 10 um, sqrt(3 x 34 / 150) x 10 um = 8.2 um. Thresholds:
// the 10 um for the median and 1.5x it for the worst seed.
constexpr double kRigidMaxMedianM = 10e-6;
constexpr double kRigidMaxWorstM = 15e-6;

TEST(Wam7RealRegression, RigidArmReachesTenMicrometresAt50) {
  const RunSpec spec{"tests/regression/scenarios/wam7_rigid_known.yaml", "gp-ucb"};
  const std::vector<double> v = FinalPositionRms("wam7_rigid_known", spec, kSeeds);
  ExpectMedianAndWorst(v, kRigidMaxMedianM, kRigidMaxWorstM);
}

}  // namespace
}  // namespace twincal::regression
