// SPDX-License-Identifier: MIT
// The recorded-measurement CSV: round trip, and each bad row with its line number.
#include "twincal/calib/measurement_csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/pose.h"

namespace twincal::calib {
namespace {

using ::testing::HasSubstr;

constexpr char kTwoJoints[] =
    "# a 2-joint log\n"
    "q1,q2,x,y,z,qw,qx,qy,qz\n"
    "0.1,0.2,1.0,2.0,0.0,1,0,0,0\n"
    "0.3,-0.4,1.5,0.5,0.1,0.7071067811865476,0,0,0.7071067811865476\n";

std::string ErrorOf(const std::string& text) {
  try {
    ParseMeasurementsCsv(text, 2, "log.csv");
  } catch (const kinematics::ModelError& e) {
    return e.what();
  }
  return "no error";
}

TEST(MeasurementCsvTest, ParsesAndRoundTrips) {
  const auto ms = ParseMeasurementsCsv(kTwoJoints, 2, "log.csv");
  ASSERT_EQ(ms.size(), 2u);
  EXPECT_DOUBLE_EQ(ms[1].q[1], -0.4);
  EXPECT_NEAR(kinematics::RotationLog(ms[1].X_meas_tool.linear()).z(), M_PI / 2, 1e-12);
  const auto again = ParseMeasurementsCsv(FormatMeasurementsCsv(ms), 2, "again.csv");
  ASSERT_EQ(again.size(), 2u);
  for (size_t i = 0; i < ms.size(); ++i) {
    EXPECT_EQ(again[i].q, ms[i].q);
    EXPECT_LT(kinematics::PoseError(again[i].X_meas_tool, ms[i].X_meas_tool).norm(), 1e-15);
  }
}

TEST(MeasurementCsvTest, PositionOnlyWithSigma) {
  const auto ms = ParseMeasurementsCsv("q1,q2,x,y,z,sigma_position\n0,0,1,2,3,1e-5\n", 2, "t.csv");
  ASSERT_EQ(ms.size(), 1u);
  EXPECT_TRUE(ms[0].position_only);
  EXPECT_DOUBLE_EQ(ms[0].sigma_position, 1e-5);
}

TEST(MeasurementCsvTest, BadRowsNameTheLine) {
  EXPECT_THAT(ErrorOf(std::string(kTwoJoints) + "0.1,0.2,1.0\n"),
              HasSubstr("log.csv:5: expected 9 columns, got 3"));
  EXPECT_THAT(ErrorOf(std::string(kTwoJoints) + "0.1,nan,1,2,0,1,0,0,0\n"),
              HasSubstr("log.csv:5: column 'q2': expected a finite number, got \"nan\""));
  EXPECT_THAT(ErrorOf(std::string(kTwoJoints) + "0.1,0.2,1,2,0,2,0,0,0\n"),
              HasSubstr("log.csv:5: column 'qw': expected a unit quaternion"));
  EXPECT_THAT(ErrorOf("q1,x,y,z\n"), HasSubstr("log.csv:1: header: expected the columns"));
  EXPECT_THAT(ErrorOf("q1,q2,q3,x,y,z,qw,qx,qy,qz\n"), HasSubstr("for a 2-joint robot"));
}

TEST(MeasurementCsvTest, TrailingGarbageAfterANulByteIsRejected) {
  const std::string row = std::string("0.1,0.2") + '\0' + "garbage,1,2,0,1,0,0,0\n";
  EXPECT_THAT(ErrorOf(std::string(kTwoJoints) + row),
              HasSubstr("log.csv:5: column 'q2': expected a finite number, got \"0.2\\0garbage\""));
}

TEST(MeasurementCsvTest, AbsurdMagnitudesAreRejected) {
  EXPECT_THAT(ErrorOf(std::string(kTwoJoints) + "0.1,0.2,1e308,2,0,1,0,0,0\n"),
              HasSubstr("log.csv:5: column 'x': expected a finite number, got \"1e308\""));
  EXPECT_THAT(ErrorOf(std::string(kTwoJoints) + "0.1,0.2,1,2,0,1,0,0,0\n"), HasSubstr("no error"));
}

}  // namespace
}  // namespace twincal::calib
