// SPDX-License-Identifier: MIT
// twincal report: summarise a run (or sweep) directory, draw its plots and its HTML page.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "report_html.h"
#include "results.h"
#include "sweep_plan.h"
#include "sweep_summary.h"

namespace twincal::app {
namespace {

using nlohmann::json;

// Checks the fields `report` reads; throws std::invalid_argument "FILE: field F: expected
// ..." (exit 2) instead of printing defaults or a raw json exception.
class JsonShape {
 public:
  explicit JsonShape(std::string file) : file_(std::move(file)) {}
  const json& Object(const json& parent, const std::string& key, const std::string& path) const {
    if (!parent.contains(key) || !parent[key].is_object())
      throw Bad(path + key, "expected an object", parent, key);
    return parent[key];
  }
  void Number(const json& parent, const std::string& key, const std::string& path) const {
    if (!parent.contains(key) || !(parent[key].is_number() || parent[key].is_null()))
      throw Bad(path + key, "expected a number", parent, key);
  }
  void String(const json& parent, const std::string& key, const std::string& path) const {
    if (!parent.contains(key) || !parent[key].is_string())
      throw Bad(path + key, "expected a string", parent, key);
  }

 private:
  std::invalid_argument Bad(const std::string& field, const std::string& expected,
                            const json& parent, const std::string& key) const {
    const std::string got =
        parent.contains(key) ? std::string(parent[key].type_name()) : std::string("nothing");
    return std::invalid_argument(file_ + ": field " + field + ": " + expected + ", got " + got +
                                 " (not a twincal " + "run or sweep folder?)");
  }
  std::string file_;
};

void CheckSweep(const json& j, const std::string& file) {
  const JsonShape c(file);
  if (!j.is_object()) throw std::invalid_argument(file + ": expected a JSON object at the top");
  c.String(j, "scenario", "");
  if (!j.contains("seeds") || !j["seeds"].is_array())
    throw std::invalid_argument(file + ": field seeds: expected an array");
  const json& st = c.Object(j, "strategies", "");
  for (const auto& [name, e] : st.items()) {
    const std::string p = "strategies." + name + ".";
    if (!e.is_object()) throw std::invalid_argument(file + ": field " + p + ": expected an object");
    c.Number(e, "runs_ok", p);
    for (const char* k : {"final_position_rms_mean", "final_position_rms_median"})
      if (e.contains(k)) c.Number(e, k, p);
  }
}

void CheckResults(const json& j, const std::string& file) {
  const JsonShape c(file);
  if (!j.is_object()) throw std::invalid_argument(file + ": expected a JSON object at the top");
  const json& sc = c.Object(j, "scenario", "");
  for (const char* k : {"name", "strategy", "model"}) c.String(sc, k, "scenario.");
  for (const char* part : {"initial", "final"}) {
    const json& m = c.Object(j, part, "");
    for (const char* k :
         {"num_measurements", "position_rms", "position_max", "rotation_rms", "paper_norm"})
      c.Number(m, k, std::string(part) + ".");
  }
  c.String(j, "stop_reason", "");
  c.Number(c.Object(j, "timings", ""), "total_seconds", "timings.");
}

// A `twincal sweep --slurm` folder: reads every task's state, writes sweep.json and
// sweep_curve.csv from the done ones, lists the others with the command that re-submits
// them; returns how many are not done.
int GatherPlannedSweep(const std::string& dir) {
  const SweepPlan plan = SweepPlan::Load(dir);
  const std::vector<SweepTask> tasks = plan.Tasks();
  std::vector<TaskOutcome> outcomes;
  std::string redo;
  int not_done = 0;
  for (size_t i = 0; i < tasks.size(); ++i) {
    const TaskState st = InspectTask(tasks[i]);
    outcomes.push_back({tasks[i], TaskStateName(st.kind), st.exit_code});
    if (st.kind == TaskState::kDone) continue;
    if (not_done++ == 0) std::cout << "tasks not done:\n";
    std::printf("  %-10s task %zu (%s, seed %d): %s\n", TaskStateName(st.kind), i,
                tasks[i].strategy.c_str(), tasks[i].seed, st.detail.c_str());
    redo += (redo.empty() ? "" : ",") + std::to_string(i);
  }
  WriteSweepSummary(plan, outcomes);
  std::printf("slurm sweep %s: %zu of %zu tasks done\n", dir.c_str(), tasks.size() - not_done,
              tasks.size());
  if (not_done > 0)
    std::printf("  re-submit what did not finish (running tasks aside): sbatch --array=%s %s\n",
                redo.c_str(), (std::filesystem::path(dir) / "sweep.sbatch").c_str());
  return not_done;
}

// A number, or 0 for null (a metric never computed).
double Num(const json& j) { return j.is_number() ? j.get<double>() : 0.0; }

}  // namespace

CommandRunner RegisterReport(CLI::App* app) {
  struct Options {
    std::string dir;
    bool no_plots = false;
    bool html = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "report",
      "Print the final metrics of a run or sweep directory and draw its PNG plots "
      "(scripts/plot_results.py, python3-matplotlib). For a `sweep --slurm` directory: first "
      "gather the finished tasks into sweep.json and list the others (exit 1 if any)");
  cmd->add_option("run_dir", opt->dir,
                  "Run directory (results.json) or sweep directory "
                  "(sweep.json)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_flag("--no-plots", opt->no_plots, "Do not draw the PNG plots");
  cmd->add_flag("--html", opt->html,
                "Also write DIR/report.html: the arm in 3D at each measurement, the hold-out "
                "errors and the curves, one self-contained page (docs/report.md)");
  return [opt]() {
    namespace fs = std::filesystem;
    const fs::path dir(opt->dir);
    const int not_done = fs::exists(dir / SweepPlan::kFileName) ? GatherPlannedSweep(opt->dir) : 0;
    const bool sweep = fs::exists(dir / "sweep.json");
    const fs::path file = dir / (sweep ? "sweep.json" : "results.json");
    std::ifstream in(file);
    if (!in) throw std::invalid_argument(opt->dir + ": no results.json or sweep.json here");
    nlohmann::json j;
    try {
      in >> j;
    } catch (const nlohmann::json::parse_error& e) {
      throw std::invalid_argument(file.string() + ": not valid JSON (parse error at byte " +
                                  std::to_string(e.byte) + ")");
    } catch (const nlohmann::json::exception&) {
      throw std::invalid_argument(file.string() + ": not valid JSON");
    }
    if (sweep) {
      CheckSweep(j, file.string());
    } else {
      CheckResults(j, file.string());
    }
    if (sweep) {
      std::cout << "sweep of " << j.value("scenario", "?") << " over " << j["seeds"].size()
                << " seeds\n";
      for (const auto& [name, st] : j["strategies"].items()) {
        std::printf("  %-10s final position RMS mean %.6g mm, median %.6g mm (%d runs ok)\n",
                    name.c_str(), Num(st.value("final_position_rms_mean", json())) * 1e3,
                    Num(st.value("final_position_rms_median", json())) * 1e3,
                    static_cast<int>(Num(st["runs_ok"])));
      }
    } else {
      const auto& fin = j["final"];
      const auto& ini = j["initial"];
      const std::string name = j["scenario"]["name"], strategy = j["scenario"]["strategy"],
                        model = j["scenario"]["model"], stop = j["stop_reason"];
      std::printf("%s (%s, %s): %d measurements, %s\n", name.c_str(), strategy.c_str(),
                  model.c_str(), static_cast<int>(Num(fin["num_measurements"])), stop.c_str());
      std::printf("  position RMS %.6g mm -> %.6g mm (max %.6g mm)\n",
                  Num(ini["position_rms"]) * 1e3, Num(fin["position_rms"]) * 1e3,
                  Num(fin["position_max"]) * 1e3);
      std::printf("  rotation RMS %.6g mrad -> %.6g mrad\n", Num(ini["rotation_rms"]) * 1e3,
                  Num(fin["rotation_rms"]) * 1e3);
      std::printf("  paper norm %.6g, run time %.3g s\n", Num(fin["paper_norm"]),
                  Num(j["timings"]["total_seconds"]));
    }
    if (opt->html) std::cout << "  report: " << WriteHtmlReport(opt->dir) << "\n";
    const int done_code = not_done > 0 ? kExitRuntimeFailure : kExitOk;
    if (opt->no_plots) return done_code;
    std::string msg;
    if (!DrawPlots(opt->dir, &msg)) {
      std::cerr << "twincal report: plots failed: " << msg << "\n";
      return kExitRuntimeFailure;
    }
    std::cout << "  plots: " << opt->dir << "/*.png\n";
    return done_code;
  };
}

}  // namespace twincal::app
