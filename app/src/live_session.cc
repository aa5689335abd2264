// SPDX-License-Identifier: MIT
#include "live_session.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "commands.h"
#include "results.h"
#include "run_memory.h"
#include "twincal/calib/measurement_csv.h"
#include "twincal/calib/strategy.h"
#include "twincal/kinematics/error.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;
constexpr const char* kCheckFile = "check.csv";

std::string ReadFile(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::invalid_argument(path + ": cannot read");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The measured check poses as a test set (scored against what the sensor reported).
HoldOutSet CheckSet(const std::string& path, int num_joints) {
  HoldOutSet h;
  for (const calib::Measurement& m : calib::LoadMeasurementsCsv(path, num_joints)) {
    h.set.q.push_back(m.q);
    h.set.X_meas_tool_true.push_back(m.X_meas_tool);
  }
  h.line_begin = static_cast<int>(h.set.q.size());
  return h;
}

// A --check set is read like a measurement CSV and must have at least one row, each inside
// the robot's joint limits (as every pose asked or told is); the error names the line.
void CheckCheckSet(const std::string& path, const kinematics::RobotModel& robot) {
  const std::vector<calib::Measurement> ms = calib::LoadMeasurementsCsv(path, robot.num_joints());
  if (ms.empty())
    throw kinematics::ModelError(path, 0, "", "no measurement rows (--check needs a pose)");
  std::ifstream in(path, std::ios::binary);
  std::string line;
  int number = 0;
  size_t k = 0;
  bool header = true;
  while (std::getline(in, line) && k < ms.size()) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    if (const std::string why = robot.CheckLimits(ms[k++].q); !why.empty())
      throw kinematics::ModelError(path, number, "q", "outside the joint limits (" + why + ")");
  }
}

}  // namespace

LiveSession::~LiveSession() = default;

std::unique_ptr<LiveSession> LiveSession::Start(const std::string& scenario_path,
                                                const std::string& dir, const RunOverrides& o,
                                                const std::string& check_csv) {
  Scenario s = LoadScenario(scenario_path);
  ApplyOverrides(o, &s);
  std::unique_ptr<LiveSession> live(new LiveSession);
  live->Build(dir, std::move(s), /*create=*/true, check_csv);
  return live;
}

std::unique_ptr<LiveSession> LiveSession::Open(const std::string& dir) {
  const std::string path = (fs::path(dir) / Journal::kFileName).string();
  if (!fs::exists(path))
    throw JournalError(dir + ": no session here (start one with twincal session start)");
  const JournalContents c = Journal::Inspect(path);
  RunOverrides o;
  OverridesFromJournal(c, &o);
  Scenario s = ScenarioFromJournal(c, path);
  ApplyOverrides(o, &s);
  std::unique_ptr<LiveSession> live(new LiveSession);
  live->Build(dir, std::move(s), /*create=*/false, "");
  return live;
}

void LiveSession::Build(const std::string& dir, Scenario s, bool create,
                        const std::string& check_csv) {
  const auto t0 = std::chrono::steady_clock::now();
  dir_ = dir;
  scenario_ = std::move(s);
  const JournalIdentity identity = IdentityOf(scenario_);
  const std::string journal_path = (fs::path(dir_) / Journal::kFileName).string();
  nominal_ = std::make_unique<kinematics::RobotModel>(
      kinematics::LoadRobot(scenario_.robot_file, scenario_.load));
  // As twincal run: a session that cannot fit in memory is refused before anything is written.
  CheckRunFitsInMemory(scenario_, nominal_->num_joints());
  const fs::path check_path = fs::path(dir_) / kCheckFile;
  if (create) {
    if (fs::exists(journal_path))
      throw JournalError(journal_path +
                         ": a session already exists here; continue it with "
                         "twincal ask/tell, or choose another --out");
    if (!check_csv.empty() && !scenario_.external)
      throw std::invalid_argument(
          "--check: the scenario is simulated (its test set is scored against the "
          "simulator's truth); --check is for source: external");
    // Validated before anything is written; copied before the journal exists, so that a
    // session (a journal) always has its check set.
    if (!check_csv.empty()) CheckCheckSet(check_csv, *nominal_);
    CreateOutputDirectory("--out", dir_);
    if (!check_csv.empty()) {
      std::ofstream(check_path) << ReadFile(check_csv);
    } else {
      fs::remove(check_path);
    }
    std::ofstream(fs::path(dir_) / "scenario.yaml") << scenario_.text;
  }
  source_ = MakeSource(scenario_, *nominal_);
  if (scenario_.external) {
    if (fs::exists(check_path)) holdout_ = CheckSet(check_path.string(), nominal_->num_joints());
  } else {
    holdout_ = BuildHoldOutSet(scenario_, *nominal_, *source_);
  }
  std::vector<calib::Measurement> recorded;
  if (create) {
    // Built aside and renamed into place once complete (closing it checkpoints the WAL into
    // the file): a start killed half-way leaves no journal, and can simply be repeated.
    const std::string aside = journal_path + ".creating";
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(aside + suffix);
    {
      Journal j = Journal::Create(aside, identity, scenario_.name, scenario_.text, scenario_.path);
      SessionJournal tables(&j);
    }
    fs::rename(aside, journal_path);
  }
  journal_.emplace(Journal::Resume(journal_path, identity, &recorded, &failures_));
  session_journal_ = std::make_unique<SessionJournal>(&*journal_);
  std::vector<AskedRound> rounds;
  std::vector<TellRow> tells;
  session_journal_->Load(&rounds, &tells);

  calibrator_ = std::make_unique<calib::Calibrator>(*nominal_, scenario_.calibrator);
  strategy_ = calib::MakeStrategy(scenario_.strategy);
  SimulatedSource* src = source_.get();
  session_ = std::make_unique<calib::ActiveSession>(
      *calibrator_, *strategy_, [src](const Eigen::VectorXd& q) { return src->IsSafe(q, nullptr); },
      holdout_.set);

  // Replay: each journaled round is asked again when its turn comes (after `after`
  // measurements) and must choose the same poses; each measurement is told as it was.
  size_t next_round = 0;
  auto replay_asks = [&](int told) {
    while (next_round < rounds.size() && rounds[next_round].after == told &&
           session_->pending().empty()) {
      const AskedRound& r = rounds[next_round++];
      const std::vector<calib::PendingPose>& got = session_->Ask(r.requested);
      bool same = got.size() == r.poses.size();
      for (size_t i = 0; same && i < got.size(); ++i)
        same = got[i].round == r.round && got[i].q.isApprox(r.poses[i].q, 0.0);
      if (!same)
        throw JournalError(journal_path + ": replaying asked round " + std::to_string(r.round) +
                           " chose other poses than were asked (the scenario, its robot file "
                           "or twincal changed since); the journal is left untouched");
    }
  };
  // The failures with `after` == told came between those asks and measurement `told`: each
  // drops a pending pose, which may let the next journaled round be asked.
  size_t next_failure = 0;
  auto replay_asks_and_failures = [&](int told) {
    for (;;) {
      replay_asks(told);
      if (next_failure >= failures_.size() || failures_[next_failure].after != told) return;
      const calib::FailedPose& f = failures_[next_failure];
      if (!PendingAt(f.q))
        throw JournalError(journal_path + ": replaying failed pose " +
                           std::to_string(next_failure) +
                           ": not a pose the session had asked for; the journal is left "
                           "untouched");
      session_->Skip(f.q, f.message);
      ++next_failure;
    }
  };
  for (size_t i = 0; i < recorded.size(); ++i) {
    replay_asks_and_failures(static_cast<int>(i));
    const std::string why = session_->CheckTell(recorded[i], tells[i].slot < 0);
    if (!why.empty())
      throw JournalError(journal_path + ": replaying measurement " + std::to_string(i) + ": " +
                         why + "; the journal is left untouched");
    session_->Tell(recorded[i], tells[i].slot < 0);
  }
  replay_asks_and_failures(static_cast<int>(recorded.size()));
  if (next_failure != failures_.size())
    throw JournalError(journal_path + ": failed pose " + std::to_string(next_failure) +
                       " does not fit the measurements; the journal is left untouched");
  if (next_round != rounds.size())
    throw JournalError(journal_path + ": asked round " + std::to_string(rounds[next_round].round) +
                       " does not fit the measurements; the journal is left untouched");
  replayed_ = static_cast<int>(recorded.size());
  setup_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<calib::PendingPose> LiveSession::Ask(int count) {
  if (!session_->pending().empty() || session_->done()) return session_->pending();
  const int before = session_->num_measurements();
  std::vector<calib::PendingPose> got = session_->Ask(count);
  if (!got.empty()) {
    AskedRound r;
    r.round = got.front().round;
    r.after = before;
    r.requested = count;
    r.poses = got;
    session_journal_->RecordAsk(r);  // durable before anyone sees the poses
  }
  return got;
}

void LiveSession::Tell(const calib::Measurement& m, bool unplanned) {
  const std::string why = session_->CheckTell(m, unplanned);
  if (!why.empty()) throw std::invalid_argument(why);
  const int index = session_->num_measurements();
  TellRow row;
  row.slot = -1;
  row.round = session_->round();
  if (!unplanned) {
    for (const calib::PendingPose& p : session_->pending())
      if ((p.q - m.q).cwiseAbs().maxCoeff() <= calib::kTellJointTolerance) {
        row.round = p.round;
        row.slot = p.slot;
        break;
      }
  }
  session_journal_->RecordTell(index, m, row);  // journaled before the model sees it
  session_->Tell(m, unplanned);
}

const calib::PendingPose* LiveSession::PendingAt(const Eigen::VectorXd& q) const {
  for (const calib::PendingPose& p : session_->pending())
    if (p.q.size() == q.size() && (p.q - q).cwiseAbs().maxCoeff() <= calib::kTellJointTolerance)
      return &p;
  return nullptr;
}

void LiveSession::Fail(const Eigen::VectorXd& q, const std::string& why) {
  if (!PendingAt(q)) throw std::invalid_argument("not a pending pose");
  calib::FailedPose f;
  f.after = session_->num_measurements();
  f.q = PendingAt(q)->q;  // the asked pose itself, which the replay finds
  f.message = why;
  journal_->AppendFailure(f);  // durable before the session drops the pose
  failures_.push_back(f);
  session_->Skip(f.q, why);
}

void LiveSession::WriteResults() {
  const auto t0 = std::chrono::steady_clock::now();
  const calib::RunResult result = session_->Finish();
  RunRecord record;
  record.scenario = &scenario_;
  record.holdout = &holdout_;
  record.result = &result;
  record.calibrator = calibrator_.get();
  record.nominal = nominal_.get();
  record.source_description =
      (scenario_.external ? "external (twincal tell); safety: " : "told (twincal tell); ") +
      source_->Describe();
  record.journal_hash = IdentityOf(scenario_).Key();
  record.replayed = replayed_;
  record.setup_seconds = setup_seconds_;
  record.run_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  record.total_seconds = record.setup_seconds + record.run_seconds;
  app::WriteResults(dir_, record);
}

}  // namespace twincal::app
