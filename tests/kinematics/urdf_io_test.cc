// SPDX-License-Identifier: MIT
// URDF loading: defaults, mesh URI resolution, and each bad input with its message.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_support.h"
#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::kinematics {
namespace {

using ::testing::HasSubstr;

// A two-joint arm; `extra` is spliced into the <robot> element.
std::string Arm(const std::string& link1_inertial = "", const std::string& extra = "",
                const std::string& j2_limit = "lower=\"-1\" upper=\"1\"") {
  return R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="l1">)" +
         link1_inertial + R"(</link>
  <link name="l2"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0"/><axis xyz="0 1 0"/><limit )" +
         j2_limit + R"( effort="1" velocity="1"/></joint>
)" + extra +
         "</robot>\n";
}

std::string ErrorOf(const std::string& xml, const LoadOptions& options = {}) {
  try {
    LoadUrdfString(xml, options, "arm.urdf");
  } catch (const ModelError& e) {
    return e.what();
  }
  return "no error";
}

TEST(UrdfIoTest, LoadsWithDefaultBaseAndTool) {
  const RobotModel model = LoadUrdfString(Arm());
  EXPECT_EQ(model.num_joints(), 2);
  EXPECT_EQ(model.base_link(), "base");
  EXPECT_EQ(model.tool_link(), "l2");
  EXPECT_TRUE(testing::MatrixNear(model.ToolPose(Eigen::Vector2d(M_PI / 2, 0)).translation(),
                                  Eigen::Vector3d(0, 1, 0), 1e-15));
}

TEST(UrdfIoTest, MalformedXmlNamesTheLine) {
  EXPECT_THAT(ErrorOf("<robot name=\"x\">\n  <link name=\"a\">\n</robot>"), HasSubstr("arm.urdf:"));
  EXPECT_THAT(ErrorOf("<robot name=\"x\">\n  <link name=\"a\">\n</robot>"),
              HasSubstr("malformed XML"));
}

TEST(UrdfIoTest, MissingParentLink) {
  const std::string xml =
      Arm("", R"(<joint name="j3" type="fixed"><parent link="ghost"/><child link="l2"/></joint>)");
  EXPECT_THAT(ErrorOf(xml),
              HasSubstr("arm.urdf:10: joint 'j3': parent link 'ghost' is not defined"));
}

TEST(UrdfIoTest, ToolWithNoSerialPathFromTheBase) {
  LoadOptions options;
  options.base_link = "l1";
  options.tool_link = "base";
  EXPECT_THAT(ErrorOf(Arm(), options),
              HasSubstr("tool link 'base': no serial path from base link 'l1' to it"));
  options.base_link = "";
  options.tool_link = "nowhere";
  EXPECT_THAT(ErrorOf(Arm(), options), HasSubstr("tool link 'nowhere': no such link"));
}

TEST(UrdfIoTest, NegativeMass) {
  const std::string inertial =
      R"(<inertial><mass value="-1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>)";
  EXPECT_THAT(ErrorOf(Arm(inertial)),
              HasSubstr("arm.urdf:4: link 'l1': expected a non-negative mass in kg, got -1"));
}

TEST(UrdfIoTest, NonNumericValue) {
  const std::string inertial =
      R"(<inertial><mass value="abc"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>)";
  EXPECT_THAT(
      ErrorOf(Arm(inertial)),
      HasSubstr("arm.urdf:4: link 'l1': <mass value>: expected 1 finite number, got \"abc\""));
  EXPECT_THAT(ErrorOf(Arm("", "", "lower=\"-1\" upper=\"x1\"")),
              HasSubstr("joint 'j2': <limit upper>: expected 1 finite number, got \"x1\""));
}

TEST(UrdfIoTest, InertiaMustBePositiveDefinite) {
  const std::string inertial =
      R"(<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="-1" ixy="0" ixz="0" iyz="0"/></inertial>)";
  EXPECT_THAT(ErrorOf(Arm(inertial)), HasSubstr("link 'l1': expected a positive-definite inertia"));
}

TEST(UrdfIoTest, LowerAboveUpperLimit) {
  EXPECT_THAT(ErrorOf(Arm("", "", "lower=\"2\" upper=\"1\"")),
              HasSubstr("joint 'j2': expected lower <= upper limit, got lower = 2, upper = 1"));
}

TEST(UrdfIoTest, SeveralLeavesNeedAToolChoice) {
  const std::string xml = Arm(
      "",
      R"(<link name="side"/><joint name="js" type="fixed"><parent link="base"/><child link="side"/></joint>)");
  EXPECT_THAT(ErrorOf(xml),
              HasSubstr("expected a single leaf link below it to use as the tool, found 2"));
  LoadOptions options;
  options.tool_link = "l2";
  EXPECT_NO_THROW(LoadUrdfString(xml, options));
}

TEST(UrdfIoTest, JointFromALinkToItselfIsRejected) {
  const std::string xml =
      Arm("", R"(<joint name="loop" type="fixed"><parent link="l2"/><child link="l2"/></joint>)");
  EXPECT_THAT(ErrorOf(xml), HasSubstr("arm.urdf:10: joint 'loop': parent and child are the same"));
}

TEST(UrdfIoTest, JointBackToAnAncestorIsACycle) {
  // base -> l1 -> l2, plus l2 -> a -> b -> a: a link with a second parent or a cycle.
  const std::string xml = Arm("", R"(<link name="a"/><link name="b"/>
<joint name="ja" type="fixed"><parent link="b"/><child link="a"/></joint>
<joint name="jb" type="fixed"><parent link="a"/><child link="b"/></joint>
)");
  EXPECT_THAT(ErrorOf(xml), HasSubstr("(the joint graph must be a tree)"));
  EXPECT_THAT(ErrorOf(xml), HasSubstr("closes a cycle"));
  LoadOptions options;
  options.tool_link = "a";
  EXPECT_THAT(ErrorOf(xml, options), HasSubstr("closes a cycle"));
}

TEST(UrdfIoTest, SecondParentJointIsRejected) {
  const std::string xml =
      Arm("", R"(<joint name="j3" type="fixed"><parent link="base"/><child link="l2"/></joint>)");
  EXPECT_THAT(ErrorOf(xml), HasSubstr("arm.urdf:10: joint 'j3': link 'l2' already has parent "
                                      "joint 'j2' (line 8)"));
}

// A chain of `n` fixed links after the arm's tool, as one URDF.
std::string LongChain(int n) {
  std::string extra = "<link name=\"c0\"/><joint name=\"f0\" type=\"fixed\"><parent "
                      "link=\"l2\"/><child link=\"c0\"/></joint>\n";
  for (int i = 1; i < n; ++i) {
    const std::string a = "c" + std::to_string(i - 1), b = "c" + std::to_string(i);
    extra += "<link name=\"" + b + "\"/><joint name=\"f" + std::to_string(i) +
             "\" type=\"fixed\"><parent link=\"" + a + "\"/><child link=\"" + b +
             "\"/></joint>\n";
  }
  return Arm("", extra);
}

TEST(UrdfIoTest, DeepChainBelowTheCapLoadsWithoutRecursion) {
  const int n = 4000;  // 8000 elements: near the cap, far past a recursive walk's comfort
  const RobotModel model = LoadUrdfString(LongChain(n));
  EXPECT_EQ(model.num_joints(), 2);
  EXPECT_EQ(model.tool_link(), "c" + std::to_string(n - 1));
  LoadOptions options;
  options.tool_link = "l2";  // the chain folds into the last body instead
  EXPECT_EQ(LoadUrdfString(LongChain(n), options).num_joints(), 2);
}

TEST(UrdfIoTest, HugeChainIsCappedWithTheLine) {
  EXPECT_THAT(ErrorOf(LongChain(100000)), HasSubstr("more than 10000 elements under <robot>"));
}

TEST(UrdfIoTest, UnreadableFile) {
  try {
    LoadUrdfFile("/nonexistent/arm.urdf");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/arm.urdf: cannot open the file"));
  }
}

class MeshUriTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ =
        std::filesystem::temp_directory_path() / ("twincal_mesh_uri_" + std::to_string(::getpid()));
    std::filesystem::create_directories(root_ / "pkgs" / "myarm" / "meshes");
    std::filesystem::create_directories(root_ / "pkgs" / "myarm" / "urdf");
    std::ofstream(root_ / "pkgs" / "myarm" / "meshes" / "l1.stl") << "solid x\nendsolid x\n";
  }
  void TearDown() override { std::filesystem::remove_all(root_); }
  std::filesystem::path root_;
};

TEST_F(MeshUriTest, ResolvesThroughPackagePathAndAncestors) {
  const std::string uri = "package://myarm/meshes/l1.stl";
  const std::string expected = (root_ / "pkgs/myarm/meshes/l1.stl").string();
  EXPECT_EQ(ResolveMeshUri(uri, "", {(root_ / "pkgs").string()}), expected);
  EXPECT_EQ(ResolveMeshUri(uri, (root_ / "pkgs/myarm/urdf").string(), {}), expected);
  EXPECT_EQ(ResolveMeshUri("file://" + expected, "", {}), expected);
  EXPECT_EQ(ResolveMeshUri("../meshes/l1.stl", (root_ / "pkgs/myarm/urdf").string(), {}), expected);
  EXPECT_EQ(ResolveMeshUri("package://other/meshes/l1.stl", "", {(root_ / "pkgs").string()}), "");
}

TEST_F(MeshUriTest, MissingMeshIsAnErrorOnlyWhenMeshesAreRequired) {
  const std::string visual =
      R"(<collision><geometry><mesh filename="package://nothere/m.stl"/></geometry></collision>)";
  const std::string xml = Arm(visual);
  LoadOptions options;
  options.package_path = {(root_ / "pkgs").string()};
  const RobotModel model = LoadUrdfString(xml, options);
  ASSERT_EQ(model.bodies()[1].collisions.size(), 1u);
  EXPECT_EQ(model.bodies()[1].collisions[0].mesh_path, "");
  options.require_meshes = true;
  const std::string error = ErrorOf(xml, options);
  EXPECT_THAT(error, HasSubstr("link 'l1': cannot resolve mesh 'package://nothere/m.stl'"));
  EXPECT_THAT(error, HasSubstr((root_ / "pkgs").string()));
}

}  // namespace
}  // namespace twincal::kinematics
