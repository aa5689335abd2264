// SPDX-License-Identifier: MIT
// The ask/tell session: told the measurements Calibrator::Run takes, in order, it gives the
// run's model bit for bit (batch and hybrid too); asking again returns the pending poses;
// refused tells change nothing; an unplanned measurement joins the model.
#include "twincal/calib/active_session.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "test_support.h"
#include "twincal/calib/parametric_refresh.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::calib {
namespace {

constexpr uint64_t kSeed = 7;

// The 2R arm with DH offsets of a few centimetres, measured exactly.
kinematics::RobotModel Truth(const kinematics::RobotModel& nominal) {
  std::mt19937_64 rng(kSeed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd p = nominal.DhParameters();
  for (int i = 0; i < p.size(); ++i) p[i] += 0.03 * u(rng);
  kinematics::RobotModel truth = nominal;
  truth.SetDhParameters(p);
  return truth;
}

class ExactArm : public MeasurementSource {
 public:
  explicit ExactArm(kinematics::RobotModel truth) : truth_(std::move(truth)) {}
  Measurement Measure(const Eigen::VectorXd& q) override {
    Measurement m;
    m.q = q;
    m.X_meas_tool = truth_.ToolPose(q);
    return m;
  }
  bool IsSafe(const Eigen::VectorXd& q, std::string*) const override { return q[1] > -2.5; }

 private:
  kinematics::RobotModel truth_;
};

TestSet Grid(const kinematics::RobotModel& truth) {
  TestSet t;
  for (double a = -1.0; a <= 1.0; a += 0.5)
    for (double b = -1.0; b <= 1.0; b += 0.5) {
      t.q.push_back(Eigen::Vector2d(a, b));
      t.X_meas_tool_true.push_back(truth.ToolPose(t.q.back()));
    }
  return t;
}

CalibratorOptions Options(int budget, int batch, ModelKind model) {
  CalibratorOptions o;
  o.budget = budget;
  o.batch_size = batch;
  o.model = model;
  o.pool.size = 800;
  o.pool.seed = kSeed;
  o.residual.fit.seed = kSeed;
  o.refit_every = 4;
  o.parametric_every = 5;
  return o;
}

std::unique_ptr<Strategy> Make(const std::string& name) {
  StrategyOptions so;
  so.name = name;
  so.seed = kSeed;
  return MakeStrategy(so);
}

void ExpectSameAsRun(int budget, int batch, ModelKind model, const std::string& strategy) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  ExactArm arm(Truth(nominal));
  const TestSet test = Grid(Truth(nominal));

  Calibrator run_cal(nominal, Options(budget, batch, model));
  const RunResult run = run_cal.Run(arm, *Make(strategy), test);

  Calibrator cal(nominal, Options(budget, batch, model));
  auto strat = Make(strategy);
  ActiveSession s(
      cal, *strat, [&](const Eigen::VectorXd& q) { return arm.IsSafe(q, nullptr); }, test);
  while (!s.done()) {
    const std::vector<PendingPose> asked = s.Ask();
    ASSERT_FALSE(asked.empty());
    // Asking again before telling returns the same poses.
    ASSERT_EQ(s.Ask().size(), asked.size());
    for (const PendingPose& p : asked) s.Tell(arm.Measure(p.q));
  }
  const RunResult told = s.Finish();
  ASSERT_EQ(told.measurements.size(), run.measurements.size());
  for (size_t i = 0; i < run.measurements.size(); ++i)
    EXPECT_EQ(told.measurements[i].q, run.measurements[i].q) << "measurement " << i;
  ASSERT_EQ(told.curve.size(), run.curve.size());
  for (size_t i = 0; i < run.curve.size(); ++i)
    EXPECT_EQ(told.curve[i].position_rms, run.curve[i].position_rms) << "round " << i;
  for (const Eigen::VectorXd& q : test.q)
    EXPECT_EQ(cal.Predict(q).X_meas_tool.matrix(), run_cal.Predict(q).X_meas_tool.matrix());
}

TEST(ActiveSession, ToldTheRunsMeasurementsGivesTheRunsModel) {
  ExpectSameAsRun(12, 1, ModelKind::kNonparametric, "gp-ucb");
}

TEST(ActiveSession, BatchAndHybridToo) { ExpectSameAsRun(12, 3, ModelKind::kHybrid, "batch-ucb"); }

TEST(ActiveSession, RefusesBadTellsAndTakesUnplannedOnes) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  ExactArm arm(Truth(nominal));
  Calibrator cal(nominal, Options(3, 1, ModelKind::kNonparametric));
  auto strat = Make("gp-ucb");
  ActiveSession s(
      cal, *strat, [](const Eigen::VectorXd&) { return true; }, TestSet{});
  Measurement off = arm.Measure(Eigen::Vector2d(0.1, 0.2));
  EXPECT_NE(s.CheckTell(off, false).find("no pose is pending"), std::string::npos);
  const std::vector<PendingPose> asked = s.Ask(1);
  ASSERT_EQ(asked.size(), 1u);
  EXPECT_NE(s.CheckTell(off, false).find("not a pending pose"), std::string::npos);
  Measurement wrong_size = off;
  wrong_size.q = Eigen::Vector3d(0, 0, 0);
  EXPECT_NE(s.CheckTell(wrong_size, true).find("expected 2 joint values"), std::string::npos);
  EXPECT_THROW(s.Tell(off, false), std::invalid_argument);
  EXPECT_EQ(s.num_measurements(), 0);
  // A whole input is judged in order: the second tell of one pose is no longer pending.
  const Measurement at = arm.Measure(asked[0].q);
  std::string why;
  EXPECT_EQ(s.FirstRefused({at, at}, {false, false}, &why), 1);
  EXPECT_EQ(s.FirstRefused({at, off}, {false, true}, &why), -1);
  // Unplanned: joins the model; the round stays open for its pending pose.
  EXPECT_EQ(s.Tell(off, true).slot, -1);
  EXPECT_EQ(s.pending().size(), 1u);
  EXPECT_EQ(s.Tell(at).slot, 0);
  EXPECT_TRUE(s.pending().empty());
  EXPECT_EQ(s.num_measurements(), 2);
  s.Tell(arm.Measure(Eigen::Vector2d(-0.3, 0.4)), true);
  EXPECT_TRUE(s.done());
  EXPECT_NE(s.CheckTell(off, true).find("budget"), std::string::npos);
  EXPECT_TRUE(s.Ask().empty());
  EXPECT_EQ(s.Finish().measurements.size(), 3u);
}

// A failed identification is recorded and skipped (issue 15 item 3): IdentifyParametric
// returns the previous estimate with the failed solve's summary; a session counts it in
// RunResult::parametric_steps and goes on. A measured position of 1e160 m is finite (the
// session takes it) but its squared whitened residual overflows: Ceres fails.
constexpr double kHugePosition = 1e160;  // m

TEST(ParametricSteps, AFailedIdentificationKeepsThePreviousEstimateAndSaysWhy) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  ExactArm arm(Truth(nominal));
  std::vector<Measurement> ms;
  for (double a = -1.0; a <= 1.0; a += 0.25) ms.push_back(arm.Measure(Eigen::Vector2d(a, 0.5 - a)));
  const ParametricStepOptions step;
  const ParametricEstimate start = NominalEstimate(nominal, step);
  bool ok = false;
  std::string failure = "stale";
  const ParametricEstimate good = IdentifyParametric(nominal, start, ms, step, &ok, &failure);
  EXPECT_TRUE(ok);
  EXPECT_EQ(failure, "");
  ms[3].X_meas_tool.translation().x() = kHugePosition;
  const ParametricEstimate bad = IdentifyParametric(nominal, good, ms, step, &ok, &failure);
  EXPECT_FALSE(ok);
  EXPECT_NE(failure.find("FAILURE: "), std::string::npos) << failure;
  EXPECT_EQ(bad.parameters, good.parameters);  // the previous estimate, unchanged
  // Too few measurements for least squares is a skip, not a failure.
  const ParametricEstimate few = IdentifyParametric(nominal, good, {ms[0]}, step, &ok, &failure);
  EXPECT_FALSE(ok);
  EXPECT_EQ(failure, "");
  EXPECT_EQ(few.parameters, good.parameters);
}

TEST(ParametricSteps, ASessionCountsFailedIdentificationsAndGoesOn) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  ExactArm arm(Truth(nominal));
  constexpr int kBudget = 12;
  for (const bool corrupt : {false, true}) {
    Calibrator cal(nominal, Options(kBudget, 1, ModelKind::kHybrid));
    auto strat = Make("gp-ucb");
    ActiveSession s(
        cal, *strat, [&](const Eigen::VectorXd& q) { return arm.IsSafe(q, nullptr); },
        Grid(Truth(nominal)));
    while (!s.done()) {
      for (const PendingPose& p : s.Ask()) {
        Measurement m = arm.Measure(p.q);
        if (corrupt && s.num_measurements() == 7) m.X_meas_tool.translation().x() = kHugePosition;
        s.Tell(m);
      }
    }
    const RunResult r = s.Finish();
    EXPECT_EQ(static_cast<int>(r.measurements.size()), kBudget) << corrupt;
    const RunResult::ParametricSteps& steps = r.parametric_steps;
    // Refreshes after measurements 1-5, 10 and the final one; the first ones are skipped
    // (fewer residuals than twice the unknowns).
    EXPECT_EQ(steps.run, 7) << corrupt;
    EXPECT_GT(steps.skipped, 0) << corrupt;
    if (!corrupt) {
      EXPECT_EQ(steps.failed, 0);
      EXPECT_EQ(steps.last_failure, "");
    } else {
      EXPECT_EQ(steps.failed, 2);  // measurement 10 and the final one see the corrupt row
      EXPECT_NE(steps.last_failure.find("FAILURE: "), std::string::npos) << steps.last_failure;
    }
  }
}

}  // namespace
}  // namespace twincal::calib
