// SPDX-License-Identifier: MIT
// A sweep's plan: the (strategy, seed) tasks of a paired comparison, each one run directory
// DIR/STRATEGY/seed-N. `twincal sweep` runs the tasks itself; `twincal sweep --slurm DIR`
// saves the plan as DIR/sweep_plan.json for a job array whose task I runs plan task I
// (`twincal sweep-task DIR I`), and `twincal report DIR` reads the tasks' states.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "run_options.h"

namespace twincal::app {

struct SweepTask {
  std::string strategy;
  int seed = 0;
  std::string dir;  ///< the run directory, out/STRATEGY/seed-N
};

struct SweepPlan {
  static constexpr const char* kFileName = "sweep_plan.json";

  std::string out;            ///< the sweep directory
  std::string scenario_name;  ///< the scenario's `name`
  std::string scenario_file;  ///< absolute path
  std::vector<std::string> strategies;
  int seeds = 0;   ///< seeds 1..seeds, shared by every strategy
  int budget = 0;  ///< 0: the scenario's

  /// Seed-major: seed 1 for every strategy, then seed 2, ...; a task's index is its
  /// position here (the Slurm array index).
  std::vector<SweepTask> Tasks() const;
  /// What `twincal run` is asked for a task started afresh (quiet, no plots).
  RunRequest FreshRun(const SweepTask& task) const;

  /// Writes out/sweep_plan.json (atomically).
  void Save() const;
  /// Reads dir/sweep_plan.json, its `out` replaced by dir. Throws std::invalid_argument naming
  /// the file and the field on a missing, malformed or inconsistent plan.
  static SweepPlan Load(const std::string& dir);
};

/// Parses a comma-separated strategy list, checking each name. Throws std::invalid_argument
/// ("--strategies: ...").
std::vector<std::string> ParseStrategies(const std::string& list);

/// Where a task stands, read from its run directory (never written).
struct TaskState {
  enum Kind { kDone, kFailed, kUnfinished, kMissing };
  Kind kind = kMissing;
  std::optional<int> exit_code;  ///< from DIR/task_status.json, when the task ended
  std::string detail;            ///< what was found, for the report
};

/// A task is done when its last attempt ended with exit code 0 (task_status.json) and its
/// results.json is there; failed when it ended otherwise; unfinished when it has a journal
/// but no end (running, killed, or its results deleted); missing when it has no journal.
TaskState InspectTask(const SweepTask& task);

/// The name of each kind ("done", "failed", "unfinished", "missing").
const char* TaskStateName(TaskState::Kind kind);

/// The task's end record, DIR/task_status.json: {"exit_code": C, "message": M}.
constexpr const char* kTaskStatusFile = "task_status.json";

}  // namespace twincal::app
