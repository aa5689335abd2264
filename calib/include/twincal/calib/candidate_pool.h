// SPDX-License-Identifier: MIT
// The safe candidate pool: a low-discrepancy (Halton) set of configurations inside the joint
// limits, filtered by the source's safety check.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>

#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// Point i (0-based) of the d-dimensional Halton sequence in [0, 1)^d, with a random shift
/// (Cranley-Patterson rotation, mod 1) drawn from `seed` so that seeds give different pools.
/// Supports d <= 20.
Eigen::MatrixXd HaltonPoints(int dimension, int count, std::uint64_t seed, int skip = 20);

struct CandidatePoolOptions {
  int size = 4000;  ///< candidates wanted after filtering
  std::uint64_t seed = 1;
  /// Fraction of each joint's range kept (centred): 1 uses the full limits. Continuous
  /// joints use [-pi, pi].
  double range_fraction = 1.0;
  int max_draws_factor = 10;  ///< at most size * factor points are drawn and checked
};

struct CandidatePool {
  Eigen::MatrixXd q;  ///< n x M configurations (rad or m), all safe and inside the limits
  int rejected_unsafe = 0;
  int drawn = 0;
};

/// Draws the pool. `is_safe` may be empty (everything in the limits is kept).
CandidatePool MakeCandidatePool(const kinematics::RobotModel& model,
                                const CandidatePoolOptions& options,
                                const std::function<bool(const Eigen::VectorXd&)>& is_safe);

/// The joint box used for the pool: lower and upper bounds per joint (n x 2).
Eigen::MatrixXd PoolBox(const kinematics::RobotModel& model, double range_fraction);

}  // namespace twincal::calib
