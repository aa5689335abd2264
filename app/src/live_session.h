// SPDX-License-Identifier: MIT
// A live calibration session in a directory (twincal session/ask/tell): the scenario, its
// journal (journal.h + session_journal.h) and the calib::ActiveSession rebuilt from it.
//
// Every call opens the session by replaying its journal: the asked rounds and the told
// measurements, in their order, through a fresh ActiveSession, which is deterministic, so
// the rebuilt session is the one that was left (checked: every replayed ask must choose the
// journaled poses). Nothing is kept outside the journal, so a call killed at any moment
// leaves a session that the next call continues.
//
// Safety and the test set: the scenario's simulator (the Bullet twin or the kinematic model)
// checks every candidate; a simulated scenario scores the hold-out set against the
// simulator's truth exactly as `twincal run` does, a `source: external` one against the
// measured check poses given at the start (DIR/check.csv), if any.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "journal.h"
#include "run_options.h"
#include "scenario.h"
#include "session_journal.h"
#include "sim_source.h"
#include "test_set.h"
#include "twincal/calib/active_session.h"
#include "twincal/calib/calibrator.h"

namespace twincal::app {

class LiveSession {
 public:
  /// Creates DIR (a new session; refuses an existing journal) and returns it opened.
  /// `check_csv` (may be empty): measured check poses, docs/calibration.md's CSV format.
  static std::unique_ptr<LiveSession> Start(const std::string& scenario_path,
                                            const std::string& dir, const RunOverrides& o,
                                            const std::string& check_csv);
  /// Opens the session in DIR by replaying its journal. Throws JournalError (bad input)
  /// when DIR holds no session or its journal does not replay.
  static std::unique_ptr<LiveSession> Open(const std::string& dir);
  ~LiveSession();

  /// Asks for the next poses (ActiveSession::Ask) and journals a new round before returning.
  std::vector<calib::PendingPose> Ask(int count);
  /// Journals m, then tells the session. Validate first (session().FirstRefused).
  void Tell(const calib::Measurement& m, bool unplanned);
  /// The pending pose at q could not be measured: journaled (failed_poses), then skipped
  /// (calib::ActiveSession::Skip), so that the next ask picks another pose. Throws
  /// std::invalid_argument, journaling nothing, when q is not a pending pose.
  void Fail(const Eigen::VectorXd& q, const std::string& why);
  /// Ends the session and writes the results files of `twincal run` into DIR.
  void WriteResults();

  const calib::ActiveSession& session() const { return *session_; }
  const Scenario& scenario() const { return scenario_; }
  const kinematics::RobotModel& nominal() const { return *nominal_; }
  const std::vector<calib::Measurement>& measurements() const { return session_->result().measurements; }
  /// The pending pose within calib::kTellJointTolerance of q per joint, or null.
  const calib::PendingPose* PendingAt(const Eigen::VectorXd& q) const;
  /// The journaled failed poses, in order.
  const std::vector<calib::FailedPose>& failures() const { return failures_; }
  const std::string& dir() const { return dir_; }
  int replayed() const { return replayed_; }

 private:
  LiveSession() = default;
  void Build(const std::string& dir, Scenario s, bool create, const std::string& check_csv);

  std::string dir_;
  Scenario scenario_;
  std::unique_ptr<kinematics::RobotModel> nominal_;
  std::unique_ptr<SimulatedSource> source_;
  HoldOutSet holdout_;
  std::unique_ptr<calib::Calibrator> calibrator_;
  std::unique_ptr<calib::Strategy> strategy_;
  std::optional<Journal> journal_;
  std::unique_ptr<SessionJournal> session_journal_;
  std::unique_ptr<calib::ActiveSession> session_;
  std::vector<calib::FailedPose> failures_;
  int replayed_ = 0;
  double setup_seconds_ = 0;
};

}  // namespace twincal::app
