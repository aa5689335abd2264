// SPDX-License-Identifier: MIT
// twincal session start|status|report, twincal ask, twincal tell: a calibration whose
// measurements come from outside (a live arm), one journaled call at a time (live_session.h).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "live_session.h"
#include "report_html.h"
#include "run_limits.h"
#include "tell_input.h"
#include "twincal/kinematics/error.h"

namespace twincal::app {
namespace {

nlohmann::json PoseLine(const calib::PendingPose& p) {
  return {{"round", p.round},
          {"slot", p.slot},
          {"q", std::vector<double>(p.q.data(), p.q.data() + p.q.size())}};
}

nlohmann::json Status(const LiveSession& live) {
  const calib::ActiveSession& s = live.session();
  nlohmann::json j;
  j["scenario"] = live.scenario().name;
  j["strategy"] = live.scenario().strategy.name;
  j["seed"] = live.scenario().seed;
  j["source"] = live.scenario().external ? "external" : "simulated scenario, told";
  j["measurements"] = s.num_measurements();
  j["budget"] = live.scenario().calibrator.budget;
  j["round"] = s.round();
  j["done"] = s.done();
  nlohmann::json pending = nlohmann::json::array();
  for (const auto& p : s.pending()) pending.push_back(PoseLine(p));
  j["pending"] = pending;
  j["failed_poses"] = live.failures().size();
  const calib::Metrics& m = s.result().curve.empty() ? s.result().initial : s.result().curve.back();
  j["last_scored"] = {{"num_measurements", m.num_measurements},
                      {"position_rms", m.position_rms},
                      {"rotation_rms", m.rotation_rms}};
  return j;
}

// A told measurement that is already in the journal, bit for bit (a tell repeated after a
// kill): skipped, not taken twice.
bool AlreadyRecorded(const LiveSession& live, const calib::Measurement& m) {
  for (const calib::Measurement& r : live.measurements())
    if (r.q.size() == m.q.size() && r.q == m.q &&
        r.X_meas_tool.translation() == m.X_meas_tool.translation() &&
        (m.position_only || r.X_meas_tool.linear() == m.X_meas_tool.linear()))
      return true;
  return false;
}

// A failed pose already in the journal (a tell repeated after a kill): the same q, bit for
// bit, and no longer pending.
bool AlreadyFailed(const LiveSession& live, const Eigen::VectorXd& q) {
  if (live.PendingAt(q)) return false;
  for (const calib::FailedPose& f : live.failures())
    if (f.q.size() == q.size() && f.q == q) return true;
  return false;
}

// A failed pose must be pending now and not also measured in the same input.
void CheckFailure(const LiveSession& live, const ToldMeasurement& t,
                  const std::vector<ToldMeasurement>& told, const std::string& source) {
  auto near = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    return a.size() == b.size() && (a - b).cwiseAbs().maxCoeff() <= calib::kTellJointTolerance;
  };
  if (t.unplanned)
    throw kinematics::ModelError(source, t.line, "failed",
                                 "a failed pose is one the session asked for, not unplanned; "
                                 "nothing of this input was recorded");
  if (!live.PendingAt(t.m.q))
    throw kinematics::ModelError(source, t.line, "q",
                                 "not a pending pose (report a failure for a pose that ask "
                                 "printed, within 1e-9); nothing of this input was recorded");
  for (const ToldMeasurement& o : told)
    if (&o != &t && near(o.m.q, t.m.q))
      throw kinematics::ModelError(source, o.line, "q",
                                   "this pose is also reported failed on line " +
                                       std::to_string(t.line) +
                                       "; nothing of this input was recorded");
}

int Tell(const std::string& dir, const std::string& file, bool unplanned, bool quiet) {
  std::unique_ptr<LiveSession> live = LiveSession::Open(dir);
  std::string text;
  if (file.empty() || file == "-") {
    text.assign(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
  } else {
    std::ifstream f(file);
    if (!f) throw std::invalid_argument(file + ": cannot read");
    text.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  const std::string source = file.empty() || file == "-" ? "<stdin>" : file;
  const std::vector<ToldMeasurement> told =
      ParseTellInput(text, live->scenario(), live->nominal().num_joints(), source, unplanned);
  // Every line is checked against the session before the first is journaled: a bad line
  // refuses the whole input and changes nothing. An unplanned pose must lie inside the joint
  // limits, as every pose the session asks for does; a planned one is matched to its asked
  // pose (within 1e-9 per joint) instead.
  for (const ToldMeasurement& t : told)
    if (const std::string why = t.unplanned ? live->nominal().CheckLimits(t.m.q) : "";
        !why.empty())
      throw kinematics::ModelError(source, t.line, "q",
                                   "outside the joint limits (" + why +
                                       "); nothing of this input was recorded");
  std::vector<calib::Measurement> ms;
  std::vector<bool> flags;
  std::vector<int> lines;
  std::vector<const ToldMeasurement*> todo;  // in input order: measurements and failures
  int skipped = 0, failed = 0;
  for (const ToldMeasurement& t : told) {
    if (!t.failed.empty()) {
      if (AlreadyFailed(*live, t.m.q)) {
        ++skipped;
        continue;
      }
      CheckFailure(*live, t, told, source);
      todo.push_back(&t);
      ++failed;
      continue;
    }
    if (AlreadyRecorded(*live, t.m)) {
      ++skipped;
      continue;
    }
    ms.push_back(t.m);
    flags.push_back(t.unplanned);
    lines.push_back(t.line);
    todo.push_back(&t);
  }
  std::string why;
  const int bad = live->session().FirstRefused(ms, flags, &why);
  if (bad >= 0)
    throw kinematics::ModelError(source, lines[bad], "",
                                 why + "; nothing of this input was recorded");
  for (const ToldMeasurement* t : todo) {
    if (t->failed.empty()) {
      live->Tell(t->m, t->unplanned);
    } else {
      live->Fail(t->m.q, t->failed);
    }
  }
  const calib::ActiveSession& s = live->session();
  if (!quiet)
    std::cerr << "told " << ms.size() << " measurement(s)"
              << (failed ? " and " + std::to_string(failed) + " failed pose(s)" : "")
              << (skipped ? " (" + std::to_string(skipped) + " already recorded, skipped)" : "")
              << "; " << s.num_measurements() << " of " << live->scenario().calibrator.budget
              << ", " << s.pending().size() << " pending\n";
  if (s.done() && !todo.empty()) {
    live->WriteResults();
    if (!quiet) std::cerr << "session done: results in " << dir << "/results.json\n";
  }
  return kExitOk;
}

}  // namespace

CommandRunner RegisterSession(CLI::App* app) {
  struct Options {
    std::string scenario, out, dir, check;
    RunOverrides overrides;
    bool measured = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "session",
      "A calibration whose measurements come from outside (a live arm): start it, then "
      "twincal ask / twincal tell; status and report");
  cmd->require_subcommand(1);
  CLI::App* start =
      cmd->add_subcommand("start", "Create a session directory (journal.sqlite) from a scenario");
  start
      ->add_option("scenario", o->scenario,
                   "Scenario YAML file (source: external, or a "
                   "simulated one told by a stand-in robot)")
      ->required();
  start->add_option("--out", o->out, "Session directory to create")->required();
  start->add_option("--check", o->check,
                    "Measured check poses (measurement CSV) to score the learning curve on "
                    "(source: external)");
  start->add_option("--budget", o->overrides.budget, "Override the budget")
      ->check(IntegerIn(1, kMaxBudget));
  start->add_option("--seed", o->overrides.seed, "Override the master seed")
      ->check(IntegerIn(1, kMaxSeed));
  start->add_option("--strategy", o->overrides.strategy, "Override the strategy");
  CLI::App* status = cmd->add_subcommand("status", "Print the session's state as JSON");
  status->add_option("dir", o->dir, "Session directory")->required();
  status->add_flag("--measured", o->measured,
                   "Print the joint values of every journaled command instead (measured or "
                   "failed, in the order commanded), one JSON line {\"q\": [...]} each");
  CLI::App* report = cmd->add_subcommand(
      "report",
      "Write the results files of twincal run (results.json, curve.csv, model.yaml, "
      "...) for the measurements told so far");
  report->add_option("dir", o->dir, "Session directory")->required();
  return [o, start, status, report]() {
    if (start->parsed()) {
      std::unique_ptr<LiveSession> live =
          LiveSession::Start(o->scenario, o->out, o->overrides, o->check);
      std::cout << Status(*live).dump() << std::endl;
    } else if (status->parsed()) {
      if (!o->measured) {
        std::cout << Status(*LiveSession::Open(o->dir)).dump() << std::endl;
      } else {
        // The journal alone (read-only, checked): no replay needed.
        const JournalContents c =
            Journal::Inspect((std::filesystem::path(o->dir) / Journal::kFileName).string());
        // Every commanded pose, measured or failed, in the order the arm was moved.
        for (const Eigen::VectorXd& q : ReplayCommands({c.measurements, c.failed_poses}))
          std::cout << nlohmann::json{{"q", std::vector<double>(q.data(), q.data() + q.size())}}
                           .dump()
                    << "\n";
      }
    } else if (report->parsed()) {
      std::unique_ptr<LiveSession> live = LiveSession::Open(o->dir);
      live->WriteResults();
      std::cout << o->dir << "/results.json" << std::endl;
      std::string message;  // the page is a view of the results; its absence fails nothing
      if (!TryWriteHtmlReport(o->dir, &message)) std::cerr << "report.html: " << message << "\n";
    }
    return kExitOk;
  };
}

CommandRunner RegisterAsk(CLI::App* app) {
  struct Options {
    std::string dir;
    int count = 0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "ask",
      "Print the next poses to measure as JSON lines {round, slot, q} and record them as "
      "pending (asking again before telling prints the same poses)");
  cmd->add_option("dir", o->dir, "Session directory")->required();
  cmd->add_option("--count", o->count, "Poses in a new round (default: the scenario's batch size)")
      ->check(IntegerIn(1, kMaxBudget));
  return [o]() {
    std::unique_ptr<LiveSession> live = LiveSession::Open(o->dir);
    for (const calib::PendingPose& p : live->Ask(o->count)) std::cout << PoseLine(p).dump() << "\n";
    std::cout.flush();
    return kExitOk;
  };
}

CommandRunner RegisterTell(CLI::App* app) {
  struct Options {
    std::string dir, file;
    bool unplanned = false, quiet = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "tell",
      "Read measurements (JSON lines or measurement CSV) from FILE or standard input, check "
      "every line, journal each, then update the model; writes the results files when the "
      "budget is reached");
  cmd->add_option("dir", o->dir, "Session directory")->required();
  cmd->add_option("file", o->file, "Input file (default: standard input)");
  cmd->add_flag("--unplanned", o->unplanned,
                "Every measurement is at a pose the session did not ask for");
  cmd->add_flag("--quiet,-q", o->quiet, "No summary on standard error");
  return [o]() { return Tell(o->dir, o->file, o->unplanned, o->quiet); };
}

}  // namespace twincal::app
