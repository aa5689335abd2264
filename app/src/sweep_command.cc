// SPDX-License-Identifier: MIT
// twincal sweep: a paired comparison of strategies over seeds. Every (strategy, seed) is one
// `twincal run` child process (same seed: same twin, pool and test set for every strategy),
// at most --jobs at a time; the results are gathered into sweep.json and sweep_curve.csv.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "commands.h"
#include "report_html.h"
#include "results.h"
#include "run_limits.h"
#include "scenario.h"
#include "twincal/calib/strategy.h"
#include "twincal/kinematics/atomic_file.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;

struct Job {
  std::string strategy;
  int seed = 0;
  std::string dir;
  pid_t pid = -1;
  int status = -1;
};

pid_t Spawn(const std::vector<std::string>& args, const std::string& log_path) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    close(fd);
  }
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv("/proc/self/exe", argv.data());
  _exit(127);
}

}  // namespace

CommandRunner RegisterSweep(CLI::App* app) {
  struct Options {
    std::string scenario, strategies = "gp-ucb,random", out;
    int seeds = 3, jobs = 0, budget = 0;
    bool no_plots = false, quiet = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "sweep",
      "Paired comparison of strategies over seeds 1..N (one `twincal run` process per "
      "strategy and seed, --jobs at a time); writes DIR/sweep.json, DIR/sweep_curve.csv, plots");
  cmd->add_option("scenario", opt->scenario, "Scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--strategies", opt->strategies,
                  "Comma-separated strategies (gp-ucb, ei, random, d-optimal, batch-ucb, ivr)")
      ->capture_default_str();
  cmd->add_option("--seeds", opt->seeds, "Number of seeds (1..N), shared by every strategy")
      ->check(IntegerIn(1, 100000))
      ->capture_default_str();
  cmd->add_option("--jobs,-j", opt->jobs, "Parallel runs (default: the number of cores)")
      ->check(IntegerIn(0, 4096));
  cmd->add_option("--out", opt->out, "Sweep directory (default runs/sweep-NAME)");
  cmd->add_option("--budget", opt->budget, "Override the scenario's budget")
      ->check(IntegerIn(1, kMaxBudget));
  cmd->add_flag("--no-plots", opt->no_plots, "Do not draw the PNG plots nor write report.html");
  cmd->add_flag("--quiet,-q", opt->quiet, "Only errors");
  return [opt]() {
    const Scenario s = LoadScenario(opt->scenario);
    std::vector<std::string> strategies;
    {
      std::stringstream ss(opt->strategies);
      std::string item;
      const auto& names = calib::StrategyNames();
      while (std::getline(ss, item, ',')) {
        if (item.empty()) continue;
        if (std::find(names.begin(), names.end(), item) == names.end())
          throw std::invalid_argument("--strategies: unknown strategy '" + item + "'");
        strategies.push_back(item);
      }
    }
    if (strategies.empty()) throw std::invalid_argument("--strategies: empty list");
    const std::string out = !opt->out.empty() ? opt->out : "runs/sweep-" + s.name;
    std::error_code ec;
    if (fs::exists(fs::path(out) / "sweep.json", ec))
      throw std::invalid_argument(out + ": a sweep is already there; choose another --out");
    const int jobs = opt->jobs > 0 ? opt->jobs : std::max(1u, std::thread::hardware_concurrency());
    const std::string scenario_abs = fs::absolute(opt->scenario).string();

    std::vector<Job> all;
    for (int seed = 1; seed <= opt->seeds; ++seed)
      for (const auto& st : strategies)
        all.push_back({st, seed, (fs::path(out) / st / ("seed-" + std::to_string(seed))).string()});

    size_t next = 0, done = 0;
    std::map<pid_t, size_t> running;
    while (done < all.size()) {
      while (running.size() < static_cast<size_t>(jobs) && next < all.size()) {
        Job& j = all[next];
        fs::create_directories(j.dir);
        std::vector<std::string> args = {"twincal",
                                         "run",
                                         scenario_abs,
                                         "--out",
                                         j.dir,
                                         "--seed",
                                         std::to_string(j.seed),
                                         "--strategy",
                                         j.strategy,
                                         "--quiet",
                                         "--no-plots"};
        if (opt->budget > 0) {
          args.push_back("--budget");
          args.push_back(std::to_string(opt->budget));
        }
        j.pid = Spawn(args, (fs::path(j.dir) / "log.txt").string());
        if (j.pid < 0) throw std::runtime_error("sweep: fork failed");
        running[j.pid] = next++;
      }
      int status = 0;
      const pid_t pid = waitpid(-1, &status, 0);
      if (pid < 0) break;
      auto it = running.find(pid);
      if (it == running.end()) continue;
      Job& j = all[it->second];
      j.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      running.erase(it);
      ++done;
      if (!opt->quiet)
        std::fprintf(stderr, "[%zu/%zu] %s seed %d: %s\n", done, all.size(), j.strategy.c_str(),
                     j.seed,
                     j.status == 0 ? "done" : ("failed, see " + j.dir + "/log.txt").c_str());
    }

    nlohmann::json sweep;
    sweep["scenario"] = s.name;
    sweep["scenario_file"] = scenario_abs;
    sweep["seeds"] = nlohmann::json::array();
    for (int seed = 1; seed <= opt->seeds; ++seed) sweep["seeds"].push_back(seed);
    std::ostringstream curve;  // written atomically below
    curve.precision(17);
    curve << "strategy,seed,num_measurements,position_rms_m,rotation_rms_rad,paper_norm\n";
    int failures = 0;
    for (const auto& st : strategies) {
      std::vector<double> finals;
      nlohmann::json runs = nlohmann::json::array();
      for (const Job& j : all) {
        if (j.strategy != st) continue;
        runs.push_back({{"seed", j.seed}, {"dir", j.dir}, {"exit_code", j.status}});
        if (j.status != 0) {
          ++failures;
          continue;
        }
        std::ifstream in(fs::path(j.dir) / "results.json");
        nlohmann::json r;
        in >> r;
        finals.push_back(r["final"].value("position_rms", 0.0));
        auto row = [&](const nlohmann::json& m) {
          curve << st << ',' << j.seed << ',' << m.value("num_measurements", 0) << ','
                << m.value("position_rms", 0.0) << ',' << m.value("rotation_rms", 0.0) << ','
                << m.value("paper_norm", 0.0) << '\n';
        };
        row(r["initial"]);
        for (const auto& m : r["curve"]) row(m);
      }
      nlohmann::json entry;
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
    kinematics::WriteFileAtomically((fs::path(out) / "sweep_curve.csv").string(), curve.str());
    kinematics::WriteFileAtomically((fs::path(out) / "sweep.json").string(), sweep.dump(2) + "\n");
    if (!opt->quiet) {
      for (const auto& [name, e] : sweep["strategies"].items())
        std::printf("%-10s final position RMS mean %.6g mm over %d runs\n", name.c_str(),
                    e.value("final_position_rms_mean", 0.0) * 1e3, e.value("runs_ok", 0));
      std::printf("sweep: %s/sweep.json\n", out.c_str());
    }
    if (!opt->no_plots) {
      std::string msg;
      if (DrawPlots(out, &msg)) {
        if (!opt->quiet) std::printf("plots: %s/*.png\n", out.c_str());
      } else if (!opt->quiet) {
        std::printf("plots: none (%s)\n", msg.c_str());
      }
      const bool html = TryWriteHtmlReport(out, &msg);
      if (!opt->quiet) std::printf("report: %s%s\n", html ? "" : "none: ", msg.c_str());
    }
    return failures == 0 ? kExitOk : kExitRuntimeFailure;
  };
}

}  // namespace twincal::app
