// SPDX-License-Identifier: MIT
// Memory a run will need, estimated from its sizes before anything starts, so that a run
// that cannot fit is refused at once (exit 2) with the figures instead of ending hours later
// in std::bad_alloc or the OOM killer.
//
// With N = budget, M = pool size (doubled at most by refinement), G = output groups (the
// outputs, 3, 6 or 7, or 1 with calibrator.shared_kernel), d = joints and T = test poses:
//   pool posterior V      G N M 8 bytes (pool_posterior.h; float64)
//   GP factor and fits    3 G N^2 8 bytes (L, and the Gram matrix and its inverse of a fit)
//   candidates            d M 8 bytes x max_draws_factor (the drawn, unfiltered pool)
//   test set              T (d + 16) 8 bytes x 4 (configurations, truth, predictions)
#pragma once

#include <cstdint>
#include <string>

#include "scenario.h"

namespace twincal::app {

struct RunMemoryEstimate {
  double pool_posterior_bytes = 0;
  double gp_bytes = 0;
  double candidates_bytes = 0;
  double test_set_bytes = 0;
  double total() const {
    return pool_posterior_bytes + gp_bytes + candidates_bytes + test_set_bytes;
  }
};

/// The estimate above for scenario `s` on an arm of `num_joints` joints.
RunMemoryEstimate EstimateRunMemory(const Scenario& s, int num_joints);

/// Physical memory of this machine, lowered to the cgroup limit if one is set (bytes).
/// TWINCAL_MEMORY_LIMIT (bytes) overrides both (tests).
double AvailableMemoryBytes();

/// Throws std::invalid_argument when the estimate exceeds AvailableMemoryBytes(): the
/// message names the scenario file, what would be needed, what is there, and which sizes to
/// lower.
void CheckRunFitsInMemory(const Scenario& s, int num_joints);

/// "1.5 GB", "480 TB": bytes in decimal units for messages.
std::string FormatBytes(double bytes);

}  // namespace twincal::app
