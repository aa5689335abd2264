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

/// d, a, alpha half-widths per joint from a *.bounds.yaml file, as a 4 n DH bound vector
/// [d a alpha theta_offset] (theta_offset bound 0). Throws kinematics::ModelError with
/// file:line: on a bad file or a joint count other than n.
Eigen::VectorXd ReadDhBoundsFile(const std::string& path, int n);

/// Applies `p` to `nominal`: the given delta, or a uniform draw within the bounds from `rng`.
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
