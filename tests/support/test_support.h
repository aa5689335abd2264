// SPDX-License-Identifier: MIT
// Shared test helpers: pose and matrix comparisons that print the difference, data paths,
// the messages of an options struct's IsValid and of a std::invalid_argument.
#pragma once

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <stdexcept>
#include <string>

#include "twincal/kinematics/pose.h"

namespace twincal::testing {

/// Path of a file shipped in the repository, e.g. DataPath("urdf/wam7.urdf").
inline std::string DataPath(const std::string& relative) {
  return std::string(TWINCAL_SOURCE_DIR) + "/" + relative;
}

/// Passes when both position (m) and orientation (rad) errors are within tolerance.
inline ::testing::AssertionResult PoseNear(const Eigen::Isometry3d& X_a,
                                           const Eigen::Isometry3d& X_b, double tol_position,
                                           double tol_rotation) {
  const kinematics::Vector6d e = kinematics::PoseError(X_a, X_b);
  const double ep = e.head<3>().norm(), er = e.tail<3>().norm();
  if (ep <= tol_position && er <= tol_rotation) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "position error " << ep << " m (tol " << tol_position << "), rotation error " << er
         << " rad (tol " << tol_rotation << ")\n  a: t = [" << X_a.translation().transpose()
         << "]\n  b: t = [" << X_b.translation().transpose() << "]";
}

/// Passes when max |a - b| <= tol; prints the largest difference and where it is.
inline ::testing::AssertionResult MatrixNear(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                             double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure()
           << "size " << a.rows() << "x" << a.cols() << " vs " << b.rows() << "x" << b.cols();
  }
  Eigen::Index r = 0, c = 0;
  const double d = (a - b).cwiseAbs().maxCoeff(&r, &c);
  if (d <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "max |a - b| = " << d << " at (" << r << ", " << c << "): " << a(r, c) << " vs "
         << b(r, c) << " (tol " << tol << ")";
}

/// What options.IsValid(&why) reports ("" when valid).
template <typename Options>
std::string Why(const Options& options) {
  std::string why;
  return options.IsValid(&why) ? "" : why;
}

/// The message of the std::invalid_argument f() throws ("" if it throws none).
template <typename F>
std::string ThrownMessage(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace twincal::testing
