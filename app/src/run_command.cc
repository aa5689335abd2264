// SPDX-License-Identifier: MIT
// twincal run: a twin-in-the-loop calibration from a scenario file, journaled and resumable.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "commands.h"
#include "journal.h"
#include "progress.h"
#include "report_html.h"
#include "results.h"
#include "run_limits.h"
#include "run_memory.h"
#include "run_time.h"
#include "run_options.h"
#include "scenario.h"
#include "sim_source.h"
#include "test_set.h"
#include "twincal/calib/calibrator.h"
#include "twincal/calib/strategy.h"
#include "twincal/kinematics/atomic_file.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string Timestamp() {
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&now));
  return buf;
}

// The journaled rows must fit the run they resume: as many joints as the robot, inside its
// limits, no more rows than the budget. A hand-edited or foreign journal is refused (exit 2)
// naming the row, instead of being read past its end or blamed on the pose choice.
void CheckRecordedFitsRun(const std::string& journal_path,
                          const std::vector<calib::Measurement>& recorded,
                          const kinematics::RobotModel& robot, int budget) {
  auto refuse = [&](const std::string& why) {
    return JournalError(journal_path + ": " + why + "; the journal is left untouched");
  };
  if (static_cast<int>(recorded.size()) > budget) {
    throw refuse(std::to_string(recorded.size()) + " measurement rows, more than the budget of " +
                 std::to_string(budget));
  }
  for (std::size_t i = 0; i < recorded.size(); ++i) {
    const Eigen::VectorXd& q = recorded[i].q;
    const std::string row = "measurement row " + std::to_string(i);
    if (q.size() != robot.num_joints()) {
      throw refuse(row + ": " + std::to_string(q.size()) + " joint values, the robot has " +
                   std::to_string(robot.num_joints()) + " joints");
    }
    if (const std::string why = robot.CheckLimits(q); !why.empty())
      throw refuse(row + ": outside the joint limits (" + why + ")");
  }
}

}  // namespace

// The run's scenario: the file given, or (--resume without one) the journal's copy, with the
// overrides applied (on resume, the journal's overrides). A resumed run's journal is checked
// (read-only) before anything else: a corrupt or foreign one is refused untouched.
Scenario LoadRunScenario(const RunRequest& req) {
  RunOverrides overrides = req.overrides;
  std::optional<Scenario> loaded;
  if (!req.resume.empty()) {
    std::error_code ec;
    if (!fs::is_directory(req.resume, ec))
      throw std::invalid_argument("--resume: " + req.resume + " is not a run directory");
    const std::string journal_path = (fs::path(req.resume) / Journal::kFileName).string();
    const JournalContents c = Journal::Inspect(journal_path);
    OverridesFromJournal(c, &overrides);
    if (req.scenario.empty()) loaded = ScenarioFromJournal(c, journal_path);
  } else if (req.scenario.empty()) {
    throw std::invalid_argument("run: give SCENARIO or --resume RUN_DIR");
  }
  if (!loaded) loaded = LoadScenario(req.scenario);
  Scenario s = std::move(*loaded);
  ApplyOverrides(overrides, &s);
  return s;
}

// The run's summary on stdout and (unless --no-plots) its plots and HTML report.
void ReportRun(const RunRequest& req, const Scenario& s, const HoldOutSet& holdout,
               const calib::RunResult& result, const std::string& run_dir) {
  const calib::Metrics& fin = result.curve.empty() ? result.initial : result.curve.back();
  if (!req.quiet) {
    std::printf("%s: %s, %d measurements (%s)\n", s.name.c_str(), s.strategy.name.c_str(),
                fin.num_measurements, result.stop_reason.c_str());
    std::printf(
        "  hold-out position RMS %.6g mm -> %.6g mm, rotation RMS %.6g mrad -> %.6g "
        "mrad (%zu test poses)\n",
        result.initial.position_rms * 1e3, fin.position_rms * 1e3,
        result.initial.rotation_rms * 1e3, fin.rotation_rms * 1e3, holdout.set.q.size());
    if (result.failed_poses.failed > 0)
      std::printf("  %d poses not measured and skipped (last: %s)\n", result.failed_poses.failed,
                  result.failed_poses.last_failure.c_str());
    if (holdout.truth_failed > 0)
      std::printf("  %d test poses left out of the score (no settled truth; last: %s)\n",
                  holdout.truth_failed, holdout.truth_last_failure.c_str());
    std::printf("  results: %s\n", (fs::path(run_dir) / "results.json").string().c_str());
  }
  if (!req.no_plots) {
    std::string msg;
    if (DrawPlots(run_dir, &msg)) {
      if (!req.quiet) std::printf("  plots:   %s/*.png\n", run_dir.c_str());
    } else if (!req.quiet) {
      std::printf("  plots:   none (%s)\n", msg.c_str());
    }
    const bool html = TryWriteHtmlReport(run_dir, &msg);
    if (!req.quiet) std::printf("  report:  %s%s\n", html ? "" : "none: ", msg.c_str());
  }
  std::fflush(stdout);
}

int RunScenario(const RunRequest& req) {
  const auto t0 = Clock::now();
  const double time_limit =
      req.time_limit == "none" ? 0.0 : ParseDuration(req.time_limit, "--time-limit");
  const bool resume = !req.resume.empty();
  std::string run_dir = req.resume;
  Scenario s = LoadRunScenario(req);
  if (s.external)
    throw std::invalid_argument(s.path +
                                ": source: external: the measurements come from outside; "
                                "start a session instead (twincal session start SCENARIO --out "
                                "DIR, then twincal ask/tell DIR)");

  const JournalIdentity identity = IdentityOf(s);

  // The robot and the run's memory and time are checked before the run folder or journal
  // exist.
  const kinematics::RobotModel nominal = kinematics::LoadRobot(s.robot_file, s.load);
  CheckRunFitsInMemory(s, nominal.num_joints());
  CheckRunFitsInTime(s, nominal, time_limit, "--time-limit " + req.time_limit);

  if (!resume) {
    run_dir = !req.out.empty() ? req.out
                               : (fs::path("runs") / (s.name + "-" + s.strategy.name + "-seed" +
                                                      std::to_string(s.seed) + "-" + Timestamp()))
                                     .string();
    CreateOutputDirectory("--out", run_dir);
  }
  const std::string journal_path = (fs::path(run_dir) / Journal::kFileName).string();

  calib::RecordedRun recorded;
  std::optional<Journal> journal;
  if (resume) {
    journal.emplace(
        Journal::Resume(journal_path, identity, &recorded.measurements, &recorded.failures));
    CheckRecordedFitsRun(journal_path, recorded.measurements, nominal, s.calibrator.budget);
  } else {
    journal.emplace(Journal::Create(journal_path, identity, s.name, s.text, s.path));
    kinematics::WriteFileAtomically((fs::path(run_dir) / "scenario.yaml").string(), s.text);
  }

  Progress progress(Progress::DetectMode(stderr, req.quiet), s.calibrator.budget);
  if (resume)
    progress.Note("resuming " + run_dir + ": " + std::to_string(recorded.measurements.size()) +
                  " journaled measurements, " + std::to_string(recorded.failures.size()) +
                  " failed poses");
  progress.Note("estimated run time: about " +
                FormatDuration(EstimateRunTime(s, nominal).total()) + " (run_time.h)");

  std::unique_ptr<SimulatedSource> source = MakeSource(s, nominal);
  const HoldOutSet holdout = BuildHoldOutSet(s, nominal, *source);
  source->Replay(ReplayCommands(recorded));

  calib::Calibrator calibrator(nominal, s.calibrator);
  std::unique_ptr<calib::Strategy> strategy = calib::MakeStrategy(s.strategy);
  const double setup_seconds = Since(t0);

  const auto t_run = Clock::now();
  calib::RunResult result = calibrator.Run(
      *source, *strategy, holdout.set,
      [&](int index, const calib::Measurement& m) { journal->Append(index, m); },
      [&](const calib::Metrics& m) { progress.Update(m); }, recorded,
      [&](const calib::FailedPose& f) {
        journal->AppendFailure(f);
        progress.Note("pose not measured (skipped): " + f.message);
      });
  progress.Finish();
  const double run_seconds = Since(t_run);

  RunRecord record;
  record.scenario = &s;
  record.holdout = &holdout;
  record.result = &result;
  record.calibrator = &calibrator;
  record.nominal = &nominal;
  record.source_description = source->Describe();
  record.journal_hash = identity.Key();
  record.replayed = static_cast<int>(recorded.measurements.size());
  record.setup_seconds = setup_seconds;
  record.run_seconds = run_seconds;
  record.total_seconds = Since(t0);
  WriteResults(run_dir, record);

  ReportRun(req, s, holdout, result, run_dir);
  return kExitOk;
}

CommandRunner RegisterRun(CLI::App* app) {
  auto req = std::make_shared<RunRequest>();
  CLI::App* cmd = app->add_subcommand(
      "run",
      "Calibrate the scenario's simulated arm with the twin in the loop: measurements are "
      "journaled (RUN_DIR/journal.sqlite) before use; results.json, curve.csv, line.csv, "
      "errors.csv and plots go to the run directory");
  cmd->add_option("scenario", req->scenario, "Scenario YAML file (docs/scenarios.md)");
  cmd->add_option("--out", req->out,
                  "Run directory to create (default runs/NAME-STRATEGY-seedN-TIMESTAMP)");
  cmd->add_option("--resume", req->resume,
                  "Continue the interrupted run in RUN_DIR from its journal (SCENARIO optional: "
                  "the journaled scenario text is used)");
  cmd->add_flag("--quiet,-q", req->quiet, "No progress and no summary");
  cmd->add_option("--budget", req->overrides.budget,
                  "Override the scenario's budget (measurements)")
      ->check(IntegerIn(1, kMaxBudget));
  cmd->add_option("--seed", req->overrides.seed, "Override the scenario's master seed")
      ->check(IntegerIn(1, kMaxSeed));
  cmd->add_option("--strategy", req->overrides.strategy,
                  "Override the strategy: gp-ucb, ei, random, d-optimal, batch-ucb, ivr");
  cmd->add_option("--pool-size", req->overrides.pool_size,
                  "Override calibrator.pool.size (candidates)")
      ->check(IntegerIn(1, kMaxPoolSize));
  cmd->add_option("--test-size", req->overrides.test_size,
                  "Override test_set.size (random hold-out configurations)")
      ->check(IntegerIn(1, kMaxTestSize));
  cmd->add_flag("--no-plots", req->no_plots, "Do not draw the PNG plots nor write report.html");
  cmd->add_option("--time-limit", req->time_limit,
                  "Refuse the run, before it starts, if its time estimate exceeds this "
                  "(MM, HH:MM:SS, D-HH:MM...; none: no check)")
      ->capture_default_str();
  cmd->get_option("--resume")->excludes("--out");
  return [req]() { return RunScenario(*req); };
}

}  // namespace twincal::app
