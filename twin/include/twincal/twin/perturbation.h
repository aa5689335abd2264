// SPDX-License-Identifier: MIT
// The twin's actual geometry: the nominal model with its geometric errors, and the encoder
// offsets, given or drawn with a seed.
#pragma once

#include <Eigen/Core>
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

}  // namespace twincal::twin
