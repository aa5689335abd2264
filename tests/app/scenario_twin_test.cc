// SPDX-License-Identifier: MIT
// The scenario embeds the twin's options (issue 15 item 1) and the kinematic simulator draws
// through the twin's code (item 2): what both simulators make of one scenario.
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "scenario.h"
#include "scenario_problems.h"
#include "sim_source.h"
#include "test_support.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/options_yaml.h"
#include "twincal/twin/perturbation.h"

namespace twincal::app {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;

// The scenario's distortions, sensor, environment and simulation are the twin's options:
// the per-joint lists become named twin entries, and every twin simulation option is read.
TEST(ScenarioTwinTest, SectionsReadIntoTheTwinsOptions) {
  const Scenario s = LoadScenarioString(
      "name: t\nrobot: {file: planar2r.dh.yaml}\nbudget: 3\n"
      "distortions:\n"
      "  geometric: {bounds: planar2r.bounds.yaml, scale: 0.5}\n"
      "  encoder_offsets: [0.01, -0.02]\n"
      "  bending: {stiffness: [0, 3000]}\n"
      "  backlash: {joints: [0.002, 0]}\n"
      "environment:\n"
      "  ground_height: -0.3\n"
      "  keep_out: [{min: [1, 2, 3], max: [2, 4, 6]}]\n"
      "  gravity: [0, -9.81, 0]\n"
      "simulation: {settle: dynamic, dt: 0.002, max_steps: 500}\n",
      "s.yaml", kUrdfDir);
  ASSERT_TRUE(s.robot_checked);
  const twin::TwinOptions& o = s.twin;
  EXPECT_EQ(o.geometric.parameters, twin::GeometricPerturbation::Parameters::kDh);
  EXPECT_EQ(o.geometric.scale, 0.5);
  EXPECT_THAT(o.geometric.bounds_file, HasSubstr("planar2r.bounds.yaml"));
  EXPECT_EQ(o.encoder_offsets.values, Eigen::Vector2d(0.01, -0.02));
  ASSERT_EQ(o.bending.size(), 1u);  // the rigid link gets no entry
  EXPECT_EQ(o.bending[0].stiffness, 3000);
  ASSERT_EQ(o.backlash.size(), 1u);
  EXPECT_EQ(o.backlash[0].width, 0.002);
  EXPECT_TRUE(o.environment.ground);
  EXPECT_EQ(o.environment.ground_height, -0.3);
  ASSERT_EQ(o.environment.keep_out.size(), 1u);
  EXPECT_EQ(o.environment.keep_out[0].X_base_box.translation(), Eigen::Vector3d(1.5, 3, 4.5));
  EXPECT_EQ(o.environment.keep_out[0].size, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(o.simulation.gravity, Eigen::Vector3d(0, -9.81, 0));
  EXPECT_EQ(s.calibrator.parametric.gravity_base, o.simulation.gravity);
  EXPECT_EQ(o.simulation.settle, twin::SimulationOptions::Settle::kDynamic);
  EXPECT_EQ(o.simulation.dt, 0.002);
  EXPECT_EQ(o.simulation.max_steps, 500);
  // The twin's own range checks, at the line of the field.
  const auto p = Problems(
      "name: t\nrobot: {file: planar2r.dh.yaml}\nbudget: 3\n"
      "simulation:\n  dt: 0.5\n"
      "sensor:\n  kind: pose\n  sigma_rotation: -1\n");
  EXPECT_THAT(p, Contains("s.yaml:5: simulation.dt: expected a value in (0, 0.1] s, got 0.5"));
  EXPECT_THAT(p, Contains("s.yaml:8: sensor.sigma_rotation: expected a finite value >= 0 (rad), "
                          "got -1"));
  // gravity is the environment's: the simulation section does not take it too.
  EXPECT_THAT(Problems("name: t\nrobot: {file: planar2r.dh.yaml}\nbudget: 3\n"
                       "simulation: {gravity: [0, 0, -1]}\n"),
              Contains(HasSubstr("s.yaml:4: simulation.gravity: unknown key")));
}

// On a rigid arm the kinematic simulator is the Bullet twin's fast path: the same drawn DH
// errors and encoder offsets, the same noise stream, so the same reports up to Bullet's
// rounding (the twin composes its link transforms in Bullet, the simulator by FK).
TEST(ScenarioTwinTest, KinematicSimulatorReportsWhatTheRigidTwinReports) {
  constexpr double kRoundingTol = 1e-9;  // m and rad: two FK paths, 2 links
  const std::string text =
      "name: t\nrobot: {file: planar2r.dh.yaml}\nbudget: 3\n"
      "distortions:\n"
      "  geometric: {bounds: planar2r.bounds.yaml}\n"
      "  encoder_offsets: [0.01, -0.02]\n"
      "sensor: {sigma_position: 1.0e-3, sigma_rotation: 2.0e-3, X_meas_base: {xyz: [1, 0, 0]}}\n";
  Scenario s = LoadScenarioString(text, "s.yaml", kUrdfDir);
  const kinematics::RobotModel nominal = kinematics::LoadRobot(s.robot_file, s.load);
  const auto kinematic = MakeKinematicSource(s, nominal);
  const auto bullet = MakeTwinSource(s, nominal);
  double largest_noise = 0;
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector2d q(0.3 * k - 0.8, 1.1 - 0.25 * k);
    const calib::Measurement a = kinematic->Measure(q), b = bullet->Measure(q);
    EXPECT_LT((a.X_meas_tool.translation() - b.X_meas_tool.translation()).norm(), kRoundingTol)
        << k;
    EXPECT_LT((a.X_meas_tool.linear() - b.X_meas_tool.linear()).norm(), kRoundingTol) << k;
    EXPECT_EQ(a.sigma_position, b.sigma_position);
    EXPECT_EQ(a.sigma_rotation, b.sigma_rotation);
    const Eigen::Isometry3d truth = kinematic->TruePose(q);
    EXPECT_LT((truth.translation() - bullet->TruePose(q).translation()).norm(), kRoundingTol);
    largest_noise =
        std::max(largest_noise, (a.X_meas_tool.translation() - truth.translation()).norm());
  }
  EXPECT_GT(largest_noise, 1e-4);  // the reports do carry the sensor noise
  EXPECT_EQ(kinematic->Describe().substr(kinematic->Describe().find("DH deltas")),
            bullet->Describe().substr(bullet->Describe().find("DH deltas")));
}

// distortions.geometric.origin on an arm without a DH table (planar2r.urdf): every joint
// origin and the tool transform get x y z errors within the length and roll pitch yaw errors
// within the angle, the angle offsets none; both simulators apply the same draw.
TEST(ScenarioTwinTest, OriginErrorsOnAUrdfArm) {
  constexpr double kLengthM = 1e-3, kAngleRad = 2e-3;
  constexpr double kRoundingTol = 1e-9;  // m: two FK paths, 2 links
  const Scenario s = LoadScenarioString(
      "name: t\nrobot: {file: planar2r.urdf}\nbudget: 3\n"
      "distortions:\n"
      "  geometric: {origin: {length: 1.0e-3, angle: 2.0e-3}}\n"
      "sensor: {sigma_position: 0, sigma_rotation: 0}\n",
      "s.yaml", kUrdfDir);
  ASSERT_TRUE(s.robot_checked);
  const twin::GeometricPerturbation& g = s.twin.geometric;
  EXPECT_EQ(g.parameters, twin::GeometricPerturbation::Parameters::kOrigin);
  const kinematics::RobotModel nominal = kinematics::LoadRobot(s.robot_file, s.load);
  ASSERT_FALSE(nominal.dh());
  constexpr int kPer = kinematics::RobotModel::kParamsPerJoint;
  ASSERT_EQ(g.bounds.size(), nominal.num_origin_parameters());
  const twin::ActualGeometry a =
      twin::DrawActualGeometry(nominal, g, s.twin.encoder_offsets, s.DistortionSeed());
  ASSERT_EQ(a.geometric_delta.size(), g.bounds.size());
  for (int i = 0; i <= nominal.num_joints(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(g.bounds.segment<3>(kPer * i), Eigen::Vector3d::Constant(kLengthM));
    EXPECT_EQ(g.bounds.segment<3>(kPer * i + 3), Eigen::Vector3d::Constant(kAngleRad));
    EXPECT_LE(a.geometric_delta.segment<3>(kPer * i).cwiseAbs().maxCoeff(), kLengthM);
    EXPECT_LE(a.geometric_delta.segment<3>(kPer * i + 3).cwiseAbs().maxCoeff(), kAngleRad);
    EXPECT_GT(a.geometric_delta.segment<6>(kPer * i).cwiseAbs().maxCoeff(), 0.0);
    if (i < nominal.num_joints()) {
      EXPECT_EQ(g.bounds[kPer * i + 6], 0.0);  // the angle offset
    }
  }
  const auto kinematic = MakeKinematicSource(s, nominal);
  const auto bullet = MakeTwinSource(s, nominal);
  EXPECT_THAT(bullet->Describe(), HasSubstr("origin deltas max |.| "));
  double largest_error = 0;
  for (int k = 0; k < 5; ++k) {
    const Eigen::Vector2d q(0.3 * k - 0.6, 1.0 - 0.3 * k);
    const Eigen::Vector3d p_truth = kinematic->TruePose(q).translation();
    EXPECT_LT((p_truth - bullet->TruePose(q).translation()).norm(), kRoundingTol) << k;
    EXPECT_LT((p_truth - a.ToolPose(q).translation()).norm(), kRoundingTol) << k;
    largest_error = std::max(largest_error, (p_truth - nominal.ToolPose(q).translation()).norm());
  }
  EXPECT_GT(largest_error, 1e-4);  // the errors move the tool by more than noise would
}

// The kinematic simulator's safety check is the twin's: the same collision shapes (the
// lander's meshes) against the same ground plane and keep-out box, so both refuse the same
// configurations, for the same reason. Seeded configurations over the joint box.
TEST(ScenarioTwinTest, KinematicSimulatorRefusesThePosesTheTwinRefuses) {
  constexpr int kConfigurations = 300;
  const Scenario s = LoadScenarioString(
      "name: t\nrobot: {file: oceanwaters6.dh.yaml}\nbudget: 3\n"
      "distortions: {geometric: {bounds: oceanwaters6.bounds.yaml}}\n"
      "environment:\n  ground_height: -0.3\n"
      "  keep_out: [{min: [-0.6, -0.6, -0.3], max: [-0.15, 0.6, 0.1]}]\n",
      "s.yaml", kUrdfDir);
  const kinematics::RobotModel nominal = kinematics::LoadRobot(s.robot_file, s.load);
  const auto kinematic = MakeKinematicSource(s, nominal);
  const auto bullet = MakeTwinSource(s, nominal);
  std::mt19937_64 rng(7);
  int unsafe = 0;
  for (int k = 0; k < kConfigurations; ++k) {
    Eigen::VectorXd q(nominal.num_joints());
    for (int i = 0; i < q.size(); ++i) {
      q[i] = std::uniform_real_distribution<double>(nominal.joints()[i].lower,
                                                    nominal.joints()[i].upper)(rng);
    }
    std::string why_kinematic, why_bullet;
    const bool safe = kinematic->IsSafe(q, &why_kinematic);
    EXPECT_EQ(safe, bullet->IsSafe(q, &why_bullet)) << k << ": " << why_kinematic << why_bullet;
    EXPECT_EQ(why_kinematic, why_bullet) << k;
    unsafe += !safe;
  }
  // Both outcomes occur, so the agreement is not that of a check that always says the same.
  EXPECT_GT(unsafe, kConfigurations / 20);
  EXPECT_LT(unsafe, kConfigurations - kConfigurations / 20);
}

// A resumed kinematic run skips the noise draws of the journaled commands: after Replay of
// k commands, a measurement equals the (k + 1)-th of an uninterrupted source, bit for bit.
TEST(ScenarioTwinTest, KinematicReplaySkipsTheNoiseOfTheJournaledCommands) {
  const Scenario s = LoadScenarioString(
      "name: t\nrobot: {file: planar2r.dh.yaml}\nbudget: 3\n"
      "sensor: {sigma_position: 1.0e-3, sigma_rotation: 2.0e-3}\n",
      "s.yaml", kUrdfDir);
  const kinematics::RobotModel nominal = kinematics::LoadRobot(s.robot_file, s.load);
  std::vector<Eigen::VectorXd> done;
  for (int k = 0; k < 5; ++k) done.push_back(Eigen::Vector2d(0.2 * k - 0.5, 0.9 - 0.3 * k));
  const Eigen::Vector2d next(0.4, -0.6);
  const auto uninterrupted = MakeKinematicSource(s, nominal);
  for (const auto& q : done) uninterrupted->Measure(q);
  const auto resumed = MakeKinematicSource(s, nominal);
  resumed->Replay(done);
  const calib::Measurement a = uninterrupted->Measure(next), b = resumed->Measure(next);
  EXPECT_TRUE(a.X_meas_tool.isApprox(b.X_meas_tool, 0.0));
  const auto fresh = MakeKinematicSource(s, nominal);  // without the replay: other noise
  EXPECT_FALSE(fresh->Measure(next).X_meas_tool.isApprox(b.X_meas_tool, 0.0));
}

// sensor.scale_error, a field of the twin's SensorOptions only (twin_options.h and its table
// in twin_options.cc): read from scenarios and twin files, applied by both simulators.
TEST(ScenarioTwinTest, SensorScaleErrorReachesBothSimulators) {
  constexpr double kScale = 2e-3;
  const Scenario s = LoadScenarioString(
      "name: t\nrobot: {file: planar2r.dh.yaml}\nbudget: 3\nsensor: {scale_error: 2.0e-3}\n",
      "s.yaml", kUrdfDir);
  EXPECT_EQ(s.twin.sensor.scale_error, kScale);
  EXPECT_EQ(twin::LoadTwinOptionsString("sensor: {scale_error: 2.0e-3}\n").sensor.scale_error,
            kScale);
  const kinematics::RobotModel nominal = kinematics::LoadRobot(s.robot_file, s.load);
  const Eigen::Vector2d q(0.4, -0.7);
  constexpr double kSettleTol = 1e-12;  // m: the twin's truth is a second settle
  std::unique_ptr<SimulatedSource> sources[] = {MakeKinematicSource(s, nominal),
                                                MakeTwinSource(s, nominal)};
  for (const auto& source : sources) {
    const Eigen::Vector3d truth = source->TruePose(q).translation();
    EXPECT_LT((source->Measure(q).X_meas_tool.translation() - (1 + kScale) * truth).norm(),
              kSettleTol)
        << source->Describe();
  }
  EXPECT_THAT(Problems("name: t\nrobot: {file: planar2r.dh.yaml}\nbudget: 3\n"
                       "sensor:\n  scale_error: 0.5\n"),
              Contains("s.yaml:5: sensor.scale_error: expected a relative error in (-0.1, 0.1), "
                       "got 0.5"));
}

// A scenario read without its robot lacks its per-joint distortions: no simulator takes it.
TEST(ScenarioTwinTest, ScenarioReadWithoutItsRobotIsRefusedBySimulators) {
  const std::string text =
      "name: t\nrobot: {file: planar2r.dh.yaml}\nbudget: 3\n"
      "distortions: {backlash: {joints: [0.002, 0]}}\n";
  const Scenario s = LoadScenarioString(text, "s.yaml", kUrdfDir, /*check_robot=*/false);
  EXPECT_FALSE(s.robot_checked);
  EXPECT_TRUE(s.twin.backlash.empty());
  const kinematics::RobotModel nominal = kinematics::LoadRobot(s.robot_file, s.load);
  EXPECT_THROW(MakeSource(s, nominal), std::logic_error);
  EXPECT_EQ(LoadScenarioString(text, "s.yaml", kUrdfDir).twin.backlash.size(), 1u);
}

}  // namespace
}  // namespace twincal::app
