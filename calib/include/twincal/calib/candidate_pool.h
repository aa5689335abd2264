// SPDX-License-Identifier: MIT
// The safe candidate pool: a low-discrepancy (Halton) set of configurations inside the joint
// limits, filtered by the source's safety check. The pool may be refined during a run with
// local perturbations of its best candidates (PoolRefinementOptions, candidate_refinement.h).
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

/// Local refinement of the pool around its best candidates, done by Calibrator::Run before
/// each selection round once the model has data: the `centers` best untaken candidates by the
/// strategy's acquisition (Strategy::Acquisition) each get `per_center` Gaussian perturbations
/// q + N(0, diag(radius * range_i)^2), range_i the width of joint i's pool box (PoolBox);
/// those outside the box or unsafe are dropped, the rest appended to the pool. A run adds at
/// most (rounds - 1) * centers * per_center candidates (the first round has no data). Needs a
/// strategy with an acquisition (gp-ucb, ei, batch-ucb). Draws are seeded by (pool seed,
/// round), so a resumed run refines exactly as the interrupted one.
struct PoolRefinementOptions {
  bool enabled = false;
  int centers = 4;       ///< candidates refined per round, >= 1
  int per_center = 8;    ///< perturbations drawn around each centre, >= 1
  double radius = 0.05;  ///< perturbation standard deviation per joint / pool-box width, (0, 1]

  /// True when disabled or every value is in its range; else false with *why.
  bool IsValid(std::string* why) const;
};

struct CandidatePoolOptions {
  int size = 4000;  ///< candidates wanted after filtering
  std::uint64_t seed = 1;
  /// Fraction of each joint's range kept (centred): 1 uses the full limits. Continuous
  /// joints use [-pi, pi].
  double range_fraction = 1.0;
  int max_draws_factor = 10;  ///< at most size * factor points are drawn and checked
  /// Used by Calibrator::Run (MakeCandidatePool draws the initial pool only).
  PoolRefinementOptions refine;

  /// size >= 1, range_fraction in (0, 1], refine valid; else false with *why.
  bool IsValid(std::string* why) const;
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
