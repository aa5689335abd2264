// SPDX-License-Identifier: MIT
// A sweep's summary: sweep.json (per strategy: the runs, how many ended well, the mean and
// median final hold-out position RMS) and sweep_curve.csv (every run's curve, 17 digits),
// gathered from the tasks' run directories. Written by `twincal sweep` when its runs end
// and by `twincal report` for a `sweep --slurm` folder.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sweep_plan.h"

namespace twincal::app {

struct TaskOutcome {
  SweepTask task;
  std::string state;             ///< TaskStateName(...)
  std::optional<int> exit_code;  ///< none: the task never ended
};

/// Reads results.json of every outcome in state "done", writes plan.out/sweep.json and
/// plan.out/sweep_curve.csv atomically and returns the sweep.json object. Throws
/// std::invalid_argument naming the file when a done task's results.json is unreadable.
nlohmann::json WriteSweepSummary(const SweepPlan& plan, const std::vector<TaskOutcome>& outcomes);

}  // namespace twincal::app
