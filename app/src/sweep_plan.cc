// SPDX-License-Identifier: MIT
#include "sweep_plan.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "journal.h"
#include "run_limits.h"
#include "twincal/calib/strategy.h"
#include "twincal/kinematics/atomic_file.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const json& Field(const json& j, const std::string& key, bool (json::*is)() const,
                  const char* expected, const std::string& file) {
  if (!j.contains(key) || !(j[key].*is)())
    throw std::invalid_argument(file + ": field " + key + ": expected " + expected + ", got " +
                                (j.contains(key) ? j[key].type_name() : "nothing") +
                                " (not a twincal sweep --slurm folder?)");
  return j[key];
}

std::optional<json> ReadJson(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  try {
    return json::parse(in);
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

}  // namespace

std::vector<std::string> ParseStrategies(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  const auto& names = calib::StrategyNames();
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    if (std::find(names.begin(), names.end(), item) == names.end())
      throw std::invalid_argument("--strategies: unknown strategy '" + item + "'");
    if (std::find(out.begin(), out.end(), item) != out.end())
      throw std::invalid_argument("--strategies: '" + item + "' given twice");
    out.push_back(item);
  }
  if (out.empty()) throw std::invalid_argument("--strategies: empty list");
  return out;
}

std::vector<SweepTask> SweepPlan::Tasks() const {
  std::vector<SweepTask> tasks;
  for (int seed = 1; seed <= seeds; ++seed)
    for (const auto& st : strategies)
      tasks.push_back({st, seed, (fs::path(out) / st / ("seed-" + std::to_string(seed))).string()});
  return tasks;
}

RunRequest SweepPlan::FreshRun(const SweepTask& task) const {
  RunRequest r;
  r.scenario = scenario_file;
  r.out = task.dir;
  r.quiet = true;
  r.no_plots = true;
  r.overrides.seed = static_cast<std::uint64_t>(task.seed);
  r.overrides.strategy = task.strategy;
  r.overrides.budget = budget;
  return r;
}

void SweepPlan::Save() const {
  json j;
  j["format"] = "twincal-sweep-plan-1";
  j["scenario"] = scenario_name;
  j["scenario_file"] = scenario_file;
  j["strategies"] = strategies;
  j["seeds"] = seeds;
  j["budget"] = budget;
  json tasks = json::array();
  int index = 0;
  for (const SweepTask& t : Tasks())
    tasks.push_back({{"index", index++}, {"strategy", t.strategy}, {"seed", t.seed}});
  j["tasks"] = tasks;  // for people reading the file; Load re-derives them
  kinematics::WriteFileAtomically((fs::path(out) / kFileName).string(), j.dump(2) + "\n");
}

SweepPlan SweepPlan::Load(const std::string& dir) {
  const std::string file = (fs::path(dir) / kFileName).string();
  if (!fs::exists(file))
    throw std::invalid_argument(dir + ": no " + std::string(kFileName) +
                                " here (not a twincal sweep --slurm folder)");
  const std::optional<json> parsed = ReadJson(file);
  if (!parsed || !parsed->is_object()) throw std::invalid_argument(file + ": not a JSON object");
  const json& j = *parsed;
  if (j.value("format", std::string()) != "twincal-sweep-plan-1")
    throw std::invalid_argument(file + ": field format: expected \"twincal-sweep-plan-1\"");
  SweepPlan p;
  p.out = dir;
  p.scenario_name = Field(j, "scenario", &json::is_string, "a string", file).get<std::string>();
  p.scenario_file =
      Field(j, "scenario_file", &json::is_string, "a string", file).get<std::string>();
  const json& st = Field(j, "strategies", &json::is_array, "an array", file);
  std::string list;
  for (const json& s : st) {
    if (!s.is_string()) throw std::invalid_argument(file + ": field strategies: expected strings");
    list += s.get<std::string>() + ",";
  }
  try {
    p.strategies = ParseStrategies(list);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(file + ": field strategies: " + e.what());
  }
  p.seeds = Field(j, "seeds", &json::is_number_integer, "an integer", file).get<int>();
  p.budget = Field(j, "budget", &json::is_number_integer, "an integer", file).get<int>();
  if (p.seeds < 1 || p.seeds > 100000)
    throw std::invalid_argument(file + ": field seeds: expected 1..100000");
  if (p.budget < 0 || p.budget > kMaxBudget)
    throw std::invalid_argument(file + ": field budget: expected 0.." + std::to_string(kMaxBudget));
  return p;
}

const char* TaskStateName(TaskState::Kind kind) {
  switch (kind) {
    case TaskState::kDone:
      return "done";
    case TaskState::kFailed:
      return "failed";
    case TaskState::kUnfinished:
      return "unfinished";
    case TaskState::kMissing:
      return "missing";
  }
  return "?";
}

TaskState InspectTask(const SweepTask& task) {
  const fs::path dir(task.dir);
  TaskState s;
  const bool journal = fs::exists(dir / Journal::kFileName);
  const bool results = fs::exists(dir / "results.json");
  const std::optional<json> status = ReadJson(dir / kTaskStatusFile);
  if (status && status->is_object() && (*status)["exit_code"].is_number_integer()) {
    s.exit_code = (*status)["exit_code"].get<int>();
    if (*s.exit_code == 0 && results) {
      s.kind = TaskState::kDone;
      return s;
    }
    if (*s.exit_code != 0) {
      s.kind = TaskState::kFailed;
      s.detail = "exit code " + std::to_string(*s.exit_code) + ": " +
                 status->value("message", std::string("(no message)"));
      return s;
    }
  }
  if (!journal) {
    s.kind = TaskState::kMissing;
    s.detail = fs::exists(dir) ? "no journal in " + task.dir : "no run directory " + task.dir;
    return s;
  }
  s.kind = TaskState::kUnfinished;
  try {
    const JournalContents c = Journal::Inspect((dir / Journal::kFileName).string());
    s.detail = std::to_string(c.measurements.size()) + " of " + std::to_string(c.identity.budget) +
               " measurements journaled" +
               (results ? ", results.json without an end record" : ", no results.json");
  } catch (const std::exception& e) {
    s.detail = std::string("journal unreadable: ") + e.what();
  }
  return s;
}

}  // namespace twincal::app
