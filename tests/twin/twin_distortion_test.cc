// SPDX-License-Identifier: MIT
// Distortions against closed forms, safety checks and error paths.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "test_support.h"
#include "twin_test_util.h"
#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/options_yaml.h"
#include "twincal/twin/twin.h"

namespace twincal::twin {
namespace {

using testing::LoadArm;
using twincal::testing::DataPath;
using twincal::testing::PoseNear;

constexpr double kCantileverRelTol = 0.05;
constexpr double kLinearityRelTol = 0.01;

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

constexpr double kBacklashWidth = 2e-3;  // rad

TEST(BacklashTest, RestsOnTheSideOfTheGravityTorque) {
  // 2R in a vertical plane (gravity -y, axes z): the sign of each joint's gravity torque
  // (everything beyond it) from the centres of mass: at q = 0 both links point along +x and
  // gravity turns them negatively; q1 = 2 is beyond vertical (positive); q2 = 2.5 folds link 2
  // back (positive on joint 2, joint 1 still negative).
  const kinematics::RobotModel model = LoadArm("planar2r");
  TwinOptions o;
  o.simulation.gravity = Eigen::Vector3d(0, -9.81, 0);
  o.backlash.push_back({"*", kBacklashWidth, 0.05, 0.5});
  Twin twin(model, o, 1);
  const double h = 0.5 * kBacklashWidth;
  struct Case {
    Eigen::Vector2d q;
    double side1, side2;
  };
  for (const Case& c : {Case{{0.0, 0.0}, -1, -1}, Case{{2.0, 0.0}, 1, 1}, Case{{0.0, 2.5}, -1, 1},
                        Case{{2.0, -2.5}, 1, -1}}) {
    const Measurement m = twin.Measure(c.q);
    EXPECT_EQ(twin.BacklashAngle(0), c.side1 * h) << c.q.transpose();
    EXPECT_EQ(twin.BacklashAngle(1), c.side2 * h) << c.q.transpose();
    const Eigen::Vector2d q_link = c.q + h * Eigen::Vector2d(c.side1, c.side2);
    EXPECT_TRUE(PoseNear(m.X_base_tool_truth, twin.RigidToolPose(q_link), 1e-9, 1e-9));
  }
}

// Gravity torque about joint j (N m) of the model's own inertials beyond it, at q (rigid).
double ModelGravityTorque(const kinematics::RobotModel& model, const Eigen::VectorXd& q, int j,
                          const Eigen::Vector3d& g) {
  std::vector<Eigen::Isometry3d> F;
  model.FramePoses(q, &F);
  const Eigen::Vector3d z = F[j + 1].linear() * model.joints()[j].axis;
  const Eigen::Vector3d o = F[j + 1].translation();
  double tau = 0;
  for (int c = j + 1; c <= model.num_joints(); ++c) {
    const kinematics::Inertial& in = model.bodies()[c].inertial;
    tau += z.dot((F[c] * in.p_body_com - o).cross(in.mass * g));
  }
  return tau;
}

TEST(BacklashTest, SideFollowsTheModelsInertialsOnALightArm) {
  // The lander arm's links weigh 0.05 to 0.5 kg: the twin's rotor links must not add load to
  // the joints before them (0.1 kg rotors chose the other side than the model's inertials on
  // 2 to 3 % of poses, at torques up to 0.35 N m). Only within kSwitchBand of zero load may
  // the sides differ (the play itself moves the load a little).
  constexpr double kSwitchBand = 0.01;  // N m
  const kinematics::RobotModel model = LoadArm("oceanwaters6");
  TwinOptions o;
  for (const char* j : {"j2", "j3", "j4"}) o.backlash.push_back({j, kBacklashWidth, 0.05, 0.5});
  Twin twin(model, o, 1);
  const Eigen::Vector3d g = o.simulation.gravity;
  int checked = 0;
  for (const Eigen::VectorXd& q : testing::Configurations(model, 300, 5, 0.8)) {
    twin.Measure(q);
    for (int j = 1; j <= 3; ++j) {
      const double tau = ModelGravityTorque(model, q, j, g);
      if (std::abs(tau) < kSwitchBand) continue;
      ++checked;
      EXPECT_EQ(twin.BacklashAngle(j) > 0, tau > 0) << "joint " << j << ", tau " << tau
                                                      << " N m, q " << q.transpose();
    }
  }
  EXPECT_GT(checked, 800);
}

TEST(BacklashTest, ZeroLoadSideFollowsTheApproachAndIsReproducible) {
  // Default gravity -z, 2R axes along z: no load torque on either joint. The link trails the
  // rotor: -b/2 after an increasing command, +b/2 after a decreasing one, unchanged when the
  // command repeats (docs/twin_options.md).
  const kinematics::RobotModel model = LoadArm("planar2r");
  TwinOptions o;
  o.backlash.push_back({"*", kBacklashWidth, 0.05, 0.5});
  const double h = 0.5 * kBacklashWidth;
  auto run = [&] {
    Twin twin(model, o, 1);
    std::vector<double> sides;
    std::vector<Eigen::Matrix4d> poses;
    for (const Eigen::Vector2d& q : {Eigen::Vector2d(0.3, -0.3), Eigen::Vector2d(0.5, -0.5),
                                     Eigen::Vector2d(0.2, -0.1), Eigen::Vector2d(0.2, -0.1)}) {
      poses.push_back(twin.Measure(q).X_base_tool_truth.matrix());
      sides.push_back(twin.BacklashAngle(0) / h);
      sides.push_back(twin.BacklashAngle(1) / h);
    }
    return std::make_pair(sides, poses);
  };
  const auto a = run();
  EXPECT_THAT(a.first, ::testing::ElementsAre(-1, 1, -1, 1, 1, -1, 1, -1));
  const auto b = run();
  EXPECT_EQ(a.first, b.first);
  for (size_t i = 0; i < a.second.size(); ++i) {
    EXPECT_TRUE((a.second[i].array() == b.second[i].array()).all()) << i;
  }
}

TwinOptions WamCombined() {
  TwinOptions o;
  o.bending.push_back({"*", 0, 7e10, 1.7e-7, 0});
  o.backlash.push_back({"*", kBacklashWidth, 0.05, 0.5});
  o.payload.mass = 1.0;
  o.payload.p_tool_com = Eigen::Vector3d(0, 0, 0.05);
  o.encoder_offsets.bound = 0.005;
  o.sensor.sigma_position = 2e-5;
  o.sensor.sigma_rotation = 1e-5;
  return o;
}

std::vector<Eigen::VectorXd> WamConfigurations(const kinematics::RobotModel& model, int count) {
  return testing::Configurations(model, count, 7, 0.8);
}

TEST(CombinedTest, WamSettlesWithPlausibleDistortion) {
  const kinematics::RobotModel model = LoadArm("wam7");
  Twin twin(model, WamCombined(), 5);
  double max_dev = 0, sum_dev = 0;
  for (const Eigen::VectorXd& q : WamConfigurations(model, 20)) {
    const Measurement m = twin.Measure(q);
    EXPECT_LT(m.settle_steps, twin.options().simulation.max_steps);
    // Truth against the rigid FK of the actual geometry with the encoder offsets: the
    // remainder is sag plus free play, millimetres on a 1 m arm.
    const double dev =
        (m.X_base_tool_truth.translation() - twin.RigidToolPose(q).translation()).norm();
    EXPECT_GT(dev, 1e-5);
    EXPECT_LT(dev, 2e-2);
    max_dev = std::max(max_dev, dev);
    sum_dev += dev;
    for (int j = 0; j < 7; ++j) {
      EXPECT_EQ(std::abs(twin.BacklashAngle(j)), 0.5 * kBacklashWidth);
    }
    // Noise: the measurement differs from the truth by a few sigma.
    const double noise =
        (m.X_meas_marker_measured.translation() - m.X_meas_marker_truth.translation()).norm();
    EXPECT_GT(noise, 0);
    EXPECT_LT(noise, 6 * 2e-5 * std::sqrt(3.0));
  }
  std::printf("WAM combined: mean |truth - rigid FK| %.3g m, max %.3g m\n", sum_dev / 20, max_dev);
  // Bending alone moves the tool (sag) and the payload adds to it.
  TwinOptions bend_only;
  bend_only.bending = WamCombined().bending;
  Twin b0(model, bend_only, 5);
  bend_only.payload.mass = 2.0;
  Twin b1(model, bend_only, 5);
  const Eigen::VectorXd q = WamConfigurations(model, 1)[0];
  const double sag0 =
      (b0.Measure(q).X_base_tool_truth.translation() - b0.RigidToolPose(q).translation()).norm();
  const double sag1 =
      (b1.Measure(q).X_base_tool_truth.translation() - b1.RigidToolPose(q).translation()).norm();
  EXPECT_GT(sag0, 1e-6);
  EXPECT_GT(sag1, sag0);
}

TEST(CombinedTest, WamBendingBacklashBitIdentical) {
  const kinematics::RobotModel model = LoadArm("wam7");
  testing::ExpectSameSeedBitIdentical(model, WamCombined(), WamConfigurations(model, 8));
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
  o.simulation.max_steps = 5;  // the first step moves (the sag): 5 quiet steps are impossible
  o.simulation.settle_steps = 5;
  Twin twin(model, o, 1);
  try {
    twin.Measure(Eigen::Vector2d(0, 0));
    FAIL() << "no exception";
  } catch (const TwinError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("did not settle within 5 steps"));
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
                       ::testing::HasSubstr("expected a time step in s, got \"abc\"")));
  EXPECT_THAT(message("payload: {mass: 1e300}\n"),  // finite, but measurements of 1e299 m
              ::testing::AllOf(::testing::HasSubstr("twin.yaml:1"),
                               ::testing::HasSubstr("payload.mass"),
                               ::testing::HasSubstr("magnitude at most 1e15")));
  EXPECT_THAT(message("sensor:\n  kind: camera\n"), ::testing::HasSubstr("expected one of pose, position"));
  EXPECT_THAT(
      message("payload: {mass: 1}\nbogus: 3\n"),
      ::testing::AllOf(::testing::HasSubstr("twin.yaml:2"), ::testing::HasSubstr("unknown key")));
  EXPECT_THAT(message("backlash:\n  - {joint: j1}\n"),
              ::testing::HasSubstr("twin.yaml:2: backlash[0].width: missing required field (rad)"));
  // Every problem of the file at once, in file order.
  EXPECT_EQ(message("sensor: {sigma_position: x}\nsimulation: {dt: y, setle: static}\n"),
            "twin.yaml:1: sensor.sigma_position: expected a standard deviation in m, got \"x\"\n"
            "twin.yaml:2: simulation.setle: unknown key 'setle' (did you mean 'settle'?)\n"
            "twin.yaml:2: simulation.dt: expected a time step in s, got \"y\"");
  const TwinOptions ok = LoadTwinOptionsString(
      "sensor: {kind: position, sigma_position: 1e-5, X_meas_base: {xyz: [1, 2, 3]}}\n"
      "environment: {ground: {height: -0.3}, keep_out: [{name: t, xyz: [1, 0, 0], size: [1, 1, "
      "1]}]}\n");
  EXPECT_EQ(ok.sensor.kind, SensorOptions::Kind::kPosition);
  EXPECT_TRUE(ok.environment.ground);
  EXPECT_DOUBLE_EQ(ok.sensor.X_meas_base.translation().z(), 3.0);
  // The earlier names of three keys are still read, each with a warning naming the new key.
  ::testing::internal::CaptureStderr();
  const TwinOptions old = LoadTwinOptionsString(
      "sensor: {sigma_orientation: 0.01, X_tracker_base: {xyz: [0, 0, 2]}}\n"
      "payload: {mass: 1, p_tool_mass: [0, 0, 0.1]}\n",
      "twin.yaml");
  const std::string warnings = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(old.sensor.sigma_rotation, 0.01);
  EXPECT_EQ(old.sensor.X_meas_base.translation().z(), 2.0);
  EXPECT_EQ(old.payload.p_tool_com.z(), 0.1);
  EXPECT_THAT(warnings, ::testing::HasSubstr("twin.yaml:1: sensor.sigma_orientation: warning: "
                                             "deprecated key; write 'sigma_rotation' instead"));
  EXPECT_THAT(warnings, ::testing::HasSubstr("sensor.X_tracker_base: warning"));
  EXPECT_THAT(warnings, ::testing::HasSubstr("twin.yaml:2: payload.p_tool_mass: warning"));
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
