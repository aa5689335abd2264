// SPDX-License-Identifier: MIT
// The caps on a run's sizes, one definition for every entry point: the scenario parser
// (the scenario reader), the command-line overrides of run and sweep, and the journal header read
// on --resume. Documented in docs/scenarios.md.
#pragma once

#include <limits>

namespace twincal::app {

inline constexpr long long kMaxBudget = 1000000;      ///< measurements per run
inline constexpr long long kMaxPoolSize = 10000000;   ///< candidate configurations
inline constexpr long long kMaxTestSize = 1000000;    ///< random hold-out configurations
inline constexpr long long kMaxLinePoints = 100000;   ///< points of the hold-out line
inline constexpr long long kMaxSeed = std::numeric_limits<long long>::max();

}  // namespace twincal::app
