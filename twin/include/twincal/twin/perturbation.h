// SPDX-License-Identifier: MIT
// The twin's draws: its actual geometry (the nominal model with its geometric errors, and the
// encoder offsets, given or drawn with a seed) and its sensor-noise stream. Twin and the
// kinematic simulator (app/src/sim_source.cc) both draw through these, so that the same
// options and seed give the same arm and the same noise in either.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <string>

#include "twincal/kinematics/robot_model.h"
#include "twincal/twin/twin_options.h"

namespace twincal::twin {

/// Applies `p` to `nominal`: the given delta, or a uniform draw within the bounds from `rng`
/// (`bounds`, or else `bounds_file` read by kinematics::LoadDhHalfWidths, whose ModelError
/// it passes on; a theta the file leaves unbounded is not drawn).
/// Returns the applied delta (empty for kNone) in *applied when not null. Throws
/// std::invalid_argument naming the field for a size mismatch, a `p` that fails IsValid, or
/// kDh on a model without a DH table.
kinematics::RobotModel PerturbGeometry(const kinematics::RobotModel& nominal,
                                       const GeometricPerturbation& p, std::mt19937_64* rng,
                                       Eigen::VectorXd* applied = nullptr);

/// Encoder offsets of size n: the given values, or drawn in [-bound, bound], or zero. Throws
/// std::invalid_argument for a size other than n or an `e` that fails IsValid.
Eigen::VectorXd ResolveEncoderOffsets(int n, const EncoderOffsets& e, std::mt19937_64* rng);

/// The arm a twin seeded with `seed` has: PerturbGeometry, then ResolveEncoderOffsets, both
/// from one generator seeded by kinematics::MixSeed(seed). Throws as they do.
struct ActualGeometry {
  kinematics::RobotModel model;     ///< the nominal model with the geometric errors applied
  Eigen::VectorXd geometric_delta;  ///< the applied errors (empty: none)
  Eigen::VectorXd encoder_offsets;  ///< size n (rad or m)
  /// Rigid tool pose at command q_cmd: model.ToolPose(q_cmd + encoder_offsets).
  Eigen::Isometry3d ToolPose(const Eigen::VectorXd& q_cmd) const;
};
ActualGeometry DrawActualGeometry(const kinematics::RobotModel& nominal,
                                  const GeometricPerturbation& geometric,
                                  const EncoderOffsets& encoder_offsets, std::uint64_t seed);

/// The sensor-noise stream of a twin seeded with `seed`: standard normal draws (Box-Muller on
/// the raw 64-bit stream, identical in every process and standard library), six per report.
class SensorNoise {
 public:
  explicit SensorNoise(std::uint64_t seed);
  /// sensor.Report(X_meas_marker, ...) with the next three position, then three rotation
  /// draws (drawn for a position sensor too).
  Eigen::Isometry3d Report(const SensorOptions& sensor, const Eigen::Isometry3d& X_meas_marker);
  /// Advances the stream past `reports` reports, as that many Report calls would.
  void Skip(std::uint64_t reports);

 private:
  double Gaussian();
  std::mt19937_64 rng_;
};

}  // namespace twincal::twin
