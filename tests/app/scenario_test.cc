// SPDX-License-Identifier: MIT
#include "scenario.h"

#include <filesystem>
#include <limits>

#include "scenario_problems.h"
#include "test_support.h"

namespace twincal::app {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;

// A valid 2R scenario; tests append or replace lines.
std::string Base() {
  return "name: t\n"                            // 1
         "robot:\n"                             // 2
         "  file: planar2r.dh.yaml\n"           // 3
         "simulator: kinematic\n"               // 4
         "budget: 10\n"                         // 5
         "test_set: {size: 5, line: false}\n";  // 6
}

TEST(ScenarioTest, MinimalScenarioIsValidWithDefaults) {
  const Scenario s = LoadScenarioString(Base(), "s.yaml", kUrdfDir);
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.calibrator.budget, 10);
  EXPECT_EQ(s.simulator, "kinematic");
  EXPECT_EQ(s.strategy.name, "gp-ucb");
  EXPECT_EQ(s.robot_file, kUrdfDir + "/planar2r.dh.yaml");
  EXPECT_FALSE(s.test_set.line.enabled);
  EXPECT_EQ(s.calibrator.pool.seed, s.PoolSeed());
}

TEST(ScenarioTest, EveryShippedScenarioValidates) {
  int count = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(TWINCAL_SOURCE_DIR) + "/scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    EXPECT_NO_THROW(LoadScenario(e.path().string())) << e.path();
    ++count;
  }
  EXPECT_GE(count, 8);
}

TEST(ScenarioTest, BadBacklashAngleNamesLineAndField) {
  const auto p = Problems(Base() +
                          "distortions:\n"                // 7
                          "  backlash:\n"                 // 8
                          "    joints: [0.001, abc]\n");  // 9
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0],
            "s.yaml:9: distortions.backlash.joints[1]: expected an angle in [0, 0.5) rad (the "
            "twin's range), got \"abc\"");
}

// validate must refuse what run (the twin) refuses: a backlash at or past 0.5 rad.
TEST(ScenarioTest, BacklashOutsideTheTwinsRangeIsRefused) {
  const auto p = Problems(Base() +
                          "distortions:\n"             // 7
                          "  backlash:\n"              // 8
                          "    joints: [10, 0.5]\n");  // 9
  ASSERT_EQ(p.size(), 2u);
  EXPECT_THAT(p[0], ::testing::HasSubstr("s.yaml:9: distortions.backlash.joints[0]"));
  EXPECT_THAT(p[1], ::testing::HasSubstr("s.yaml:9: distortions.backlash.joints[1]"));
}

TEST(ScenarioTest, DuplicateKeyIsAnError) {
  const auto p = Problems(Base() + "budget: 20\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0], "s.yaml:7: budget: duplicate key (first given at line 5); give each key once");
  const auto nested = Problems(Base() + "calibrator: {pool: {size: 5, size: 6}}\n");
  ASSERT_EQ(nested.size(), 1u);
  EXPECT_THAT(nested[0], ::testing::HasSubstr("s.yaml:7: calibrator.pool.size: duplicate key"));
}

TEST(ScenarioTest, PoolSizeCapNamesTheField) {
  // The same cap (run_limits.h) holds for --pool-size; the bad-input suite checks that one.
  const auto p = Problems(Base() + "calibrator: {pool: {size: 100000000}}\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_THAT(p[0], ::testing::HasSubstr("s.yaml:7: calibrator.pool.size"));
}

TEST(ScenarioTest, UnknownKeySuggestsNearMiss) {
  const auto p = Problems(Base() + "budjet: 3\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0], "s.yaml:7: budjet: unknown key 'budjet' (did you mean 'budget'?)");
}

TEST(ScenarioTest, UnknownNestedKeyAndFarMissHasNoSuggestion) {
  const auto p = Problems(Base() + "sensor:\n  typ: pose\n  colour: red\n");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0], "s.yaml:8: sensor.typ: unknown key 'typ' (did you mean 'type'?)");
  EXPECT_EQ(p[1], "s.yaml:9: sensor.colour: unknown key 'colour'");
}

TEST(ScenarioTest, ReportsEveryProblemAtOnce) {
  const std::string text =
      "name: t\n"                              // 1
      "robot:\n"                               // 2
      "  file: planar2r.dh.yaml\n"             // 3
      "simulator: kinematic\n"                 // 4
      "budget: -3\n"                           // 5
      "strategy:\n"                            // 6
      "  name: gp-ubc\n"                       // 7
      "  beta: {delta: 2}\n"                   // 8
      "calibrator:\n"                          // 9
      "  model: semiparametric\n"              // 10
      "  pool: {size: 0}\n"                    // 11
      "sensor: {sigma_position: -1}\n"         // 12
      "distortions:\n"                         // 13
      "  encoder_offsets: [0.1, 0.2, 0.3]\n";  // 14
  const auto p = Problems(text);
  EXPECT_THAT(p, Contains("s.yaml:5: budget: expected a positive number of measurements, got "
                          "\"-3\""));
  EXPECT_THAT(p, Contains("s.yaml:7: strategy.name: expected one of gp-ucb, ei, random, "
                          "d-optimal, batch-ucb, ivr, got \"gp-ubc\" (did you mean 'gp-ucb'?)"));
  EXPECT_THAT(p, Contains("s.yaml:8: strategy.beta.delta: expected a probability in (0, 1), "
                          "got \"2\""));
  EXPECT_THAT(p, Contains("s.yaml:10: calibrator.model: expected one of nonparametric, hybrid, "
                          "parametric, got \"semiparametric\""));
  EXPECT_THAT(p, Contains("s.yaml:11: calibrator.pool.size: expected a positive number of "
                          "candidates, got \"0\""));
  // The twin's own range check (SensorOptions::IsValid), at the field's line.
  EXPECT_THAT(p, Contains("s.yaml:12: sensor.sigma_position: expected a finite value >= 0 (m), "
                          "got -1"));
  EXPECT_THAT(p, Contains("s.yaml:14: distortions.encoder_offsets: expected 2 values (one per "
                          "joint of planar2r), got 3"));
  EXPECT_EQ(p.size(), 7u);
}

TEST(ScenarioTest, MissingRequiredFields) {
  const auto p = Problems("description: x\n");
  EXPECT_THAT(p, Contains("s.yaml:1: name: required (a short name for the scenario)"));
  EXPECT_THAT(p, Contains("s.yaml:1: budget: required (the number of measurements)"));
  EXPECT_THAT(p, Contains("s.yaml:1: robot: required (robot.file: a URDF or DH YAML file)"));
}

TEST(ScenarioTest, MissingRobotFile) {
  std::string text = Base();
  text.replace(text.find("planar2r.dh.yaml"), 16, "nope.urdf");
  const auto p = Problems(text);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0], "s.yaml:3: robot.file: no such file: " + kUrdfDir + "/nope.urdf");
}

TEST(ScenarioTest, WrongTypes) {
  const auto p = Problems(Base() +
                          "calibrator:\n"                               // 7
                          "  ard: maybe\n"                              // 8
                          "  pool: [1, 2]\n"                            // 9
                          "environment:\n"                              // 10
                          "  gravity: [0, 0]\n"                         // 11
                          "  keep_out:\n"                               // 12
                          "    - {min: [1, 1, 1], max: [0, 2, 2]}\n");  // 13
  EXPECT_THAT(p, Contains("s.yaml:8: calibrator.ard: expected true or false, got \"maybe\""));
  EXPECT_THAT(p, Contains("s.yaml:9: calibrator.pool: expected a mapping, got a list"));
  EXPECT_THAT(p, Contains("s.yaml:11: environment.gravity: expected 3 values, got 2"));
  EXPECT_THAT(p, Contains("s.yaml:13: environment.keep_out[0]: expected min < max on every axis"));
  EXPECT_EQ(p.size(), 4u);
}

TEST(ScenarioTest, ExternalSourceRefusesDistortionsAndTestSet) {
  const std::string external =
      "name: t\nrobot:\n  file: planar2r.dh.yaml\nsimulator: kinematic\nbudget: 10\n"
      "source: external\n";  // 6
  EXPECT_TRUE(LoadScenarioString(external, "s.yaml", kUrdfDir).external);
  EXPECT_FALSE(LoadScenarioString(Base(), "s.yaml", kUrdfDir).external);
  const auto p = Problems(external +
                          "distortions: {encoder_offsets: [0.01, 0.0]}\n"  // 7
                          "test_set: {size: 5}\n");                        // 8
  EXPECT_THAT(p, Contains(HasSubstr("s.yaml:7: distortions: source: external takes its "
                                    "measurements from outside")));
  EXPECT_THAT(p, Contains(HasSubstr("s.yaml:8: test_set: source: external has no truth")));
  std::string bad = external;
  bad.replace(bad.find("external"), 8, "outside");
  EXPECT_THAT(Problems(bad), Contains(HasSubstr("s.yaml:6: source:")));
}

TEST(ScenarioTest, CrossFieldChecks) {
  const auto p = Problems(Base() +
                          "distortions: {payload: {mass: 1.0}}\n"  // 7
                          "sensor: {kind: position}\n");           // 8
  EXPECT_THAT(p, Contains(HasSubstr("s.yaml:4: simulator: bending, backlash and payload need "
                                    "simulator: bullet")));
  EXPECT_THAT(p, Contains("s.yaml:8: calibrator.outputs: a position-only sensor needs outputs: "
                          "position"));
}

// calibrator.payload_radius: unbounded by default, parsed, positive, and no payload guess
// beyond it when the payload is estimated; calibrator.restart_physics: on by default.
TEST(ScenarioTest, PayloadRadiusAndRestartParsedAndChecked) {
  const auto radius = [](const std::string& calibrator) {
    return LoadScenarioString(Base() + calibrator, "s.yaml", kUrdfDir)
        .calibrator.parametric.payload_radius_m;
  };
  EXPECT_EQ(radius(""), std::numeric_limits<double>::infinity());
  EXPECT_EQ(radius("calibrator: {payload_radius: 0.3}\n"), 0.3);
  EXPECT_TRUE(LoadScenarioString(Base(), "s.yaml", kUrdfDir).calibrator.parametric.restart_physics);
  EXPECT_FALSE(LoadScenarioString(Base(), "s.yaml", kUrdfDir).calibrator.parametric.sensor_level);
  EXPECT_TRUE(LoadScenarioString(Base() + "calibrator: {sensor_level: true}\n", "s.yaml", kUrdfDir)
                  .calibrator.parametric.sensor_level);
  EXPECT_THAT(Problems(Base() + "calibrator: {sensor_level: 2}\n"),
              Contains(HasSubstr("s.yaml:7: calibrator.sensor_level: expected")));
  EXPECT_FALSE(
      LoadScenarioString(Base() + "calibrator: {restart_physics: false}\n", "s.yaml", kUrdfDir)
          .calibrator.parametric.restart_physics);
  EXPECT_THAT(Problems(Base() + "calibrator: {payload_radius: 0}\n"),
              Contains("s.yaml:7: calibrator.payload_radius: expected a positive distance in m "
                       "(the payload's centre of mass from the tool frame), got \"0\""));
  const auto p = Problems(Base() +
                          "calibrator:\n"                                            // 7
                          "  physics: [payload]\n"                                   // 8
                          "  payload_radius: 0.2\n"                                  // 9
                          "  payload_guess: {mass: 1, p_tool_com: [0, 0.3, 0]}\n");  // 10
  EXPECT_THAT(p, Contains("s.yaml:10: calibrator.payload_guess.p_tool_com: the centre is 0.3 m "
                          "from the tool frame, beyond calibrator.payload_radius (0.2 m)"));
}

TEST(ScenarioTest, PoolRefinementIsOffByDefaultAndParsed) {
  EXPECT_FALSE(LoadScenarioString(Base(), "s.yaml", kUrdfDir).calibrator.pool.refine.enabled);
  const Scenario on =
      LoadScenarioString(Base() + "calibrator: {pool: {refine: true}}\n", "s.yaml", kUrdfDir);
  const calib::PoolRefinementOptions defaults;
  EXPECT_TRUE(on.calibrator.pool.refine.enabled);
  EXPECT_EQ(on.calibrator.pool.refine.centers, defaults.centers);
  const Scenario given = LoadScenarioString(
      Base() +
          "calibrator:\n"
          "  pool: {size: 500, refine: {centers: 2, per_center: 5, radius: 0.1}}\n"
          "strategy: {name: ei}\n",
      "s.yaml", kUrdfDir);
  const auto& r = given.calibrator.pool.refine;
  EXPECT_TRUE(r.enabled);
  EXPECT_EQ(r.centers, 2);
  EXPECT_EQ(r.per_center, 5);
  EXPECT_EQ(r.radius, 0.1);
  EXPECT_FALSE(LoadScenarioString(Base() + "calibrator: {pool: {refine: {enabled: false}}}\n",
                                  "s.yaml", kUrdfDir)
                   .calibrator.pool.refine.enabled);
}

TEST(ScenarioTest, BadPoolRefinementNamesTheField) {
  const auto p = Problems(Base() +
                          "calibrator:\n"                                             // 7
                          "  pool:\n"                                                 // 8
                          "    refine: {centers: 0, per_centre: 8, radius: 1.5}\n");  // 9
  EXPECT_THAT(p, Contains("s.yaml:9: calibrator.pool.refine.centers: expected a positive "
                          "number of candidates refined per round, got \"0\""));
  EXPECT_THAT(p, Contains("s.yaml:9: calibrator.pool.refine.per_centre: unknown key "
                          "'per_centre' (did you mean 'per_center'?)"));
  EXPECT_THAT(p, Contains("s.yaml:9: calibrator.pool.refine.radius: expected a fraction of "
                          "each joint's pool range in (0, 1], got \"1.5\""));
}

// The residual GPs' lengthscale floor is the residual model's (0.3 rad), not the generic
// GP's; calibrator.lengthscale_bounds overrides both bounds and is checked.
TEST(ScenarioTest, LengthscaleBoundsDefaultAndOverride) {
  const auto& fit = LoadScenarioString(Base(), "s.yaml", kUrdfDir).calibrator.residual.fit;
  EXPECT_EQ(fit.bounds.lengthscale_min, calib::kResidualLengthscaleMin);
  EXPECT_EQ(fit.bounds.lengthscale_max, calib::HyperparameterBounds{}.lengthscale_max);
  const auto& given = LoadScenarioString(Base() + "calibrator: {lengthscale_bounds: [0.05, 20]}\n",
                                         "s.yaml", kUrdfDir)
                          .calibrator.residual.fit.bounds;
  EXPECT_EQ(given.lengthscale_min, 0.05);
  EXPECT_EQ(given.lengthscale_max, 20.0);
  EXPECT_THAT(Problems(Base() + "calibrator: {lengthscale_bounds: [2, 1]}\n"),
              Contains("s.yaml:7: calibrator.lengthscale_bounds: expected [min, max] with min "
                       "<= max, got [2, 1]"));
  EXPECT_THAT(Problems(Base() + "calibrator: {lengthscale_bounds: [0.3]}\n"),
              Contains("s.yaml:7: calibrator.lengthscale_bounds: expected 2 values, got 1"));
  EXPECT_THAT(Problems(Base() + "calibrator: {lengthscale_bounds: [0, 1]}\n"),
              Contains("s.yaml:7: calibrator.lengthscale_bounds[0]: expected a positive "
                       "lengthscale in rad, got \"0\""));
}

TEST(ScenarioTest, PoolRefinementNeedsAStrategyWithAnAcquisition) {
  for (const std::string name : {"random", "d-optimal"}) {
    const auto p = Problems(Base() +
                            "calibrator: {pool: {refine: true}}\n"  // 7
                            "strategy: {name: " +
                            name + "}\n");
    ASSERT_EQ(p.size(), 1u) << name;
    EXPECT_EQ(p[0],
              "s.yaml:7: calibrator.pool.refine: refining the pool around the best candidates "
              "needs a strategy with an acquisition (gp-ucb, ei, batch-ucb or ivr), got " +
                  name + " (remove the refine block or set it to false)");
  }
  EXPECT_TRUE(Problems(Base() + "calibrator: {pool: {refine: true}}\n"
                                "strategy: {name: batch-ucb, batch_size: 4}\n")
                  .empty());
}

TEST(ScenarioTest, IvrReferenceSetParsed) {
  const Scenario pool =
      LoadScenarioString(Base() + "strategy: {name: ivr, batch_size: 3}\n", "s.yaml", kUrdfDir);
  EXPECT_EQ(pool.strategy.name, "ivr");
  EXPECT_EQ(pool.calibrator.batch_size, 3);
  EXPECT_EQ(pool.strategy.ivr.reference_size, calib::IvrOptions{}.reference_size);
  EXPECT_EQ(pool.strategy.ivr.box.size(), 0);
  EXPECT_EQ(pool.strategy.ivr.reference.size(), 0);
  const Scenario box = LoadScenarioString(
      Base() +
          "strategy: {name: ivr, ivr: {reference_size: 100, box: {min: [-1, 0], max: [1, 2]}}}\n",
      "s.yaml", kUrdfDir);
  EXPECT_EQ(box.strategy.ivr.reference_size, 100);
  ASSERT_EQ(box.strategy.ivr.box.rows(), 2);
  EXPECT_EQ(box.strategy.ivr.box(1, 0), 0.0);
  EXPECT_EQ(box.strategy.ivr.box(1, 1), 2.0);
  const Scenario given = LoadScenarioString(
      Base() + "strategy: {name: ivr, ivr: {configurations: [[0, 1], [0.5, -0.5], [1, 1]]}}\n",
      "s.yaml", kUrdfDir);
  ASSERT_EQ(given.strategy.ivr.reference.cols(), 3);
  EXPECT_EQ(given.strategy.ivr.reference(1, 1), -0.5);
}

TEST(ScenarioTest, BadIvrReferenceSetNamesTheField) {
  auto p = Problems(Base() +
                    "strategy:\n"                                  // 7
                    "  name: ivr\n"                                // 8
                    "  ivr:\n"                                     // 9
                    "    reference_size: 0\n"                      // 10
                    "    box: {min: [0, 1], max: [1, 0.5]}\n"      // 11
                    "    configurations: [[0, 1], [0, 1, 2]]\n");  // 12
  EXPECT_THAT(p, Contains("s.yaml:10: strategy.ivr.reference_size: expected a number of "
                          "reference configurations, got \"0\""));
  EXPECT_THAT(p, Contains("s.yaml:12: strategy.ivr.configurations: give either box or "
                          "configurations, not both"));
  EXPECT_THAT(p, Contains(HasSubstr("s.yaml:11: strategy.ivr.box.max[1]: expected max >= min")));
  EXPECT_THAT(p, Contains("s.yaml:12: strategy.ivr.configurations[1]: expected 2 values (one "
                          "per joint of planar2r), got 3"));
  p = Problems(Base() + "strategy: {name: ivr, ivr: {box: {min: [0, 1]}, refrence_size: 4}}\n");
  EXPECT_THAT(p, Contains("s.yaml:7: strategy.ivr.box.max: required (a joint value in rad per "
                          "joint)"));
  EXPECT_THAT(p, Contains(HasSubstr("s.yaml:7: strategy.ivr.refrence_size: unknown key")));
  EXPECT_THAT(Problems(Base() + "strategy: {name: ei, batch_size: 2}\n"),
              Contains("s.yaml:7: strategy.batch_size: batch_size > 1 needs strategy random, "
                       "batch-ucb or ivr, got ei"));
}

TEST(ScenarioTest, GeometricBoundsAndValuesExclusive) {
  const auto p = Problems(Base() +
                          "distortions:\n"
                          "  geometric:\n"  // 8
                          "    bounds: planar2r.bounds.yaml\n"
                          "    values: [{d: 0.1}, {d: 0.2}]\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0],
            "s.yaml:9: distortions.geometric: give one of bounds (random DH errors), origin "
            "(random joint-origin errors) or values, not several");
  EXPECT_THAT(Problems(Base() + "distortions:\n"
                                "  geometric:\n"  // 8
                                "    bounds: planar2r.bounds.yaml\n"
                                "    origin: {length: 0.001, angle: 0.002}\n"),
              Contains(HasSubstr("s.yaml:9: distortions.geometric: give one of")));
}

// distortions.geometric.origin: both half-widths required, each a non-negative number.
TEST(ScenarioTest, GeometricOriginBoundsChecked) {
  const auto p = Problems(Base() +
                          "distortions:\n"
                          "  geometric:\n"
                          "    origin: {length: -0.001}\n");  // 9
  EXPECT_THAT(p, Contains("s.yaml:9: distortions.geometric.origin.angle: required"));
  EXPECT_THAT(p, Contains("s.yaml:9: distortions.geometric.origin.length: expected a half-width "
                          "in m, >= 0, got \"-0.001\""));
  EXPECT_THAT(Problems(Base() + "distortions: {geometric: {origin: {length: 1, angle: 2, "
                                "roll: 3}}}\n"),
              Contains(HasSubstr("s.yaml:7: distortions.geometric.origin.roll: unknown key")));
  EXPECT_THAT(Problems(Base() + "distortions: {geometric: {values: [{d: 0.1}, {d: 0}], "
                                "scale: 2}}\n"),
              Contains("s.yaml:7: distortions.geometric.scale: only used with bounds or origin"));
}

TEST(ScenarioTest, LineCenterOutsideLimits) {
  const auto p = Problems(
      "name: t\nrobot: {file: planar2r.dh.yaml}\nsimulator: kinematic\nbudget: 3\n"
      "test_set: {line: {center_q: [0.1, 7]}}\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_THAT(p[0], HasSubstr("s.yaml:5: test_set.line.center_q: joint 'j2'"));
}

// The sensor's noise keys were position_noise and rotation_noise, its kind was type, the
// payload's p_tool_com was com: still read, each with a warning naming the twin's key.
TEST(ScenarioTest, OldKeysAreReadWithAWarning) {
  ::testing::internal::CaptureStderr();
  const Scenario s = LoadScenarioString(
      Base() + "sensor: {position_noise: 0.002, rotation_noise: 0.003, type: position}\n" +
          "calibrator: {outputs: position}\n",
      "s.yaml", kUrdfDir);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(s.twin.sensor.sigma_position, 0.002);
  EXPECT_EQ(s.twin.sensor.sigma_rotation, 0.003);
  EXPECT_TRUE(s.twin.sensor.position_only());
  EXPECT_THAT(err, HasSubstr("s.yaml:7: sensor.position_noise: warning: deprecated key; write "
                             "'sigma_position' instead"));
  EXPECT_THAT(err, HasSubstr("sensor.rotation_noise: warning: deprecated key; write "
                             "'sigma_rotation' instead"));
  EXPECT_THAT(err, HasSubstr("s.yaml:7: sensor.type: warning: deprecated key; write 'kind'"));
  const Scenario now = LoadScenarioString(
      Base() + "sensor: {sigma_position: 0.002, sigma_rotation: 0.003, kind: position}\n" +
          "calibrator: {outputs: position}\n",
      "s.yaml", kUrdfDir);
  EXPECT_EQ(now.twin.sensor.sigma_position, 0.002);
  EXPECT_EQ(now.twin.sensor.sigma_rotation, 0.003);
  EXPECT_TRUE(now.twin.sensor.position_only());

  const std::string bullet = "name: t\nrobot: {file: planar2r.dh.yaml}\nbudget: 3\n";
  ::testing::internal::CaptureStderr();
  const Scenario old_com = LoadScenarioString(
      bullet + "distortions: {payload: {mass: 1.5, com: [0.1, 0, 0.2]}}\n", "s.yaml", kUrdfDir);
  EXPECT_THAT(::testing::internal::GetCapturedStderr(),
              HasSubstr("s.yaml:4: distortions.payload.com: warning: deprecated key; write "
                        "'p_tool_com' instead"));
  EXPECT_EQ(old_com.twin.payload.p_tool_com, Eigen::Vector3d(0.1, 0, 0.2));
  EXPECT_EQ(LoadScenarioString(bullet + "distortions: {payload: {p_tool_com: [0.1, 0, 0.2]}}\n",
                               "s.yaml", kUrdfDir)
                .twin.payload.p_tool_com,
            Eigen::Vector3d(0.1, 0, 0.2));
}

TEST(ScenarioTest, YamlSyntaxError) {
  const auto p = Problems("name: [unclosed\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_THAT(p[0], HasSubstr("s.yaml:"));
  EXPECT_THAT(p[0], HasSubstr("malformed YAML"));
}

TEST(ScenarioTest, SeedsArePairedAndDistinct) {
  Scenario a = LoadScenarioString(Base(), "s.yaml", kUrdfDir);
  Scenario b = LoadScenarioString(Base() + "strategy: {name: random}\n", "s.yaml", kUrdfDir);
  EXPECT_EQ(a.PoolSeed(), b.PoolSeed());
  EXPECT_EQ(a.TestSetSeed(), b.TestSetSeed());
  EXPECT_NE(a.PoolSeed(), a.TestSetSeed());
  a.seed = 2;
  a.ApplySeeds();
  EXPECT_NE(a.calibrator.pool.seed, b.calibrator.pool.seed);
}

TEST(ScenarioTest, EditDistance) {
  EXPECT_EQ(EditDistance("budjet", "budget"), 1);
  EXPECT_EQ(EditDistance("", "abc"), 3);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3);
}

}  // namespace
}  // namespace twincal::app

namespace twincal::app {
namespace {

// A field added by one line in its section's table (scenario_calibrator_section.cc) and one
// row in docs/scenarios.md.
TEST(ScenarioTest, PoolMaxDrawsFactorIsBoundAndChecked) {
  EXPECT_EQ(LoadScenarioString(Base(), "s.yaml", kUrdfDir).calibrator.pool.max_draws_factor, 10);
  EXPECT_EQ(
      LoadScenarioString(Base() + "calibrator: {pool: {max_draws_factor: 3}}\n", "s.yaml", kUrdfDir)
          .calibrator.pool.max_draws_factor,
      3);
  const auto p = Problems(Base() + "calibrator: {pool: {max_draws_factor: 0}}\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0],
            "s.yaml:7: calibrator.pool.max_draws_factor: expected a positive factor (draws per "
            "candidate wanted), got \"0\"");
  const auto near = Problems(Base() + "calibrator: {pool: {max_draw_factor: 3}}\n");
  ASSERT_EQ(near.size(), 1u);
  EXPECT_EQ(near[0],
            "s.yaml:7: calibrator.pool.max_draw_factor: unknown key 'max_draw_factor' (did you "
            "mean 'max_draws_factor'?)");
}

// The pool posterior's element type: float64 unless the scenario says float32.
TEST(ScenarioTest, PoolStorageIsBoundAndChecked) {
  EXPECT_EQ(LoadScenarioString(Base(), "s.yaml", kUrdfDir).calibrator.pool_storage,
            calib::PoolStorage::kFloat64);
  EXPECT_EQ(
      LoadScenarioString(Base() + "calibrator: {pool: {storage: float32}}\n", "s.yaml", kUrdfDir)
          .calibrator.pool_storage,
      calib::PoolStorage::kFloat32);
  const auto p = Problems(Base() + "calibrator: {pool: {storage: float16}}\n");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0],
            "s.yaml:7: calibrator.pool.storage: expected one of float64, float32, got "
            "\"float16\" (did you mean 'float64'?)");
}

}  // namespace
}  // namespace twincal::app
