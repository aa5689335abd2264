// SPDX-License-Identifier: MIT
// TWINCAL_CHECK: silent when the condition holds; otherwise an InternalError (not a
// std::invalid_argument: the CLI maps it to exit 70, not to bad input's 2) naming the
// condition, file:line and the values.
#include "twincal/kinematics/check.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

namespace twincal::kinematics {
namespace {

int Twice(int x) { return 2 * x; }

// The message of the InternalError that f throws ("" if none or another type).
template <typename F>
std::string InternalErrorMessage(F f) {
  try {
    f();
  } catch (const std::invalid_argument&) {
    return "(std::invalid_argument)";
  } catch (const InternalError& e) {
    return e.what();
  }
  return "";
}

TEST(CheckTest, HoldingConditionsDoNothing) {
  const int rows = 6;
  TWINCAL_CHECK(rows == 6, rows);
  TWINCAL_CHECK(Twice(rows) == 12);
  SUCCEED();
}

TEST(CheckTest, FailureNamesTheConditionAndTheValues) {
  const int rows = 3, cols = 7;
  const std::string m = InternalErrorMessage([&] { TWINCAL_CHECK(rows == 6, rows, cols); });
  EXPECT_TRUE(std::regex_search(
      m, std::regex("^internal error: check_test.cc:[0-9]+: TWINCAL_CHECK\\(rows == 6\\) "
                    "failed with rows = 3, cols = 7 \\(a bug in twincal: please report it\\)$")))
      << m;
}

TEST(CheckTest, ArgumentsWithCommasInsideCallsKeepTheirNames) {
  const std::vector<int> v = {1, 2};
  const std::string m =
      InternalErrorMessage([&] { TWINCAL_CHECK(v.size() == 3, std::max(v[0], v[1]), v.size()); });
  EXPECT_NE(m.find("failed with std::max(v[0], v[1]) = 2, v.size() = 2"), std::string::npos) << m;
}

TEST(CheckTest, EigenValuesAndComparisonsArePrinted) {
  const Eigen::Vector2d x(1.5, -2.0);
  const std::string m =
      InternalErrorMessage([&] { TWINCAL_CHECK(x.allFinite() && x.norm() < 1, x.norm()); });
  EXPECT_NE(m.find("TWINCAL_CHECK(x.allFinite() && x.norm() < 1) failed with x.norm() = 2.5"),
            std::string::npos)
      << m;
}

TEST(CheckTest, NoValuesStillNamesTheCondition) {
  const std::string m = InternalErrorMessage([] { TWINCAL_CHECK(Twice(1) == 3); });
  EXPECT_NE(m.find("TWINCAL_CHECK(Twice(1) == 3) failed (a bug"), std::string::npos) << m;
}

}  // namespace
}  // namespace twincal::kinematics
