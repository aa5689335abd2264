// SPDX-License-Identifier: MIT
// Self-collision pairs that overlap by construction at the reference pose are not checked;
// other pairs and the environment still are.
#include "twincal/twin/safety_checker.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/collision_shapes.h"

namespace twincal::twin {
namespace {

using ::testing::HasSubstr;

// Three planar links of 0.3 m. At q = 0 the spheres on the base (r = 0.35) and on link 2
// (r = 0.05 at its origin, 0.3 m out) overlap; link 3's sphere is 0.6 m out and clear.
constexpr char kArm[] = R"(name: three
joints:
  - {name: j1, d: 0, a: 0.3, alpha: 0, lower: -3, upper: 3}
  - {name: j2, d: 0, a: 0.3, alpha: 0, lower: -3, upper: 3}
  - {name: j3, d: 0, a: 0.3, alpha: 0, lower: -3, upper: 3}
)";

kinematics::RobotModel ArmWithSpheres() {
  kinematics::RobotModel dh = kinematics::LoadDhYamlString(kArm);
  std::vector<kinematics::Body> bodies = dh.bodies();
  auto sphere = [](double r) {
    kinematics::Geometry g;
    g.type = kinematics::GeometryType::kSphere;
    g.size = {r, 0, 0};
    return g;
  };
  bodies[0].collisions = {sphere(0.35)};
  bodies[2].collisions = {sphere(0.05)};
  bodies[3].collisions = {sphere(0.05)};
  return kinematics::RobotModel::FromDh("three", *dh.dh(), bodies);
}

TEST(SafetyCheckerTest, PairsTouchingAtTheReferencePoseAreIgnoredOthersAreNot) {
  const kinematics::RobotModel model = ArmWithSpheres();
  BodyShapes shapes(model);
  EnvironmentOptions env;
  env.ground = true;
  env.ground_height = -0.2;
  const SafetyChecker checker(model, shapes.per_body(), env);
  ASSERT_EQ(checker.IgnoredPairs().size(), 1u);
  EXPECT_EQ(checker.IgnoredPairs()[0], std::make_pair(std::string("base"), std::string("j2_link")));
  // Folding link 2 back brings link 3 onto the base: that is still a self-collision.
  const SafetyResult folded = checker.Check(Eigen::Vector3d(0, 2.9, 0));
  EXPECT_FALSE(folded.safe);
  EXPECT_THAT(folded.reason, HasSubstr("link 'base' and link 'j3_link' overlap"));
  EXPECT_TRUE(checker.Check(Eigen::Vector3d(0.5, 0.3, 0.2)).safe);
}

}  // namespace
}  // namespace twincal::twin
