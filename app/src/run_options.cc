// SPDX-License-Identifier: MIT
// Overrides and the journal's record of a run, shared by run, sweep and the sessions.
#include "run_options.h"

#include <algorithm>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "journal.h"
#include "run_limits.h"
#include "twincal/calib/strategy.h"

namespace twincal::app {

namespace fs = std::filesystem;

namespace {

void CheckOverrideRange(const char* flag, long long value, long long hi, const char* unit) {
  if (value < 0 || value > hi)
    throw std::invalid_argument(std::string(flag) + ": expected 1 to " + std::to_string(hi) + " " +
                                unit + ", got " + std::to_string(value));
}

}  // namespace

void ApplyOverrides(const RunOverrides& o, Scenario* s) {
  // The scenario parser's caps (run_limits.h) hold for the command line too.
  CheckOverrideRange("--budget", o.budget, kMaxBudget, "measurements");
  CheckOverrideRange("--pool-size", o.pool_size, kMaxPoolSize, "candidates");
  CheckOverrideRange("--test-size", o.test_size, kMaxTestSize, "configurations");
  if (o.budget > 0) s->calibrator.budget = o.budget;
  if (o.seed > 0) s->seed = o.seed;
  if (!o.strategy.empty()) {
    const auto& names = calib::StrategyNames();
    if (std::find(names.begin(), names.end(), o.strategy) == names.end())
      throw std::invalid_argument("--strategy: unknown strategy '" + o.strategy + "'");
    s->strategy.name = o.strategy;
    if (s->calibrator.pool.refine.enabled && !calib::StrategyHasAcquisition(o.strategy))
      throw std::invalid_argument("--strategy " + o.strategy +
                                  ": the scenario refines the pool (calibrator.pool.refine), "
                                  "which needs a strategy with an acquisition (" +
                                  calib::StrategiesWith(&calib::Strategy::has_acquisition) + ")");
  }
  if (o.pool_size > 0) s->calibrator.pool.size = o.pool_size;
  if (o.test_size > 0) s->test_set.random_size = o.test_size;
  s->ApplySeeds();
}

void OverridesFromJournal(const JournalContents& c, RunOverrides* overrides) {
  // Overrides not repeated on the command line come from the journal's header, so that
  // `run --resume DIR` alone continues the run as it was started.
  if (overrides->budget <= 0) overrides->budget = c.identity.budget;
  if (overrides->seed == 0) overrides->seed = c.identity.seed;
  if (overrides->strategy.empty()) overrides->strategy = c.identity.strategy;
  if (overrides->pool_size <= 0) overrides->pool_size = c.identity.pool_size;
  if (overrides->test_size <= 0) overrides->test_size = c.identity.test_size;
}

Scenario ScenarioFromJournal(const JournalContents& c, const std::string& journal_path) {
  // The scenario text as journaled, its relative paths resolved as at the start.
  const fs::path original(c.scenario_path);
  std::optional<Scenario> journaled;
  try {
    journaled = LoadScenarioString(c.scenario_text, original.filename().string(),
                                   original.parent_path().string());
  } catch (const ScenarioError& e) {
    // The text is the journal's copy: name the journal, not the original file.
    throw JournalError(journal_path + ": header field scenario_text (the journaled copy of " +
                       c.scenario_path + "): " + e.what());
  }
  journaled->path = c.scenario_path;
  return std::move(*journaled);
}

JournalIdentity IdentityOf(const Scenario& s) {
  JournalIdentity identity;
  identity.scenario_hash = HashHex(s.text);
  identity.seed = s.seed;
  identity.budget = s.calibrator.budget;
  identity.strategy = s.strategy.name;
  identity.pool_size = s.calibrator.pool.size;
  identity.test_size = s.test_set.random_size;
  return identity;
}

}  // namespace twincal::app
