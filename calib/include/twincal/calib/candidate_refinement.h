// SPDX-License-Identifier: MIT
// Local refinement of the candidate pool: new candidates drawn around the best untaken ones
// (by an acquisition score), kept only inside the pool box and when safe. Deterministic in
// (seed, round), so that a resumed run refines exactly as the interrupted one did.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "twincal/calib/candidate_pool.h"

namespace twincal::calib {

struct RefinedCandidates {
  Eigen::MatrixXd q;            ///< n x K new candidates (rad or m), in the box and safe
  std::vector<int> centers;     ///< pool indices refined around, best first
  int drawn = 0;                ///< perturbations drawn (centers x per_center)
  int rejected_out_of_box = 0;  ///< outside the pool box (hence possibly the joint limits)
  int rejected_unsafe = 0;      ///< inside the box, refused by is_safe
};

/// The k untaken candidates with the largest finite score, best first (ties: lower index).
/// \param[in] score size M; \param[in] taken size M.
std::vector<int> BestUntaken(const Eigen::VectorXd& score, const std::vector<bool>& taken, int k);

/// Draws options.per_center perturbations around each of the options.centers best untaken
/// candidates of `pool` (n x M) by `score` (size M, larger is better): per joint i,
/// q_i + radius * (box(i, 1) - box(i, 0)) * N(0, 1), from a generator seeded by
/// (seed, round) only. Keeps those inside `box` (n x 2, lower and upper bounds, inclusive)
/// that pass `is_safe` (may be empty: everything in the box is kept), in draw order.
/// Throws std::invalid_argument on inconsistent sizes or options (centers or per_center < 1,
/// radius outside (0, 1]).
RefinedCandidates RefineCandidates(const Eigen::MatrixXd& pool, const Eigen::VectorXd& score,
                                   const std::vector<bool>& taken, const Eigen::MatrixXd& box,
                                   const PoolRefinementOptions& options, std::uint64_t seed,
                                   int round,
                                   const std::function<bool(const Eigen::VectorXd&)>& is_safe);

/// Throws std::invalid_argument naming the bad field of `options` (when enabled).
void CheckRefinementOptions(const PoolRefinementOptions& options);

}  // namespace twincal::calib
