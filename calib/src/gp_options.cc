// SPDX-License-Identifier: MIT
// Validation of the GP option structs: the Cholesky jitter policy (gaussian_process.h), the
// multi-output GP's (multi_output_gp.h) and the candidate-pool posterior's (pool_posterior.h).
#include <cmath>
#include <sstream>

#include "twincal/calib/gaussian_process.h"
#include "twincal/calib/multi_output_gp.h"
#include "twincal/calib/pool_posterior.h"

namespace twincal::calib {
namespace {

bool Fail(std::string* why, const std::string& what) {
  if (why) *why = what;
  return false;
}

}  // namespace

bool GpOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (!(jitter_initial > 0) || !std::isfinite(jitter_initial))
    os << "jitter_initial must be finite and > 0, got " << jitter_initial;
  else if (!(jitter_max >= 0) || !std::isfinite(jitter_max))
    os << "jitter_max must be finite and >= 0 (below jitter_initial: no jitter), got "
       << jitter_max;
  else if (!(jitter_factor > 1) || !std::isfinite(jitter_factor))
    os << "jitter_factor must be finite and > 1, got " << jitter_factor;
  else if (!(min_pivot_ratio >= 0) || !std::isfinite(min_pivot_ratio))
    os << "min_pivot_ratio must be finite and >= 0, got " << min_pivot_ratio;
  return os.str().empty() || Fail(why, "GpOptions: " + os.str());
}

bool MultiOutputGpOptions::IsValid(std::string* why) const {
  std::string sub;
  return gp.IsValid(&sub) || Fail(why, "MultiOutputGpOptions: " + sub);
}

bool PoolPosteriorOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (storage != PoolStorage::kFloat64 && storage != PoolStorage::kFloat32)
    os << "storage must be kFloat64 or kFloat32, got " << static_cast<int>(storage);
  else if (capacity < 0 || column_capacity < 0)
    os << "capacity and column_capacity must be >= 0 (0: grow as needed), got " << capacity
       << " and " << column_capacity;
  else if (num_threads < 1)
    os << "num_threads must be >= 1, got " << num_threads;
  return os.str().empty() || Fail(why, "PoolPosteriorOptions: " + os.str());
}

}  // namespace twincal::calib
