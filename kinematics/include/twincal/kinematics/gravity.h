// SPDX-License-Identifier: MIT
// The one gravity constant: every default gravity in twincal (the scenario's environment, the
// twin's simulation, the calibrator's parametric step and nonlinear identification) is this,
// so that the twin that simulates sag and the calibrator that models it agree unless a file
// says otherwise.
#pragma once

#include <Eigen/Core>

namespace twincal::kinematics {

/// Magnitude of gravity (m/s^2): standard gravity 9.80665 rounded to 9.81, the value the twin
/// and the shipped scenarios have always simulated (their pinned figures depend on it).
inline constexpr double kGravity = 9.81;

/// Default gravity acceleration in the robot base frame (m/s^2): down the base's -z axis.
inline Eigen::Vector3d DefaultGravityBase() { return Eigen::Vector3d(0.0, 0.0, -kGravity); }

}  // namespace twincal::kinematics
