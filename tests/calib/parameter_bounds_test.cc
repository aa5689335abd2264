// SPDX-License-Identifier: MIT
// The DH bounds file (parameter_bounds.h): the shipped Table I bounds, and errors that name
// the line and the field.
#include "twincal/calib/parameter_bounds.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "parametric_test_util.h"
#include "test_support.h"
#include "twincal/kinematics/error.h"

namespace twincal::calib {
namespace {

using kinematics::RobotModel;
using testing::LoadDhArm;
using twincal::testing::DataPath;

TEST(DhBounds, LoadsTheShippedTableIBounds) {
  const RobotModel wam = LoadDhArm("wam7");
  const ParameterBounds b = LoadDhBounds(DataPath("urdf/wam7.bounds.yaml"), wam);
  ASSERT_EQ(b.size(), 28);
  EXPECT_EQ(b.upper_delta[4 * 2 + 0], 0.2);   // j3.d
  EXPECT_EQ(b.lower_delta[4 * 2 + 2], -0.3);  // j3.alpha
  EXPECT_EQ(b.upper_delta[4 * 6 + 1], 0.01);  // j7.a
  EXPECT_TRUE(std::isinf(b.upper_delta[3]));  // theta: not bounded by the file
  for (const char* arm : {"planar2r", "oceanwaters6"}) {
    EXPECT_NO_THROW(
        LoadDhBounds(DataPath(std::string("urdf/") + arm + ".bounds.yaml"), LoadDhArm(arm)));
  }
}

TEST(DhBounds, ErrorsNameTheLineAndField) {
  const RobotModel model = LoadDhArm("planar2r");
  struct Case {
    const char* yaml;
    const char* expected;
  };
  const Case cases[] = {
      {"joints:\n  - {name: j1, d: 0.1, a: 0.2, alpha: 0.1}\n  - {name: j2, d: 0.1, a: 0.2, "
       "alpha: -0.1}\n",
       "<string>:3: joints[1].alpha: expected a non-negative bound in rad, got \"-0.1\""},
      {"joints:\n  - {name: j1, d: 0.1, a: 0.2, alpha: 0.1}\n  - {name: j9, d: 0.1, a: 0.2, "
       "alpha: 0.1}\n",
       "<string>:3: joints[1].name: robot \"planar2r\" has no joint \"j9\"; expected one of: j1, "
       "j2"},
      {"joints:\n  - {name: j1, d: 0.1, a: 0.2, alpha: 0.1}\n",
       "<string>:2: joints: no bounds for joint \"j2\" of robot \"planar2r\""},
      {"joints:\n  - {name: j1, d: 0.1, a: abc, alpha: 0.1}\n  - {name: j2, d: 0.1, a: 0.2, "
       "alpha: 0.1}\n",
       "<string>:2: joints[0].a: expected a non-negative bound in m, got \"abc\""},
      {"joints:\n  - {name: j1, d: 0.1, alpha: 0.1}\n",
       "<string>:2: joints[0].a: missing required field (a non-negative bound in m)"},
      {"robot: wam7\njoints: []\n",
       "<string>:1: robot: expected the robot \"planar2r\" being calibrated, got \"wam7\""},
      {"units: {d: mm}\njoints: []\n",
       "<string>:1: units.d: expected \"m\" (SI units only), got \"mm\""},
      {"joints: []\nlimits: 3\n",
       "<string>:2: limits: unknown key 'limits'"},
      {"robot: planar2r\n", "<string>:1: joints: missing required field"},
      {"joints: [\n", "<string>:"},
  };
  for (const Case& c : cases) {
    try {
      LoadDhBoundsString(c.yaml, model);
      ADD_FAILURE() << "no error for:\n" << c.yaml;
    } catch (const kinematics::ModelError& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos)
          << "got: " << e.what() << "\nexpected: " << c.expected;
    }
  }
  EXPECT_THROW(LoadDhBounds("/nonexistent/x.bounds.yaml", model), kinematics::ModelError);
  const RobotModel urdf = kinematics::LoadUrdfFile(DataPath("urdf/planar2r.urdf"));
  EXPECT_THROW(LoadDhBoundsString("joints: []\n", urdf), std::invalid_argument);
}

}  // namespace
}  // namespace twincal::calib
