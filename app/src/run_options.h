// SPDX-License-Identifier: MIT
// What `twincal run` is asked to do; shared by run and sweep.
#pragma once

#include <cstdint>
#include <string>

#include "scenario.h"

namespace twincal::app {

/// Command-line overrides of scenario fields (0 / empty: keep the scenario's value).
struct RunOverrides {
  int budget = 0;
  std::uint64_t seed = 0;
  std::string strategy;
  int pool_size = 0;  ///< candidate pool size
  int test_size = 0;  ///< random hold-out configurations
};

struct RunRequest {
  std::string scenario;  ///< may be empty with resume
  std::string out;
  std::string resume;
  bool quiet = false;
  bool no_plots = false;
  /// Refuse a run whose time estimate (run_time.h) exceeds this duration (ParseDuration's
  /// forms); "none": no check.
  std::string time_limit = "1-00:00:00";
  RunOverrides overrides;
};

/// Applies overrides and re-derives the seeds. Throws std::invalid_argument on a bad value.
void ApplyOverrides(const RunOverrides& overrides, Scenario* scenario);

struct JournalContents;
struct JournalIdentity;
/// Completes `overrides` from the journal's identity where they are not given.
void OverridesFromJournal(const JournalContents& contents, RunOverrides* overrides);
/// The scenario a journal was started with (its journaled text, relative paths resolved as
/// at the start). A journaled text that no longer parses is a JournalError naming journal_path.
Scenario ScenarioFromJournal(const JournalContents& contents, const std::string& journal_path);
/// What a journal records of a scenario (after overrides) to recognise its run.
JournalIdentity IdentityOf(const Scenario& scenario);

/// Runs (or resumes) one scenario; returns the exit code.
int RunScenario(const RunRequest& request);

}  // namespace twincal::app
