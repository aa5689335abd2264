// SPDX-License-Identifier: MIT
// The options structs validate themselves (IsValid with a message naming the field and the
// value) and are checked where they enter (constructors, factories); the strategies report
// their own capabilities.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "test_support.h"
#include "twincal/calib/calibrator.h"
#include "twincal/calib/candidate_pool.h"
#include "twincal/calib/gaussian_process.h"
#include "twincal/calib/multi_output_gp.h"
#include "twincal/calib/parametric_refresh.h"
#include "twincal/calib/pool_posterior.h"
#include "twincal/calib/residual_model.h"
#include "twincal/calib/strategy.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::calib {
namespace {

using twincal::testing::ThrownMessage;
using twincal::testing::Why;

kinematics::RobotModel TwoLink() {
  return kinematics::LoadDhYamlFile(twincal::testing::DataPath("urdf/planar2r.dh.yaml"));
}

TEST(OptionsTest, DefaultsAreValid) {
  EXPECT_EQ(Why(CalibratorOptions{}), "");
  EXPECT_EQ(Why(CandidatePoolOptions{}), "");
  EXPECT_EQ(Why(PoolRefinementOptions{}), "");
  EXPECT_EQ(Why(StrategyOptions{}), "");
  EXPECT_EQ(Why(BetaSchedule{}), "");
  EXPECT_EQ(Why(IvrOptions{}), "");
  EXPECT_EQ(Why(ResidualModelOptions{}), "");
  EXPECT_EQ(Why(ParametricStepOptions{}), "");
  EXPECT_EQ(Why(GpOptions{}), "");
  EXPECT_EQ(Why(MultiOutputGpOptions{}), "");
  EXPECT_EQ(Why(PoolPosteriorOptions{}), "");
}

TEST(OptionsTest, CalibratorOptionsNameTheFieldAndValue) {
  CalibratorOptions o;
  o.metrics_every = 0;
  EXPECT_EQ(Why(o), "CalibratorOptions: metrics_every must be >= 1, got 0");
  o = {};
  o.pool_threads = 0;
  EXPECT_EQ(Why(o), "CalibratorOptions: pool_threads must be >= 1, got 0");
  o = {};
  o.refit_every = -1;
  EXPECT_EQ(Why(o),
            "CalibratorOptions: refit_every, refit_until and parametric_every must be >= 0, got "
            "-1, 200 and 10");
  o = {};
  o.pool.size = 0;
  EXPECT_EQ(Why(o), "CalibratorOptions: CandidatePoolOptions: size must be >= 1, got 0");
  o = {};
  o.residual.initial_noise_std = 0;
  EXPECT_NE(Why(o).find("CalibratorOptions: ResidualModelOptions: initial hyperparameters must "
                        "be finite and > 0"),
            std::string::npos)
      << Why(o);
  o = {};
  o.parametric.huber_delta = -1;
  EXPECT_EQ(Why(o),
            "CalibratorOptions: ParametricStepOptions: huber_delta must be >= 0 (0: squared "
            "loss), got -1");
  o = {};
  o.parametric.payload_radius_m = 0;
  EXPECT_EQ(Why(o),
            "CalibratorOptions: ParametricStepOptions: payload_radius_m must be > 0 (+inf: no "
            "bound), got 0");
  o = {};
  o.parametric.physics.payload = true;
  o.parametric.payload_radius_m = 0.2;
  o.parametric.payload_guess_mass = 1.0;
  o.parametric.payload_guess_p_tool_com = Eigen::Vector3d(0, 0.3, 0);
  EXPECT_EQ(Why(o),
            "CalibratorOptions: ParametricStepOptions: the payload guess's centre is 0.3 m from "
            "the tool frame, beyond payload_radius_m = 0.2");
}

TEST(OptionsTest, PoolOptions) {
  CandidatePoolOptions o;
  o.range_fraction = 1.5;
  EXPECT_EQ(Why(o), "CandidatePoolOptions: range_fraction must be in (0, 1], got 1.500000");
  o = {};
  o.refine.enabled = true;
  o.refine.radius = 0;
  EXPECT_NE(Why(o).find("CandidatePoolOptions: pool refinement: radius must be in (0, 1]"),
            std::string::npos)
      << Why(o);
  o.refine.enabled = false;  // a disabled refinement is not checked
  EXPECT_EQ(Why(o), "");
}

TEST(OptionsTest, StrategyOptions) {
  StrategyOptions o;
  o.beta.delta = 1.0;
  EXPECT_EQ(Why(o), "StrategyOptions: BetaSchedule: delta must be in (0, 1), got 1");
  o = {};
  o.ivr.reference_size = 0;
  EXPECT_EQ(Why(o), "StrategyOptions: IvrOptions: reference_size must be in [1, 65536], got 0");
  o = {};
  o.ivr.box = Eigen::MatrixXd(2, 2);
  o.ivr.box << 0, 1, 1, 0;  // joint 2: min > max
  EXPECT_EQ(Why(o),
            "StrategyOptions: IvrOptions: box must be d x 2 finite [min, max] with min <= max, "
            "got 2 x 2");
  o = {};
  o.ei_xi = -0.5;
  EXPECT_EQ(Why(o), "StrategyOptions: ei_xi must be >= 0, got -0.5");
}

TEST(OptionsTest, ResidualAndParametricOptions) {
  ResidualModelOptions r;
  r.fit_max_rows = -2;
  EXPECT_EQ(Why(r), "ResidualModelOptions: fit_max_rows must be >= 0 (0: all rows), got -2");
  r = {};
  r.fit.num_starts = 0;
  EXPECT_EQ(Why(r), "ResidualModelOptions: fit: num_starts must be >= 1, got 0");
  r = {};
  r.inducing_points = 0;
  EXPECT_EQ(Why(r), "ResidualModelOptions: inducing_points must be >= 1, got 0");
  r = {};
  r.approximation = GpApproximation::kInducing;
  r.fit_max_rows = 0;
  EXPECT_NE(Why(r).find("ResidualModelOptions: fit_max_rows must be >= 1 with approximation "
                        "inducing"),
            std::string::npos)
      << Why(r);
  CalibratorOptions c;
  c.residual.approximation = GpApproximation::kInducing;
  c.residual.inducing_points = 6000;
  EXPECT_EQ(Why(c),
            "CalibratorOptions: with residual.approximation inducing, residual.inducing_points "
            "(6000) and residual.fit_max_rows (1000) must be at most max_gp_rows (5000): the "
            "inducing factor is m x m and the hyperparameter fit an exact GP");
  c.max_gp_rows = 0;  // no cap
  EXPECT_EQ(Why(c), "");
  ParametricStepOptions p;
  p.max_load_passes = -1;
  EXPECT_EQ(Why(p), "ParametricStepOptions: max_load_passes must be >= 0, got -1");
  p = {};
  p.priors.marker_m = 0;
  EXPECT_EQ(Why(p), "ParametricStepOptions: prior standard deviations must be > 0");
}

TEST(OptionsTest, GpOptions) {
  GpOptions g;
  g.jitter_initial = 0;
  EXPECT_EQ(Why(g), "GpOptions: jitter_initial must be finite and > 0, got 0");
  g = {};
  g.jitter_max = INFINITY;
  EXPECT_EQ(Why(g),
            "GpOptions: jitter_max must be finite and >= 0 (below jitter_initial: no jitter), got "
            "inf");
  g = {};
  g.jitter_max = 1e-20;  // below jitter_initial: a GP without jitter, valid ...
  EXPECT_EQ(Why(g), "");
  ResidualModelOptions no_jitter;
  no_jitter.gp.gp = g;  // ... but not for the residual model
  EXPECT_EQ(Why(no_jitter),
            "ResidualModelOptions: gp.gp.jitter_initial must be <= jitter_max (the residual GP "
            "needs its jitter), got 1e-10 and 1e-20");
  g = {};
  g = {};
  g.jitter_factor = 1;
  EXPECT_EQ(Why(g), "GpOptions: jitter_factor must be finite and > 1, got 1");
  g = {};
  g.min_pivot_ratio = NAN;
  EXPECT_EQ(Why(g), "GpOptions: min_pivot_ratio must be finite and >= 0, got nan");
  MultiOutputGpOptions m;
  m.gp.jitter_factor = 0.5;
  EXPECT_EQ(Why(m),
            "MultiOutputGpOptions: GpOptions: jitter_factor must be finite and > 1, got 0.5");
  ResidualModelOptions r;
  r.gp = m;
  EXPECT_EQ(Why(r),
            "ResidualModelOptions: MultiOutputGpOptions: GpOptions: jitter_factor must be finite "
            "and > 1, got 0.5");
  PoolPosteriorOptions p;
  p.column_capacity = -1;
  EXPECT_EQ(Why(p),
            "PoolPosteriorOptions: capacity and column_capacity must be >= 0 (0: grow as "
            "needed), got 0 and -1");
  p = {};
  p.num_threads = 0;
  EXPECT_EQ(Why(p), "PoolPosteriorOptions: num_threads must be >= 1, got 0");
  p = {};
  p.storage = static_cast<PoolStorage>(7);
  EXPECT_EQ(Why(p), "PoolPosteriorOptions: storage must be kFloat64 or kFloat32, got 7");
}

TEST(OptionsTest, GpOptionsAreCheckedWhereTheyEnter) {
  const Kernel kernel = Kernel::SquaredExponential(2);
  GpOptions g;
  g.jitter_factor = 1;
  EXPECT_EQ(ThrownMessage([&] { GaussianProcess gp(kernel, 1, g); }),
            "GaussianProcess: GpOptions: jitter_factor must be finite and > 1, got 1");
  MultiOutputGpOptions m;
  m.gp = g;
  EXPECT_EQ(ThrownMessage([&] { MultiOutputGp gp(kernel, 3, m); }),
            "MultiOutputGp: MultiOutputGpOptions: GpOptions: jitter_factor must be finite and > 1, "
            "got 1");
  PoolPosteriorOptions p;
  p.num_threads = -3;
  EXPECT_EQ(ThrownMessage([&] { PoolPosterior pool(Eigen::MatrixXd::Zero(2, 4), p); }),
            "PoolPosterior: PoolPosteriorOptions: num_threads must be >= 1, got -3");
  p = {};
  EXPECT_EQ(ThrownMessage([&] { PoolPosterior pool(Eigen::MatrixXd::Zero(2, 4), p); }), "");
}

TEST(OptionsTest, CheckedWhereTheyEnter) {
  const kinematics::RobotModel arm = TwoLink();
  CalibratorOptions c;
  c.metrics_every = 0;
  EXPECT_EQ(ThrownMessage([&] { Calibrator cal(arm, c); }),
            "Calibrator: CalibratorOptions: metrics_every must be >= 1, got 0");
  CandidatePoolOptions pool;
  pool.size = 0;
  EXPECT_EQ(ThrownMessage([&] { MakeCandidatePool(arm, pool, {}); }),
            "MakeCandidatePool: CandidatePoolOptions: size must be >= 1, got 0");
  StrategyOptions s;
  s.beta.a = 0;
  EXPECT_EQ(ThrownMessage([&] { MakeStrategy(s); }),
            "StrategyOptions: BetaSchedule: a and b must be > 0, got 0 and 1");
  ResidualModelOptions r;
  r.initial_lengthscale = -1;
  EXPECT_NE(ThrownMessage([&] {
              ResidualModel model(arm, r);
            }).find("ResidualModel: ResidualModelOptions: initial hyperparameters"),
            std::string::npos);
  ParametricStepOptions p;
  p.payload_guess_mass = -1;
  EXPECT_NE(ThrownMessage([&] {
              IdentifyParametric(arm, NominalEstimate(arm, {}), {}, p);
            }).find("IdentifyParametric: ParametricStepOptions: the payload guess"),
            std::string::npos);
}

TEST(StrategyCapabilities, AreAskedOfTheStrategies) {
  for (const std::string& name : StrategyNames()) {
    StrategyOptions o;
    o.name = name;
    const auto strategy = MakeStrategy(o);
    EXPECT_EQ(StrategyHasAcquisition(name), strategy->has_acquisition()) << name;
    EXPECT_EQ(StrategySupportsBatches(name), strategy->supports_batches()) << name;
  }
  EXPECT_EQ(StrategiesWith(&Strategy::has_acquisition), "gp-ucb, ei, batch-ucb or ivr");
  EXPECT_EQ(StrategiesWith(&Strategy::supports_batches), "random, batch-ucb or ivr");
  EXPECT_THROW(StrategySupportsBatches("gp-ucbb"), std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
