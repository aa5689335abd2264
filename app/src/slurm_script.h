// SPDX-License-Identifier: MIT
// The Slurm job-array script of `twincal sweep --slurm DIR`: DIR/sweep.sbatch, one array
// task per (strategy, seed) of the plan, each running `twincal sweep-task DIR I`.
#pragma once

#include <string>

#include "sweep_plan.h"

namespace twincal::app {

struct SlurmOptions {
  std::string time = "01:00:00";  ///< per task, sbatch --time
  std::string mem = "2G";         ///< per task, sbatch --mem
  int max_running = 0;            ///< the array's %N throttle; 0: none
};

/// (A Slurm time limit is read by ParseDuration, run_time.h.)
/// Checks a Slurm memory size: a positive integer with an optional unit K, M, G or T
/// (megabytes without one). Throws std::invalid_argument "--mem: ...".
void CheckSlurmMem(const std::string& mem);

/// The script's text. `twincal` is the absolute path of the executable the tasks run.
std::string SlurmScript(const SweepPlan& plan, const SlurmOptions& options,
                        const std::string& twincal);

/// Writes plan.out/sweep.sbatch (executable), creates plan.out/slurm-logs and returns the
/// script's path.
std::string WriteSlurmScript(const SweepPlan& plan, const SlurmOptions& options,
                             const std::string& twincal);

}  // namespace twincal::app
