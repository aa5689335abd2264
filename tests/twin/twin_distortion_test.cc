// SPDX-License-Identifier: MIT
// Distortions against closed forms, safety checks and error paths.
#include "test_support.h"
#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/options_yaml.h"
#include "twincal/twin/twin.h"

namespace twincal::twin {
namespace {

using testing::DataPath;

constexpr double kCantileverRelTol = 0.05;
constexpr double kLinearityRelTol = 0.01;

kinematics::RobotModel LoadArm(const std::string& stem) {
  kinematics::LoadOptions lo;
  lo.require_meshes = true;
  return kinematics::LoadRobot(DataPath("urdf/" + stem + ".urdf"), lo);
}

// The 2R arm in a vertical plane: gravity along -y of the base makes both links horizontal
// cantilevers at q = 0.
TwinOptions VerticalPlanarWithBending(double E, double I) {
  TwinOptions o;
  o.simulation.gravity = Eigen::Vector3d(0, -9.81, 0);
  o.bending.push_back({"link2", 0, E, I, 0});
  return o;
}

TEST(BendingTest, TipLoadMatchesEulerBernoulliCantilever) {
  const kinematics::RobotModel model = LoadArm("planar2r");
  constexpr double kE = 7e10, kI = 1e-7, kL = 1.0, kPayload = 2.0;
  TwinOptions o = VerticalPlanarWithBending(kE, kI);
  Twin without(model, o, 1);
  o.payload.mass = kPayload;
  Twin with(model, o, 1);
  const Eigen::Vector2d q(0, 0);
  const double y0 = without.Measure(q).X_base_tool_truth.translation().y();
  const double y1 = with.Measure(q).X_base_tool_truth.translation().y();
  const double expected = kPayload * 9.81 * kL * kL * kL / (3 * kE * kI);
  EXPECT_NEAR(y0 - y1, expected, kCantileverRelTol * expected);
}

TEST(BendingTest, SagLinearInSmallPayload) {
  const kinematics::RobotModel model = LoadArm("planar2r");
  const Eigen::Vector2d q(0.2, -0.3);
  std::vector<double> sag;
  for (double m : {0.0, 0.1, 0.2, 0.4}) {
    TwinOptions o = VerticalPlanarWithBending(7e10, 1e-7);
    o.payload.mass = m;
    Twin twin(model, o, 1);
    sag.push_back(
        (twin.Measure(q).X_base_tool_truth.translation() - twin.RigidToolPose(q).translation())
            .norm());
  }
  const double per_100g = sag[1] - sag[0];
  EXPECT_GT(per_100g, 0);
  EXPECT_NEAR(sag[2] - sag[0], 2 * per_100g, kLinearityRelTol * 2 * per_100g);
  EXPECT_NEAR(sag[3] - sag[0], 4 * per_100g, kLinearityRelTol * 4 * per_100g);
}

TEST(SafetyTest, PoseThroughTheGroundIsRefused) {
  const kinematics::RobotModel model = LoadArm("wam7");
  TwinOptions o;
  o.environment.ground = true;
  o.environment.ground_height = -0.35;
  Twin twin(model, o, 1);
  const SafetyResult up = twin.IsSafe(Eigen::VectorXd::Zero(7));
  EXPECT_TRUE(up.safe) << up.reason;
  Eigen::VectorXd down = Eigen::VectorXd::Zero(7);
  down[1] = 2.0;  // shoulder forward and down: the forearm reaches below the mount
  down[3] = 1.5;
  const SafetyResult r = twin.IsSafe(down);
  EXPECT_FALSE(r.safe);
  EXPECT_THAT(r.reason, ::testing::HasSubstr("ground"));
}

TEST(SafetyTest, KeepOutBoxAndSelfCollision) {
  const kinematics::RobotModel model = LoadArm("wam7");
  TwinOptions o;
  o.environment.keep_out.push_back(
      {"table", kinematics::IsometryFromXyzRpy({0, 0, 0.8}, {0, 0, 0}), {0.3, 0.3, 0.1}});
  Twin twin(model, o, 1);
  const SafetyResult r = twin.IsSafe(Eigen::VectorXd::Zero(7));
  EXPECT_FALSE(r.safe);
  EXPECT_THAT(r.reason, ::testing::HasSubstr("table"));
  Eigen::VectorXd folded = Eigen::VectorXd::Zero(7);
  folded[3] = 3.1;  // elbow folded fully: forearm onto the upper arm
  const SafetyResult s = Twin(model, TwinOptions{}, 1).IsSafe(folded);
  EXPECT_FALSE(s.safe);
  EXPECT_THAT(s.reason, ::testing::HasSubstr("self-collision"));
}

TEST(ErrorTest, MissingMeshNamesUriAndSearchPath) {
  const std::string urdf = R"(<robot name="r">
  <link name="base"/>
  <link name="l1"><collision><geometry>
    <mesh filename="package://nosuchpkg/meshes/l1.stl"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>)";
  kinematics::LoadOptions lo;
  lo.require_meshes = true;
  lo.package_path = {"/tmp/twincal_no_such_dir"};
  try {
    kinematics::LoadUrdfString(urdf, lo, "r.urdf");
    FAIL() << "no exception";
  } catch (const kinematics::ModelError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("package://nosuchpkg/meshes/l1.stl"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("/tmp/twincal_no_such_dir"));
  }
  // Loaded without require_meshes, the twin refuses the unresolved mesh, naming it.
  lo.require_meshes = false;
  const kinematics::RobotModel model = kinematics::LoadUrdfString(urdf, lo, "r.urdf");
  try {
    Twin twin(model, TwinOptions{}, 1);
    FAIL() << "no exception";
  } catch (const kinematics::ModelError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("package://nosuchpkg/meshes/l1.stl"));
  }
}

TEST(ErrorTest, ArmThatDoesNotSettleRaises) {
  const kinematics::RobotModel model = LoadArm("planar2r");
  TwinOptions o = VerticalPlanarWithBending(7e10, 1e-7);
  o.simulation.max_steps = 10;  // too few for the spring to settle
  o.simulation.settle_steps = 5;
  Twin twin(model, o, 1);
  try {
    twin.Measure(Eigen::Vector2d(0, 0));
    FAIL() << "no exception";
  } catch (const TwinError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("did not settle within 10 steps"));
  }
}

TEST(ErrorTest, BadOptionValuesNameFileLineAndField) {
  auto message = [](const std::string& yaml) {
    try {
      LoadTwinOptionsString(yaml, "twin.yaml");
    } catch (const kinematics::ModelError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message("sensor:\n  sigma_position: -1\n"),
              ::testing::AllOf(::testing::HasSubstr("twin.yaml:2"),
                               ::testing::HasSubstr("sensor.sigma_position")));
  EXPECT_THAT(
      message("simulation:\n  dt: abc\n"),
      ::testing::AllOf(::testing::HasSubstr("twin.yaml:2"), ::testing::HasSubstr("simulation.dt"),
                       ::testing::HasSubstr("expected a number")));
  EXPECT_THAT(message("sensor:\n  kind: camera\n"), ::testing::HasSubstr("pose or position"));
  EXPECT_THAT(
      message("payload: {mass: 1}\nbogus: 3\n"),
      ::testing::AllOf(::testing::HasSubstr("twin.yaml:2"), ::testing::HasSubstr("unknown key")));
  EXPECT_THAT(message("backlash:\n  - {joint: j1}\n"), ::testing::HasSubstr("width"));
  const TwinOptions ok = LoadTwinOptionsString(
      "sensor: {kind: position, sigma_position: 1e-5, X_tracker_base: {xyz: [1, 2, 3]}}\n"
      "environment: {ground: {height: -0.3}, keep_out: [{name: t, xyz: [1, 0, 0], size: [1, 1, "
      "1]}]}\n");
  EXPECT_EQ(ok.sensor.kind, SensorOptions::Kind::kPosition);
  EXPECT_TRUE(ok.environment.ground);
  EXPECT_DOUBLE_EQ(ok.sensor.X_tracker_base.translation().z(), 3.0);
  // Robot-dependent values are checked by the twin.
  TwinOptions bad;
  bad.encoder_offsets.values = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(Twin(LoadArm("planar2r"), bad, 1), std::invalid_argument);
  TwinOptions bad_link;
  bad_link.bending.push_back({"nosuchlink", 1e4, 0, 0, 0});
  EXPECT_THROW(Twin(LoadArm("planar2r"), bad_link, 1), std::invalid_argument);
}

}  // namespace
}  // namespace twincal::twin
