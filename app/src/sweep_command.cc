// SPDX-License-Identifier: MIT
// twincal sweep: a paired comparison of strategies over seeds. Every (strategy, seed) is one
// `twincal run` child process (same seed: same twin, pool and test set for every strategy),
// at most --jobs at a time; the results are gathered into sweep.json and sweep_curve.csv.
// With --slurm DIR the same tasks become a Slurm job array (slurm_script.h) instead.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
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
#include "run_time.h"
#include "scenario.h"
#include "slurm_script.h"
#include "sweep_plan.h"
#include "sweep_summary.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;

struct Job {
  SweepTask task;
  pid_t pid = -1;
  int status = -1;
};

std::vector<std::string> RunArgs(const RunRequest& r) {
  std::vector<std::string> args = {"twincal",
                                   "run",
                                   r.scenario,
                                   "--out",
                                   r.out,
                                   "--seed",
                                   std::to_string(r.overrides.seed),
                                   "--strategy",
                                   r.overrides.strategy,
                                   "--quiet",
                                   "--no-plots"};
  if (r.overrides.budget > 0) {
    args.push_back("--budget");
    args.push_back(std::to_string(r.overrides.budget));
  }
  return args;
}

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

// Runs every task of the plan as a child `twincal run`, at most `jobs` at a time.
std::vector<TaskOutcome> RunLocally(const SweepPlan& plan, int jobs, bool quiet) {
  std::vector<Job> all;
  for (const SweepTask& t : plan.Tasks()) all.push_back({t});
  size_t next = 0, done = 0;
  std::map<pid_t, size_t> running;
  while (done < all.size()) {
    while (running.size() < static_cast<size_t>(jobs) && next < all.size()) {
      Job& j = all[next];
      fs::create_directories(j.task.dir);
      j.pid = Spawn(RunArgs(plan.FreshRun(j.task)), (fs::path(j.task.dir) / "log.txt").string());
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
    if (!quiet)
      std::fprintf(stderr, "[%zu/%zu] %s seed %d: %s\n", done, all.size(), j.task.strategy.c_str(),
                   j.task.seed,
                   j.status == 0 ? "done" : ("failed, see " + j.task.dir + "/log.txt").c_str());
  }
  std::vector<TaskOutcome> outcomes;
  for (const Job& j : all)
    outcomes.push_back({j.task, j.status == 0 ? "done" : "failed", j.status});
  return outcomes;
}

// A path that goes verbatim into #SBATCH lines: no whitespace, quotes or '%'.
void CheckSlurmDir(const std::string& dir) {
  const std::string abs = fs::absolute(dir).string();
  for (char c : abs)
    if (std::isspace(static_cast<unsigned char>(c)) || c == '\'' || c == '"' || c == '%' ||
        c == '\\')
      throw std::invalid_argument("--slurm: " + abs +
                                  ": the sweep directory's path must not contain whitespace, "
                                  "quotes, backslashes or '%' (it goes into #SBATCH lines)");
  if (fs::exists(dir) && !fs::is_directory(dir))
    throw std::invalid_argument("--slurm: " + dir + " exists and is not a directory");
  if (fs::exists(fs::path(dir) / SweepPlan::kFileName) || fs::exists(fs::path(dir) / "sweep.json"))
    throw std::invalid_argument("--slurm: " + dir +
                                ": a sweep is already there; re-submit it with sbatch " + dir +
                                "/sweep.sbatch, or choose another directory");
}

}  // namespace

CommandRunner RegisterSweep(CLI::App* app) {
  struct Options {
    std::string scenario, strategies = "gp-ucb,random", out, slurm;
    int seeds = 3, jobs = 0, budget = 0;
    SlurmOptions slurm_options;
    bool no_plots = false, quiet = false, no_time_check = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "sweep",
      "Paired comparison of strategies over seeds 1..N (one `twincal run` process per "
      "strategy and seed, --jobs at a time); writes DIR/sweep.json, DIR/sweep_curve.csv, plots. "
      "With --slurm DIR: writes a Slurm job array DIR/sweep.sbatch instead (docs/slurm.md)");
  cmd->add_option("scenario", opt->scenario, "Scenario YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--strategies", opt->strategies,
                  "Comma-separated strategies (gp-ucb, ei, random, d-optimal, batch-ucb, ivr)")
      ->capture_default_str();
  cmd->add_option("--seeds", opt->seeds, "Number of seeds (1..N), shared by every strategy")
      ->check(IntegerIn(1, 100000))
      ->capture_default_str();
  cmd->add_option("--jobs,-j", opt->jobs,
                  "Parallel runs (default: the number of cores; with --slurm: at most this many "
                  "array tasks at once, default no limit)")
      ->check(IntegerIn(0, 4096));
  cmd->add_option("--out", opt->out, "Sweep directory (default runs/sweep-NAME)");
  cmd->add_option("--budget", opt->budget, "Override the scenario's budget")
      ->check(IntegerIn(1, kMaxBudget));
  cmd->add_option("--slurm", opt->slurm,
                  "Do not run: write the sweep directory DIR with sweep_plan.json and the job "
                  "array DIR/sweep.sbatch (one task per strategy and seed) to submit with sbatch");
  cmd->add_option("--time", opt->slurm_options.time,
                  "With --slurm: time limit per task (sbatch --time: MM, HH:MM:SS, D-HH:MM...)")
      ->capture_default_str();
  cmd->add_option("--mem", opt->slurm_options.mem,
                  "With --slurm: memory per task (sbatch --mem: e.g. 500M, 4G)")
      ->capture_default_str();
  cmd->add_flag("--no-plots", opt->no_plots, "Do not draw the PNG plots nor write report.html");
  cmd->add_flag("--quiet,-q", opt->quiet, "Only errors");
  cmd->get_option("--slurm")->excludes("--out");
  cmd->get_option("--time")->needs("--slurm");
  cmd->get_option("--mem")->needs("--slurm");
  cmd->add_flag("--no-time-check", opt->no_time_check,
                "With --slurm: do not refuse tasks whose time estimate (measured on a 2-core "
                "machine) exceeds --time")
      ->needs("--slurm");
  return [opt]() {
    const Scenario s = LoadScenario(opt->scenario);
    SweepPlan plan;
    plan.strategies = ParseStrategies(opt->strategies);
    plan.scenario_name = s.name;
    plan.scenario_file = fs::absolute(opt->scenario).string();
    plan.seeds = opt->seeds;
    plan.budget = opt->budget;
    if (!opt->slurm.empty()) {
      CheckSlurmDir(opt->slurm);
      const double task_seconds = ParseDuration(opt->slurm_options.time, "--time");
      CheckSlurmMem(opt->slurm_options.mem);
      // A task that would outlast its --time is refused now, not killed at the limit.
      Scenario task = s;
      if (plan.budget > 0) task.calibrator.budget = plan.budget;
      if (!opt->no_time_check) {
        CheckRunFitsInTime(task, kinematics::LoadRobot(task.robot_file, task.load),
                           task_seconds,
                           "the tasks' --time " + opt->slurm_options.time +
                               " (--no-time-check to submit anyway)");
      }
      opt->slurm_options.max_running = opt->jobs;
      plan.out = opt->slurm;
      fs::create_directories(plan.out);
      plan.Save();
      const std::string script =
          WriteSlurmScript(plan, opt->slurm_options, fs::read_symlink("/proc/self/exe").string());
      if (!opt->quiet)
        std::printf(
            "%zu array tasks (%zu strategies x %d seeds)\nsubmit: sbatch %s\nthen:   "
            "twincal report %s\n",
            plan.Tasks().size(), plan.strategies.size(), plan.seeds, script.c_str(),
            plan.out.c_str());
      return kExitOk;
    }
    plan.out = !opt->out.empty() ? opt->out : "runs/sweep-" + s.name;
    if (fs::exists(fs::path(plan.out) / "sweep.json"))
      throw std::invalid_argument(plan.out + ": a sweep is already there; choose another --out");
    CreateOutputDirectory("--out", plan.out);
    const int jobs = opt->jobs > 0 ? opt->jobs : std::max(1u, std::thread::hardware_concurrency());
    const std::vector<TaskOutcome> outcomes = RunLocally(plan, jobs, opt->quiet);
    const nlohmann::json sweep = WriteSweepSummary(plan, outcomes);
    int failures = 0;
    for (const TaskOutcome& o : outcomes) failures += o.state != "done";
    if (!opt->quiet) {
      for (const auto& [name, e] : sweep["strategies"].items())
        std::printf("%-10s final position RMS mean %.6g mm over %d runs\n", name.c_str(),
                    e.value("final_position_rms_mean", 0.0) * 1e3, e.value("runs_ok", 0));
      std::printf("sweep: %s/sweep.json\n", plan.out.c_str());
    }
    if (!opt->no_plots) {
      std::string msg;
      if (DrawPlots(plan.out, &msg)) {
        if (!opt->quiet) std::printf("plots: %s/*.png\n", plan.out.c_str());
      } else if (!opt->quiet) {
        std::printf("plots: none (%s)\n", msg.c_str());
      }
      const bool html = TryWriteHtmlReport(plan.out, &msg);
      if (!opt->quiet) std::printf("report: %s%s\n", html ? "" : "none: ", msg.c_str());
    }
    return failures == 0 ? kExitOk : kExitRuntimeFailure;
  };
}

}  // namespace twincal::app
