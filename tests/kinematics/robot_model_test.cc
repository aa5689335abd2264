// SPDX-License-Identifier: MIT
// Forward kinematics: the shipped arms against the paper's DH transform, DH to URDF export,
// offsets, folded fixed joints and their inertials.
#include "twincal/kinematics/robot_model.h"

#include <gtest/gtest.h>

#include <random>

#include "paper_arms.h"
#include "test_support.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::kinematics {
namespace {

constexpr double kFkTolerance = 1e-12;  // m and rad
constexpr int kNumConfigurations = 1000;
constexpr uint64_t kSeed = 20261214;

Eigen::VectorXd RandomConfiguration(const RobotModel& model, std::mt19937_64* rng) {
  Eigen::VectorXd q(model.num_joints());
  for (int i = 0; i < model.num_joints(); ++i) {
    const double lo = std::isfinite(model.joints()[i].lower) ? model.joints()[i].lower : -M_PI;
    const double hi = std::isfinite(model.joints()[i].upper) ? model.joints()[i].upper : M_PI;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(*rng);
  }
  return q;
}

RobotModel PaperDhModel(const testing::PaperArm& arm) {
  DhTable table;
  for (size_t i = 0; i < arm.rows.size(); ++i) {
    DhRow r;
    r.name = "j" + std::to_string(i + 1);
    r.d = arm.rows[i].d;
    r.a = arm.rows[i].a;
    r.alpha = arm.rows[i].alpha;
    r.lower = -3.0;
    r.upper = 3.0;
    table.rows.push_back(r);
  }
  return RobotModel::FromDh(arm.name, table);
}

class PaperArmTest : public ::testing::TestWithParam<testing::PaperArm> {};

TEST_P(PaperArmTest, DhModelMatchesThePaperTransform) {
  const RobotModel model = PaperDhModel(GetParam());
  std::mt19937_64 rng(kSeed);
  for (int t = 0; t < kNumConfigurations; ++t) {
    const Eigen::VectorXd q = RandomConfiguration(model, &rng);
    ASSERT_TRUE(testing::PoseNear(model.ToolPose(q), testing::PaperFk(GetParam(), q), kFkTolerance,
                                  kFkTolerance));
  }
}

TEST_P(PaperArmTest, ShippedUrdfAndDhYamlMatchThePaperTransform) {
  for (const std::string ext : {".urdf", ".dh.yaml"}) {
    const RobotModel model = LoadRobot(testing::DataPath("urdf/" + GetParam().name + ext));
    ASSERT_EQ(model.num_joints(), static_cast<int>(GetParam().rows.size())) << ext;
    std::mt19937_64 rng(kSeed);
    for (int t = 0; t < kNumConfigurations; ++t) {
      const Eigen::VectorXd q = RandomConfiguration(model, &rng);
      ASSERT_TRUE(testing::PoseNear(model.ToolPose(q), testing::PaperFk(GetParam(), q),
                                    kFkTolerance, kFkTolerance))
          << ext << " at q = " << q.transpose();
    }
  }
}

TEST_P(PaperArmTest, ShippedArmsHaveInertialsAndLimits) {
  const RobotModel model = LoadRobot(testing::DataPath("urdf/" + GetParam().name + ".urdf"));
  for (int i = 1; i < static_cast<int>(model.bodies().size()); ++i) {
    const Body& b = model.bodies()[i];
    EXPECT_GT(b.inertial.mass, 0.0) << b.name;
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(b.inertial.I_com_body)
                  .eigenvalues()
                  .minCoeff(),
              0.0)
        << b.name;
    EXPECT_FALSE(b.collisions.empty()) << b.name;
  }
  for (const Joint& j : model.joints()) EXPECT_LT(j.lower, j.upper) << j.name;
}

TEST_P(PaperArmTest, DhExportToUrdfRoundTrips) {
  RobotModel model = PaperDhModel(GetParam());
  // Non-zero offsets and a tool transform, so that the export has to fold them.
  Eigen::VectorXd dh = model.DhParameters();
  for (int i = 0; i < model.num_joints(); ++i) dh[4 * i + 3] = 0.1 * (i + 1);
  model.SetDhParameters(dh);
  const RobotModel exported = LoadUrdfString(ExportUrdf(model));
  ASSERT_EQ(exported.num_joints(), model.num_joints());
  std::mt19937_64 rng(kSeed);
  for (int t = 0; t < kNumConfigurations; ++t) {
    const Eigen::VectorXd q = RandomConfiguration(model, &rng);
    ASSERT_TRUE(
        testing::PoseNear(exported.ToolPose(q), model.ToolPose(q), kFkTolerance, kFkTolerance));
  }
}

INSTANTIATE_TEST_SUITE_P(Arms, PaperArmTest, ::testing::ValuesIn(testing::PaperArms()),
                         [](const auto& info) { return info.param.name; });

TEST(RobotModelTest, OffsetShiftsTheJointExactly) {
  RobotModel model = PaperDhModel(testing::PaperArms()[1]);
  Eigen::VectorXd p = model.OriginParameters();
  const int j = 2;
  constexpr double kOffset = 0.013;
  p[RobotModel::kParamsPerJoint * j + 6] += kOffset;
  RobotModel shifted = model;
  shifted.SetOriginParameters(p);
  std::mt19937_64 rng(kSeed);
  for (int t = 0; t < 100; ++t) {
    Eigen::VectorXd q = RandomConfiguration(model, &rng);
    Eigen::VectorXd q_shifted = q;
    q_shifted[j] += kOffset;
    ASSERT_TRUE(testing::PoseNear(shifted.ToolPose(q), model.ToolPose(q_shifted), kFkTolerance,
                                  kFkTolerance));
  }
}

TEST(RobotModelTest, FoldsFixedJointsAndTheirInertials) {
  const std::string xml = R"(<robot name="folded">
    <link name="base"/>
    <link name="a"><inertial><mass value="2"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <link name="bracket"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <link name="b"/>
    <link name="tip"/>
    <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
      <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <joint name="fix" type="fixed"><parent link="a"/><child link="bracket"/><origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/></joint>
    <joint name="j2" type="prismatic"><parent link="bracket"/><child link="b"/>
      <origin xyz="0 0.2 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.5" effort="1" velocity="1"/></joint>
    <joint name="tipj" type="fixed"><parent link="b"/><child link="tip"/><origin xyz="0 0 0.3"/></joint>
  </robot>)";
  const RobotModel model = LoadUrdfString(xml);
  ASSERT_EQ(model.num_joints(), 2);
  EXPECT_EQ(model.tool_link(), "tip");
  EXPECT_NEAR(model.bodies()[1].inertial.mass, 3.0, kFkTolerance);
  // COM of body a: (2 * 0 + 1 * (1, 0.5, 0)) / 3 with the bracket rotated by 90 deg.
  EXPECT_TRUE(testing::MatrixNear(model.bodies()[1].inertial.p_body_com,
                                  Eigen::Vector3d(1.0 / 3, 0.5 / 3, 0), 1e-12));
  const Eigen::Vector2d q(0.3, 0.25);
  // By hand: Rz(0.3) at z = 0.1, then (1, 0, 0) rotated by 90 deg about z, then (0, 0.2, 0)
  // in that frame, then the prismatic motion along its x, then 0.3 up.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translate(Eigen::Vector3d(0, 0, 0.1)).rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  X.translate(Eigen::Vector3d(1, 0, 0))
      .rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  X.translate(Eigen::Vector3d(0.25, 0.2, 0.3));
  EXPECT_TRUE(testing::PoseNear(model.ToolPose(q), X, kFkTolerance, kFkTolerance));
  EXPECT_TRUE(testing::PoseNear(
      model.LinkPose(q, "bracket"),
      Eigen::Isometry3d(
          Eigen::Translation3d(0, 0, 0.1) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
          Eigen::Translation3d(1, 0, 0) * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())),
      kFkTolerance, kFkTolerance));
  std::vector<Eigen::Isometry3d> frames;
  model.FramePoses(q, &frames);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_TRUE(testing::PoseNear(frames.back(), model.ToolPose(q), 0, 0));
}

TEST(RobotModelTest, CheckLimitsNamesTheJoint) {
  const RobotModel model = PaperDhModel(testing::PaperArms()[0]);
  EXPECT_EQ(model.CheckLimits(Eigen::Vector2d(0.5, -2.9)), "");
  EXPECT_EQ(model.CheckLimits(Eigen::Vector2d(0.5, 3.5)), "joint 'j2': q = 3.5 outside [-3, 3]");
}

}  // namespace
}  // namespace twincal::kinematics
