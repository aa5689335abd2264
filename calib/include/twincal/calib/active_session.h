// SPDX-License-Identifier: MIT
// The calibration loop turned inside out (ask/tell): the session chooses the poses, something
// else moves the arm and measures, and the session learns from what it is told.
//
//   Ask(k)   opens a round when none is open: [pool refinement], the strategy picks up to k
//            safe candidates (k <= 0: the batch size) -> pending poses. While a round is
//            open, Ask returns its pending poses again (an asker that died can ask again).
//   Tell(m)  takes a measurement at a pending pose (or, `unplanned`, at any pose): the
//            model is updated as Calibrator::Run updates it (parametric refresh and
//            hyperparameter refit periods). When the round's last pose is told, the pool
//            posterior is updated and the hold-out test set scored (the learning curve).
//   Skip(q)  a pending pose that could not be measured (the twin did not settle): dropped
//            from the round and counted; the strategy picks another candidate next round.
//   Finish() the last parametric identification and the batch state that
//            SaveCorrectedModel writes; the session ends.
//
// Calibrator::Run is this loop with a MeasurementSource answering each Ask, so a session
// told the same measurements in the same order gives the same model, bit for bit.
// Units: q in rad (m for prismatic joints); poses in the measurement frame, m.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "twincal/calib/calibrator.h"
#include "twincal/calib/parametric_posterior.h"
#include "twincal/calib/pool_posterior.h"
#include "twincal/calib/prediction_cache.h"
#include "twincal/calib/strategy.h"

namespace twincal::calib {

/// A pose the session asked for and has not been told yet.
struct PendingPose {
  int round = 0;      ///< the round (1-based) that asked for it
  int slot = 0;       ///< its position in the round (0-based)
  int candidate = 0;  ///< index into the candidate pool
  Eigen::VectorXd q;  ///< joint values (rad or m)
};

/// The largest difference (per joint, rad or m) between a told q and a pending pose's q for
/// the measurement to count as that pose's.
constexpr double kTellJointTolerance = 1e-9;

class ActiveSession {
 public:
  /// True if the arm may move to q (no self or environment collision).
  using SafetyCheck = std::function<bool(const Eigen::VectorXd& q)>;

  /// Starts a session on `calibrator` (its model is reset to the nominal) with `strategy`;
  /// both must outlive the session. Builds the safe candidate pool and scores the nominal
  /// model on `test_set` (which may be empty; copied). Throws std::invalid_argument for pool
  /// refinement with a strategy that has no acquisition, std::runtime_error when no pool
  /// candidate is safe.
  ActiveSession(Calibrator& calibrator, Strategy& strategy, const SafetyCheck& is_safe,
                TestSet test_set, ProgressCallback on_progress = {});
  ~ActiveSession();
  ActiveSession(const ActiveSession&) = delete;
  ActiveSession& operator=(const ActiveSession&) = delete;

  /// The poses to measure next (see the file comment); empty when done().
  const std::vector<PendingPose>& Ask(int k = 0);

  /// Why `m` would be refused by Tell ("" if it would be taken): q of the wrong size or not
  /// finite, the budget reached, or, unless `unplanned`, q not a pending pose.
  std::string CheckTell(const Measurement& m, bool unplanned) const;
  /// The first of `ms` (told in this order, ms[i] unplanned when unplanned[i]) that Tell
  /// would refuse, or -1; *why receives the reason. Changes nothing.
  int FirstRefused(const std::vector<Measurement>& ms, const std::vector<bool>& unplanned,
                   std::string* why) const;
  /// Takes `m` (see the file comment). Throws std::invalid_argument with CheckTell's reason.
  /// Returns the pending pose it answered (slot -1 for an unplanned one).
  PendingPose Tell(const Measurement& m, bool unplanned = false);

  /// Records that the pending pose at `q` could not be measured (`why`: the source's message)
  /// and drops it from the round; its candidate stays taken, so the next Ask picks another.
  /// Counted in result().failed_poses. A round whose last pending pose fails closes as if
  /// told; a round where nothing was told closes with no model update and no score. Throws
  /// std::invalid_argument when q is not a pending pose.
  void Skip(const Eigen::VectorXd& q, const std::string& why);

  /// True when the budget is reached, the stop threshold met or the pool exhausted.
  bool done() const;
  int num_measurements() const { return static_cast<int>(result_.measurements.size()); }
  int round() const { return t_; }
  const std::vector<PendingPose>& pending() const { return pending_; }
  /// The run so far (curve, measurements); stop_reason empty while not done.
  const RunResult& result() const { return result_; }

  /// Ends the session: the final identification and model state; returns the run.
  RunResult Finish();

 private:
  void CloseRound();
  double Elapsed() const;
  /// Rows of the parametric posterior (3 or 6), or 0 when selection uses the GP's alone.
  int ParametricRows() const;

  Calibrator& calibrator_;
  Strategy& strategy_;
  SafetyCheck is_safe_;
  TestSet test_set_;
  ProgressCallback on_progress_;
  std::chrono::steady_clock::time_point start_;
  Eigen::MatrixXd box_;
  double domain_side_ = 1.0;
  long halton_size_ = 0;
  std::unique_ptr<PoolPosterior> posterior_;
  std::unique_ptr<PredictionCache> score_cache_;  // the test set's cross-kernels, base poses
  ParametricPosterior parametric_posterior_;  // when ParametricRows() > 0
  std::vector<bool> taken_;
  std::vector<PendingPose> pending_;
  int t_ = 0;
  bool round_open_ = false;
  int told_in_round_ = 0;  // measurements told since the round opened
  bool finished_ = false;
  RunResult result_;
};

}  // namespace twincal::calib
