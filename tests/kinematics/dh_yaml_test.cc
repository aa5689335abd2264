// SPDX-License-Identifier: MIT
// The DH YAML format: a valid file, and each bad input with its message.
#include <gtest/gtest.h>

#include "test_support.h"
#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::kinematics {
namespace {

using ::testing::HasSubstr;

constexpr char kValid[] = R"(name: two
convention: standard_dh
joints:
  - {name: j1, d: 0.1, a: 1.0, alpha: 0.0, lower: -3, upper: 3, mass: 1.0, radius: 0.03}
  - name: j2
    type: prismatic
    d: 0.0
    a: 0.5
    alpha: 1.5707963267948966
    theta: 0.25
    lower: 0.0
    upper: 0.4
)";

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadDhYamlString(yaml, {}, "two.yaml");
  } catch (const ModelError& e) {
    return e.what();
  }
  return "no error";
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(DhYamlTest, LoadsAValidTable) {
  const RobotModel model = LoadDhYamlString(kValid);
  ASSERT_EQ(model.num_joints(), 2);
  ASSERT_TRUE(model.dh().has_value());
  EXPECT_EQ(model.joints()[1].type, JointType::kPrismatic);
  EXPECT_DOUBLE_EQ(model.dh()->rows[1].theta_offset, 0.25);
  EXPECT_EQ(model.bodies()[1].name, "j1_link");
  EXPECT_EQ(model.bodies()[1].collisions.size(), 1u);
  // q = 0: x = a1 + a2 cos(0.25), y = a2 sin(0.25), z = d1.
  EXPECT_TRUE(testing::MatrixNear(
      model.ToolPose(Eigen::Vector2d::Zero()).translation(),
      Eigen::Vector3d(1.0 + 0.5 * std::cos(0.25), 0.5 * std::sin(0.25), 0.1), 1e-15));
}

TEST(DhYamlTest, MissingField) {
  EXPECT_THAT(ErrorOf(Replace(kValid, "    a: 0.5\n", "")),
              HasSubstr("two.yaml:5: joints[1].a: missing required field (a length in m)"));
}

TEST(DhYamlTest, NonNumericValue) {
  EXPECT_THAT(ErrorOf(Replace(kValid, "alpha: 1.5707963267948966", "alpha: abc")),
              HasSubstr("two.yaml:9: joints[1].alpha: expected an angle in rad, got \"abc\""));
}

TEST(DhYamlTest, HugeFiniteValueRefused) {
  // 1e300 m is finite but squares to infinity in every distance: refused with its line.
  EXPECT_THAT(ErrorOf(Replace(kValid, "    a: 0.5\n", "    a: 1e300\n")),
              HasSubstr("two.yaml:8: joints[1].a: expected a length in m of magnitude at most "
                        "1e9, got \"1e300\""));
}

TEST(DhYamlTest, UnknownKey) {
  EXPECT_THAT(ErrorOf(Replace(kValid, "    theta: 0.25", "    thetta: 0.25")),
              HasSubstr("two.yaml:10: joints[1].thetta: unknown key 'thetta' (did you mean "
                        "'theta'?)"));
}

TEST(DhYamlTest, DuplicateKeyNamesBothLines) {
  EXPECT_THAT(ErrorOf(Replace(kValid, "    theta: 0.25\n", "    theta: 0.25\n    theta: 0.5\n")),
              HasSubstr("two.yaml:11: joints[1].theta: duplicate key (first given at line 10)"));
  EXPECT_THAT(ErrorOf(std::string(kValid) + "name: again\n"),
              HasSubstr("two.yaml:13: name: duplicate key (first given at line 1)"));
}

// Found by fuzz_dh_yaml (tests/fuzz/regressions/dh_yaml_map_as_key.yaml): a key that is
// itself a list or mapping threw yaml-cpp's bad conversion instead of a ModelError.
TEST(DhYamlTest, ListAsAKeyIsAModelError) {
  EXPECT_THAT(ErrorOf(std::string(kValid) + "? [a, b]\n: 1\n"),
              HasSubstr("two.yaml:13: expected a plain key"));
}

// Found by fuzz_dh_yaml (tests/fuzz/regressions/dh_yaml_no_joints.yaml): a file without
// `joints` threw yaml-cpp's InvalidNode (uncaught: an abort) instead of a ModelError.
TEST(DhYamlTest, MissingJointsIsAModelError) {
  EXPECT_THAT(ErrorOf("name: armless\n"), HasSubstr("two.yaml:1: joints: missing required field"));
}

TEST(DhYamlTest, BaseOrToolLinkNotInTheTableIsRejected) {
  LoadOptions o;
  o.base_link = "nowhere";
  try {
    LoadDhYamlString(kValid, o, "two.yaml");
    ADD_FAILURE() << "no error";
  } catch (const ModelError& e) {
    EXPECT_THAT(e.what(), HasSubstr("two.yaml:1: base link 'nowhere': no such link"));
  }
  o = {};
  o.tool_link = "ghost";
  EXPECT_THROW(LoadDhYamlString(kValid, o, "two.yaml"), ModelError);
  const RobotModel model = LoadDhYamlString(kValid);
  o = {};
  o.base_link = model.base_link();
  o.tool_link = model.tool_link();
  EXPECT_NO_THROW(LoadDhYamlString(kValid, o, "two.yaml"));
}

TEST(DhYamlTest, LimitsAndTypes) {
  EXPECT_THAT(ErrorOf(Replace(kValid, "upper: 0.4", "upper: -0.4")),
              HasSubstr("joints[1].upper: expected lower <= upper"));
  EXPECT_THAT(
      ErrorOf(Replace(kValid, "type: prismatic", "type: spherical")),
      HasSubstr("joints[1].type: expected one of revolute, prismatic, continuous, got "
                "\"spherical\""));
  EXPECT_THAT(ErrorOf(Replace(kValid, "mass: 1.0", "mass: -1.0")),
              HasSubstr("joints[0].mass: expected a non-negative number, got \"-1.0\""));
  EXPECT_THAT(ErrorOf(Replace(kValid, "convention: standard_dh", "convention: modified_dh")),
              HasSubstr("two.yaml:2: convention: expected \"standard_dh\""));
}

TEST(DhYamlTest, MalformedYaml) {
  EXPECT_THAT(ErrorOf("name: [unclosed\n"), HasSubstr("two.yaml:"));
  EXPECT_THAT(ErrorOf("name: [unclosed\n"), HasSubstr("malformed YAML"));
}

}  // namespace
}  // namespace twincal::kinematics
