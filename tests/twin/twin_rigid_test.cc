// SPDX-License-Identifier: MIT
// The undistorted twin reproduces the nominal FK; offsets and geometric errors shift it as the
// perturbed model's FK; determinism; measurement noise and frames.
#include <random>

#include "test_support.h"
#include "twin_test_util.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/twin.h"

namespace twincal::twin {
namespace {

using testing::LoadArm;
using twincal::testing::DataPath;
using twincal::testing::PoseNear;

constexpr double kFkTolPosition = 1e-9;  // m
constexpr double kFkTolRotation = 1e-9;  // rad
constexpr int kNumConfigurations = 1000;

Eigen::VectorXd RandomConfiguration(const kinematics::RobotModel& m, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd q(m.num_joints());
  for (int i = 0; i < q.size(); ++i) {
    const double lo = m.joints()[i].lower, hi = m.joints()[i].upper;
    q[i] = lo + (hi - lo) * u(*rng);
  }
  return q;
}

class RigidArmTest : public ::testing::TestWithParam<std::string> {};

TEST_P(RigidArmTest, ZeroDistortionEqualsNominalFk) {
  const kinematics::RobotModel model = LoadArm(GetParam());
  Twin twin(model, TwinOptions{}, 1);
  std::mt19937_64 rng(42);
  double worst_p = 0, worst_r = 0;
  for (int t = 0; t < kNumConfigurations; ++t) {
    const Eigen::VectorXd q = RandomConfiguration(model, &rng);
    const Measurement m = twin.Measure(q);
    const kinematics::Vector6d e = kinematics::PoseError(m.X_base_tool_truth, model.ToolPose(q));
    worst_p = std::max(worst_p, e.head<3>().norm());
    worst_r = std::max(worst_r, e.tail<3>().norm());
    ASSERT_TRUE(PoseNear(m.X_base_tool_truth, model.ToolPose(q), kFkTolPosition, kFkTolRotation))
        << "configuration " << t << ": " << q.transpose();
    ASSERT_TRUE(PoseNear(m.X_meas_marker_measured, m.X_base_tool_truth, 1e-15, 1e-15));
  }
  RecordProperty("worst_position_error_m", std::to_string(worst_p));
  std::printf("%s: worst FK difference %.3g m, %.3g rad\n", GetParam().c_str(), worst_p, worst_r);
}

INSTANTIATE_TEST_SUITE_P(ShippedArms, RigidArmTest,
                         ::testing::Values("planar2r", "wam7", "oceanwaters6"));

TEST(TwinTest, EncoderOffsetShiftsFkExactly) {
  const kinematics::RobotModel model = LoadArm("wam7");
  TwinOptions o;
  o.encoder_offsets.values = Eigen::VectorXd::LinSpaced(7, -0.01, 0.02);
  Twin twin(model, o, 3);
  std::mt19937_64 rng(7);
  for (int t = 0; t < 50; ++t) {
    const Eigen::VectorXd q = RandomConfiguration(model, &rng) * 0.9;
    const Measurement m = twin.Measure(q);
    EXPECT_TRUE(PoseNear(m.X_base_tool_truth, model.ToolPose(q + o.encoder_offsets.values),
                         kFkTolPosition, kFkTolRotation));
  }
}

TEST(TwinTest, DrawnGeometricErrorsMatchPerturbedFk) {
  const kinematics::RobotModel model =
      kinematics::LoadRobot(DataPath("urdf/wam7.dh.yaml"));  // DH table: Table I bounds
  TwinOptions o;
  o.geometric.parameters = GeometricPerturbation::Parameters::kDh;
  o.geometric.bounds_file = DataPath("urdf/wam7.bounds.yaml");
  o.encoder_offsets.bound = 0.01;
  Twin twin(model, o, 11);
  ASSERT_EQ(twin.geometric_delta().size(), 28);
  EXPECT_GT(twin.geometric_delta().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LE(twin.geometric_delta().cwiseAbs().maxCoeff(), 0.3);
  std::mt19937_64 rng(8);
  for (int t = 0; t < 50; ++t) {
    const Eigen::VectorXd q = RandomConfiguration(model, &rng) * 0.9;
    const Measurement m = twin.Measure(q);
    EXPECT_TRUE(
        PoseNear(m.X_base_tool_truth, twin.RigidToolPose(q), kFkTolPosition, kFkTolRotation));
    EXPECT_FALSE(PoseNear(m.X_base_tool_truth, model.ToolPose(q), 1e-4, 1.0));
  }
  // geometric.scale multiplies the half-widths: the same draw, scaled (a power of two: exact).
  o.geometric.scale = 0.5;
  const ActualGeometry half =
      DrawActualGeometry(model, o.geometric, o.encoder_offsets, /*seed=*/11);
  EXPECT_EQ(half.geometric_delta, Eigen::VectorXd(0.5 * twin.geometric_delta()));
  EXPECT_EQ(half.encoder_offsets, twin.encoder_offsets());
}

TEST(TwinTest, OriginPerturbationGiven) {
  const kinematics::RobotModel model = LoadArm("planar2r");
  TwinOptions o;
  o.geometric.parameters = GeometricPerturbation::Parameters::kOrigin;
  o.geometric.delta = Eigen::VectorXd::Zero(model.num_origin_parameters());
  o.geometric.delta[7] = 0.01;  // j2.x
  Twin twin(model, o, 1);
  const Eigen::Vector2d q(0.3, -0.2);
  kinematics::RobotModel expected = model;
  expected.SetOriginParameters(model.OriginParameters() + o.geometric.delta);
  EXPECT_TRUE(PoseNear(twin.Measure(q).X_base_tool_truth, expected.ToolPose(q), kFkTolPosition,
                       kFkTolRotation));
}

TEST(TwinTest, SensorFramesAndNoise) {
  const kinematics::RobotModel model = LoadArm("wam7");
  TwinOptions o;
  o.sensor.kind = SensorOptions::Kind::kPosition;
  o.sensor.sigma_position = 1e-4;
  o.sensor.X_meas_base = kinematics::IsometryFromXyzRpy({2, 0.5, -0.3}, {0, 0, 0.7});
  o.sensor.X_tool_marker = kinematics::IsometryFromXyzRpy({0, 0, 0.05}, {0, 0, 0});
  Twin twin(model, o, 5);
  std::mt19937_64 rng(9);
  constexpr int kTrials = 300;
  double sum_sq = 0;
  for (int t = 0; t < kTrials; ++t) {
    const Measurement m = twin.Measure(RandomConfiguration(model, &rng) * 0.9);
    EXPECT_TRUE(m.position_only);
    const Eigen::Isometry3d expected =
        o.sensor.X_meas_base * m.X_base_tool_truth * o.sensor.X_tool_marker;
    EXPECT_TRUE(PoseNear(m.X_meas_marker_truth, expected, 1e-12, 1e-12));
    sum_sq += (m.X_meas_marker_measured.translation() - expected.translation()).squaredNorm();
  }
  const double sigma = std::sqrt(sum_sq / (3 * kTrials));
  EXPECT_NEAR(sigma, 1e-4, 1e-5);  // 3*300 samples: relative sd of the estimate ~2.4%
}

TEST(TwinTest, SameSeedIsBitIdentical) {
  const kinematics::RobotModel model = LoadArm("wam7");
  TwinOptions o;
  o.encoder_offsets.bound = 0.01;
  o.sensor.sigma_position = 1e-5;
  o.sensor.sigma_rotation = 1e-5;
  auto run = [&](std::uint64_t seed) {
    Twin twin(model, o, seed);
    std::mt19937_64 rng(3);
    std::vector<Eigen::Matrix4d> out;
    for (int t = 0; t < 5; ++t) {
      const Measurement m = twin.Measure(RandomConfiguration(model, &rng) * 0.8);
      out.push_back(m.X_meas_marker_measured.matrix());
      out.push_back(m.X_base_tool_truth.matrix());
    }
    return out;
  };
  const auto a = run(17), b = run(17), c = run(18);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE((a[i].array() == b[i].array()).all()) << i;
  EXPECT_FALSE((a[0].array() == c[0].array()).all());
}

TEST(TwinTest, RefusesOutOfLimitCommandNamingJoint) {
  const kinematics::RobotModel model = LoadArm("wam7");
  Twin twin(model, TwinOptions{}, 1);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[3] = 3.5;
  try {
    twin.Measure(q);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("j4"));
  }
  EXPECT_THROW(twin.Measure(Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

}  // namespace
}  // namespace twincal::twin
