// SPDX-License-Identifier: MIT
#include "run_memory.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "twincal/calib/pool_posterior.h"
#include "twincal/calib/residual_model.h"

namespace twincal::app {

RunMemoryEstimate EstimateRunMemory(const Scenario& s, int num_joints) {
  const auto& c = s.calibrator;
  const double n = c.budget;
  const double m = static_cast<double>(c.pool.size) * (c.pool.refine.enabled ? 2.0 : 1.0);
  const double groups =
      c.residual.gp.shared_kernel ? 1.0 : calib::NumOutputs(c.residual.outputs);
  const double d = num_joints;
  const double t = static_cast<double>(s.test_set.random_size) +
                   (s.test_set.line.enabled ? s.test_set.line.points : 0);
  RunMemoryEstimate e;
  const double v_bytes = static_cast<double>(calib::BytesPerEntry(c.pool_storage));
  e.pool_posterior_bytes = groups * n * m * v_bytes;
  e.gp_bytes = 3.0 * groups * n * n * 8.0;
  e.candidates_bytes = d * c.pool.size * 8.0 * std::max(1, c.pool.max_draws_factor);
  e.test_set_bytes = t * (d + 16.0) * 8.0 * 4.0;
  return e;
}

double AvailableMemoryBytes() {
  if (const char* env = std::getenv("TWINCAL_MEMORY_LIMIT")) {
    char* end = nullptr;
    const double v = std::strtod(env, &end);
    if (end != env && v > 0) return v;
  }
  double bytes = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) *
                 static_cast<double>(::sysconf(_SC_PAGESIZE));
  for (const char* f : {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream in(f);
    double limit = 0;
    if (in >> limit && limit > 0) bytes = std::min(bytes, limit);
  }
  return bytes;
}

std::string FormatBytes(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (bytes >= 1000.0 && u < 6) bytes /= 1000.0, ++u;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g %s", bytes, units[u]);
  return buf;
}

void CheckRunFitsInMemory(const Scenario& s, int num_joints) {
  const RunMemoryEstimate e = EstimateRunMemory(s, num_joints);
  const double have = AvailableMemoryBytes();
  if (e.total() <= have) return;
  throw std::invalid_argument(
      s.path + ": the run would need about " + FormatBytes(e.total()) + " of memory (pool " +
      "posterior " + FormatBytes(e.pool_posterior_bytes) + " for budget " +
      std::to_string(s.calibrator.budget) + " x pool " + std::to_string(s.calibrator.pool.size) +
      " x output groups, GP " + FormatBytes(e.gp_bytes) + ", candidates " +
      FormatBytes(e.candidates_bytes) + ", test set " + FormatBytes(e.test_set_bytes) +
      "), more than the " + FormatBytes(have) +
      " available; lower budget, calibrator.pool.size or test_set.size, or set "
      "calibrator.shared_kernel: true");
}

}  // namespace twincal::app
