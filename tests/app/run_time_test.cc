// SPDX-License-Identifier: MIT
// The run-time estimate (run_time.h): its scaling in the run's sizes, the refusal message, and
// the duration forms of --time-limit and --time.
#include "run_time.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scenario.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::app {
namespace {

using ::testing::HasSubstr;

const std::string kScenarioDir = std::string(TWINCAL_SOURCE_DIR) + "/scenarios";
constexpr double kRelTol = 1e-12;  // the estimate is a closed form: exact ratios

struct Loaded {
  Scenario s;
  kinematics::RobotModel nominal;
};
Loaded Load(const std::string& name) {
  Scenario s = LoadScenario(kScenarioDir + "/" + name);
  kinematics::RobotModel nominal = kinematics::LoadRobot(s.robot_file, s.load);
  return {std::move(s), std::move(nominal)};
}

TEST(RunTimeTest, PoolTermGrowsAsPoolTimesBudgetSquared) {
  Loaded a = Load("wam7.yaml");
  const RunTimeEstimate e0 = EstimateRunTime(a.s, a.nominal);
  ASSERT_GT(e0.pool_seconds, 0);
  a.s.calibrator.pool.size *= 2;
  const RunTimeEstimate e_pool = EstimateRunTime(a.s, a.nominal);
  EXPECT_NEAR(e_pool.pool_seconds / e0.pool_seconds, 2.0, kRelTol);
  a.s.calibrator.pool.size /= 2;
  a.s.calibrator.budget *= 2;
  const double N = a.s.calibrator.budget / 2.0, d = a.nominal.num_joints();
  const RunTimeEstimate e_budget = EstimateRunTime(a.s, a.nominal);
  EXPECT_NEAR(e_budget.pool_seconds / e0.pool_seconds,
              (2 * N * N + 20 * N * d) / (N * N / 2 + 10 * N * d), 1e-9);
  EXPECT_NEAR(e_budget.score_seconds / e0.score_seconds, 4.0, kRelTol);
  // Refits stop at refit_until (200 < 300): a larger budget adds none.
  EXPECT_EQ(e_budget.refit_seconds, e0.refit_seconds);
  EXPECT_EQ(e0.parametric_seconds, 0);  // nonparametric
  EXPECT_GT(e0.simulation_seconds, 0);  // the Bullet twin
  // float32 V: half the bytes each bandwidth-bound update reads.
  a.s.calibrator.budget /= 2;
  a.s.calibrator.pool_storage = calib::PoolStorage::kFloat32;
  EXPECT_NEAR(EstimateRunTime(a.s, a.nominal).pool_seconds / e0.pool_seconds, 0.5, kRelTol);
}

TEST(RunTimeTest, ParametricTermOnlyForModelsWithAParametricPart) {
  Loaded h = Load("wam7_real.yaml");
  const RunTimeEstimate hybrid = EstimateRunTime(h.s, h.nominal);
  EXPECT_GT(hybrid.parametric_seconds, 0);
  EXPECT_GT(hybrid.pool_seconds, 0);
  h.s.calibrator.model = calib::ModelKind::kParametric;
  const RunTimeEstimate parametric = EstimateRunTime(h.s, h.nominal);
  EXPECT_EQ(parametric.parametric_seconds, hybrid.parametric_seconds);
  EXPECT_EQ(parametric.pool_seconds + parametric.refit_seconds + parametric.score_seconds, 0);
  // More physical terms, more unknowns, more time.
  h.s.calibrator.parametric.physics.joint_compliance = true;
  EXPECT_GT(EstimateRunTime(h.s, h.nominal).parametric_seconds, parametric.parametric_seconds);
  h.s.simulator = "kinematic";
  EXPECT_EQ(EstimateRunTime(h.s, h.nominal).simulation_seconds, 0);
}

TEST(RunTimeTest, RefusalNamesTheScenarioTheLimitAndTheLargestPart) {
  Loaded a = Load("wam7.yaml");
  const double total = EstimateRunTime(a.s, a.nominal).total();
  EXPECT_NO_THROW(CheckRunFitsInTime(a.s, a.nominal, 2 * total, "--time-limit X"));
  EXPECT_NO_THROW(CheckRunFitsInTime(a.s, a.nominal, 0, "--time-limit none"));
  try {
    CheckRunFitsInTime(a.s, a.nominal, total / 2, "--time-limit 0:05");
    FAIL() << "no refusal";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(a.s.path + ": the run would take about "));
    EXPECT_THAT(e.what(), HasSubstr("more than --time-limit 0:05"));
    EXPECT_THAT(e.what(), HasSubstr("pool posterior"));
    EXPECT_THAT(e.what(), HasSubstr("lower budget"));
  }
}

TEST(RunTimeTest, DurationsInSlurmForms) {
  EXPECT_EQ(ParseDuration("30", "--t"), 1800);
  EXPECT_EQ(ParseDuration("1:30", "--t"), 90);
  EXPECT_EQ(ParseDuration("2:00:00", "--t"), 7200);
  EXPECT_EQ(ParseDuration("1-2", "--t"), 93600);
  EXPECT_EQ(ParseDuration("1-00:30", "--t"), 86400 + 1800);
  EXPECT_EQ(ParseDuration("1-00:00:05", "--t"), 86405);
  for (const char* bad : {"", "abc", "1:75:00", "1-24", "0", "00:00", "-5", "1:2:3:4",
                          "99999999999999999999", "1.5"}) {
    try {
      ParseDuration(bad, "--time-limit");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("--time-limit: '" + std::string(bad) + "'"));
      EXPECT_THAT(e.what(), HasSubstr("expected minutes, MM:SS, HH:MM:SS"));
    }
  }
}

TEST(RunTimeTest, FormatDurationPicksAUnit) {
  EXPECT_EQ(FormatDuration(45), "45 s");
  EXPECT_EQ(FormatDuration(720), "12 min");
  EXPECT_EQ(FormatDuration(3.5 * 3600), "3.5 h");
  EXPECT_EQ(FormatDuration(2.5 * 86400), "2.5 days");
}

}  // namespace
}  // namespace twincal::app
