// SPDX-License-Identifier: MIT
#include "sweep_summary.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "twincal/kinematics/atomic_file.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json ReadResults(const std::string& dir) {
  const std::string file = (fs::path(dir) / "results.json").string();
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(file + ": cannot be read");
  try {
    json r = json::parse(in);
    if (!r.is_object() || !r["initial"].is_object() || !r["final"].is_object() ||
        !r["curve"].is_array())
      throw std::invalid_argument(file + ": expected the objects initial, final and curve");
    return r;
  } catch (const json::exception&) {
    throw std::invalid_argument(file + ": not valid JSON");
  }
}

}  // namespace

json WriteSweepSummary(const SweepPlan& plan, const std::vector<TaskOutcome>& outcomes) {
  json sweep;
  sweep["scenario"] = plan.scenario_name;
  sweep["scenario_file"] = plan.scenario_file;
  sweep["seeds"] = json::array();
  for (int seed = 1; seed <= plan.seeds; ++seed) sweep["seeds"].push_back(seed);
  std::ostringstream curve;  // written atomically below
  curve.precision(17);
  curve << "strategy,seed,num_measurements,position_rms_m,rotation_rms_rad,paper_norm\n";
  for (const auto& st : plan.strategies) {
    std::vector<double> finals;
    json runs = json::array();
    for (const TaskOutcome& o : outcomes) {
      if (o.task.strategy != st) continue;
      runs.push_back({{"seed", o.task.seed},
                      {"dir", o.task.dir},
                      {"state", o.state},
                      {"exit_code", o.exit_code ? json(*o.exit_code) : json()}});
      if (o.state != "done") continue;
      const json r = ReadResults(o.task.dir);
      finals.push_back(r["final"].value("position_rms", 0.0));
      auto row = [&](const json& m) {
        curve << st << ',' << o.task.seed << ',' << m.value("num_measurements", 0) << ','
              << m.value("position_rms", 0.0) << ',' << m.value("rotation_rms", 0.0) << ','
              << m.value("paper_norm", 0.0) << '\n';
      };
      row(r["initial"]);
      for (const auto& m : r["curve"]) row(m);
    }
    json entry;
    entry["runs"] = runs;
    entry["runs_ok"] = finals.size();
    if (!finals.empty()) {
      double mean = 0;
      for (double f : finals) mean += f / finals.size();
      std::sort(finals.begin(), finals.end());
      const size_t m = finals.size();
      entry["final_position_rms_mean"] = mean;
      entry["final_position_rms_median"] =
          m % 2 ? finals[m / 2] : 0.5 * (finals[m / 2 - 1] + finals[m / 2]);
    }
    sweep["strategies"][st] = entry;
  }
  kinematics::WriteFileAtomically((fs::path(plan.out) / "sweep_curve.csv").string(), curve.str());
  kinematics::WriteFileAtomically((fs::path(plan.out) / "sweep.json").string(),
                                  sweep.dump(2) + "\n");
  return sweep;
}

}  // namespace twincal::app
