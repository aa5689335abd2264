// SPDX-License-Identifier: MIT
// One measurement of the robot's tool: the commanded joints and the pose a sensor reported.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace twincal::calib {

/// What a real sensor reports for one pose of the arm; the calibrator never sees more.
///
/// Frames: "meas" is the sensor's frame (a laser tracker, a camera rig, or the robot's base
/// frame when the sensor was registered to it); "tool" is the tracked frame on the arm (the
/// robot's tool frame, or a marker on it).
struct Measurement {
  /// Commanded joint values, size n (rad for revolute joints, m for prismatic ones).
  Eigen::VectorXd q;
  /// Measured pose of the tool in the measurement frame (translation in m). For a
  /// position-only measurement only the translation is meaningful.
  Eigen::Isometry3d X_meas_tool = Eigen::Isometry3d::Identity();
  /// True when the sensor measures the position only (3 residuals instead of 6).
  bool position_only = false;
  /// Standard deviation of each position coordinate (m); 0 = unknown (weight 1).
  double sigma_position = 0;
  /// Standard deviation of each rotation-vector component (rad); 0 = unknown (weight 1).
  double sigma_rotation = 0;
};

}  // namespace twincal::calib
