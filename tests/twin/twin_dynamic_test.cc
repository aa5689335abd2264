// SPDX-License-Identifier: MIT
// The dynamic settle (simulation.settle: dynamic): Bullet dynamics stepped from the
// quasi-static equilibrium agrees with it, a step cap too small raises, and it is
// deterministic.
#include <cstdio>
#include <random>

#include "test_support.h"
#include "twin_test_util.h"
#include "twincal/kinematics/error.h"
#include "twincal/kinematics/pose.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/options_yaml.h"
#include "twincal/twin/twin.h"

namespace twincal::twin {
namespace {

using testing::LoadArm;
using twincal::testing::DataPath;
using twincal::testing::PoseNear;

// Dynamic against static settle, 50 configurations each. Measured: rigid WAM 2.5e-16 m,
// 2R bending 4.4e-16 m, 2R bending + backlash + payload 7.0e-16 m.
constexpr double kAgreePosition = 1e-9;  // m
constexpr double kAgreeRotation = 1e-9;  // rad
// WAM with bending, backlash and payload: the settle criterion (1e-7 m and 1e-7 rad per step)
// stops a slow residual creep of the 14 coupled motor constraints; measured up to 2.8e-8 m and
// 7.4e-8 rad.
constexpr double kAgreePositionWamCombined = 1e-7;  // m
constexpr double kAgreeRotationWamCombined = 1e-6;  // rad
constexpr int kNumConfigurations = 50;

std::vector<Eigen::VectorXd> Configurations(const kinematics::RobotModel& model, int count,
                                            std::uint64_t seed) {
  return testing::Configurations(model, count, seed, 0.9);
}

TwinOptions Dynamic(TwinOptions o) {
  o.simulation.settle = SimulationOptions::Settle::kDynamic;
  return o;
}

// 2R in a vertical plane (gravity -y), both links compliant.
TwinOptions PlanarBending() {
  TwinOptions o;
  o.simulation.gravity = Eigen::Vector3d(0, -9.81, 0);
  o.bending.push_back({"*", 0, 7e10, 1e-7, 0});
  return o;
}

TwinOptions WamBendingBacklash() {
  TwinOptions o;
  o.bending.push_back({"*", 0, 7e10, 1.7e-7, 0});
  o.backlash.push_back({"*", 2e-3, 0.05, 0.5});
  o.payload.mass = 1.0;
  o.encoder_offsets.bound = 0.005;
  o.sensor.sigma_position = 2e-5;
  o.sensor.sigma_rotation = 1e-5;
  return o;
}

/// Worst position difference of the dynamic settle from the static one over the configurations
/// (both twins measure the same sequence, so backlash history matches).
void ExpectDynamicMatchesStatic(const std::string& stem, const TwinOptions& o, const char* label,
                                double tol_p = kAgreePosition, double tol_r = kAgreeRotation) {
  const kinematics::RobotModel model = LoadArm(stem);
  Twin stat(model, o, 1);
  Twin dyn(model, Dynamic(o), 1);
  double worst = 0, worst_r = 0;
  int max_dynamic_steps = 0;
  for (const Eigen::VectorXd& q : Configurations(model, kNumConfigurations, 3)) {
    const Measurement a = stat.Measure(q);
    const Measurement b = dyn.Measure(q);
    EXPECT_EQ(a.dynamic_steps, 0);
    EXPECT_GE(b.dynamic_steps, o.simulation.settle_steps);
    EXPECT_EQ(b.settle_steps - b.dynamic_steps, a.settle_steps);
    ASSERT_TRUE(PoseNear(b.X_base_tool_truth, a.X_base_tool_truth, tol_p, tol_r))
        << label << " at " << q.transpose();
    worst = std::max(
        worst, (b.X_base_tool_truth.translation() - a.X_base_tool_truth.translation()).norm());
    worst_r = std::max(worst_r, kinematics::RotationLog(b.X_base_tool_truth.linear() *
                                                        a.X_base_tool_truth.linear().transpose())
                                    .norm());
    max_dynamic_steps = std::max(max_dynamic_steps, b.dynamic_steps);
  }
  std::printf("%s: worst |dynamic - static| %.3g m, %.3g rad; at most %d dynamic steps\n", label,
              worst, worst_r, max_dynamic_steps);
}

TEST(DynamicSettleTest, PlanarBendingAgreesWithStatic) {
  ExpectDynamicMatchesStatic("planar2r", PlanarBending(), "2R bending");
}

TEST(DynamicSettleTest, PlanarBendingBacklashAgreesWithStatic) {
  TwinOptions o = PlanarBending();
  o.backlash.push_back({"*", 2e-3, 0.05, 0.5});
  o.payload.mass = 0.5;
  ExpectDynamicMatchesStatic("planar2r", o, "2R bending + backlash + payload");
}

TEST(DynamicSettleTest, RigidWamAgreesWithStaticAndNominalFk) {
  ExpectDynamicMatchesStatic("wam7", TwinOptions{}, "WAM rigid");
  const kinematics::RobotModel model = LoadArm("wam7");
  Twin dyn(model, Dynamic(TwinOptions{}), 1);
  for (const Eigen::VectorXd& q : Configurations(model, 20, 9)) {
    EXPECT_TRUE(PoseNear(dyn.Measure(q).X_base_tool_truth, model.ToolPose(q), 1e-9, 1e-9));
  }
}

TEST(DynamicSettleTest, WamBendingBacklashAgreesWithStatic) {
  ExpectDynamicMatchesStatic("wam7", WamBendingBacklash(), "WAM bending + backlash + payload",
                             kAgreePositionWamCombined, kAgreeRotationWamCombined);
}

TEST(DynamicSettleTest, StepCapTooSmallRaises) {
  const kinematics::RobotModel model = LoadArm("planar2r");
  const Eigen::Vector2d q(0.3, -0.4);
  const int static_steps = Twin(model, PlanarBending(), 1).Measure(q).settle_steps;
  TwinOptions o = Dynamic(PlanarBending());
  // The cap counts the static sweeps and the dynamic steps: room for the sweeps but not for
  // settle_steps quiet dynamic steps.
  o.simulation.max_steps = static_steps + o.simulation.settle_steps - 1;
  try {
    Twin(model, o, 1).Measure(q);
    FAIL() << "no exception";
  } catch (const TwinError& e) {
    EXPECT_THAT(e.what(), ::testing::AllOf(::testing::HasSubstr("did not settle within"),
                                           ::testing::HasSubstr("dynamic settle")));
  }
  o.simulation.max_steps = static_steps + o.simulation.settle_steps;
  EXPECT_EQ(Twin(model, o, 1).Measure(q).dynamic_steps, o.simulation.settle_steps);
}

TEST(DynamicSettleTest, UnconvergedSolverRaisesInsteadOfReturning) {
  // WAM bending with 50 PGS iterations: the motor constraints are not converged and the
  // explicit springs blow up; Measure raises rather than return an unsettled pose.
  const kinematics::RobotModel model = LoadArm("wam7");
  TwinOptions o = Dynamic(TwinOptions{});
  o.bending.push_back({"*", 0, 7e10, 1.7e-7, 0});
  o.simulation.solver_iterations = 50;
  o.simulation.max_steps = 3000;
  Twin twin(model, o, 1);
  int raised = 0;
  for (const Eigen::VectorXd& q : Configurations(model, 8, 3)) {
    try {
      twin.Measure(q);
    } catch (const TwinError& e) {
      EXPECT_THAT(e.what(), ::testing::AnyOf(::testing::HasSubstr("dynamic settle"),
                                             ::testing::HasSubstr("diverged")));
      ++raised;
      break;
    }
  }
  EXPECT_EQ(raised, 1);
}

TEST(DynamicSettleTest, SameSeedBitIdentical) {
  const kinematics::RobotModel model = LoadArm("wam7");
  testing::ExpectSameSeedBitIdentical(model, Dynamic(WamBendingBacklash()),
                                      Configurations(model, 8, 5));
}

TEST(DynamicSettleTest, OptionsFileSelectsTheSettleAndChecksGains) {
  auto message = [](const std::string& yaml) {
    try {
      LoadTwinOptionsString(yaml, "twin.yaml");
    } catch (const kinematics::ModelError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(LoadTwinOptionsString("simulation: {settle: dynamic}\n").simulation.settle,
            SimulationOptions::Settle::kDynamic);
  EXPECT_EQ(LoadTwinOptionsString("simulation: {dt: 0.001}\n").simulation.settle,
            SimulationOptions::Settle::kStatic);
  EXPECT_THAT(message("payload: {mass: 1}\nsimulation:\n  settle: dynamc\n"),
              ::testing::AllOf(::testing::HasSubstr("twin.yaml:3"),
                               ::testing::HasSubstr("simulation.settle"),
                               ::testing::HasSubstr("expected one of static, dynamic")));
  EXPECT_THAT(message("simulation:\n  motor_position_gain: 0\n"),
              ::testing::AllOf(::testing::HasSubstr("twin.yaml:2"),
                               ::testing::HasSubstr("simulation.motor_position_gain"),
                               ::testing::HasSubstr("(0, 1]")));
  EXPECT_THAT(message("simulation:\n  motor_velocity_gain: 1.5\n"),
              ::testing::HasSubstr("simulation.motor_velocity_gain"));
}

}  // namespace
}  // namespace twincal::twin
