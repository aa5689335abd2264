// SPDX-License-Identifier: MIT
#include "twincal/calib/active_session.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "twincal/calib/candidate_pool.h"
#include "twincal/calib/candidate_refinement.h"

namespace twincal::calib {
namespace {

// Adds the wall time of its scope to *sum (s).
class PhaseTimer {
 public:
  explicit PhaseTimer(double* sum) : sum_(sum), start_(std::chrono::steady_clock::now()) {}
  ~PhaseTimer() {
    *sum_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  PhaseTimer(const PhaseTimer&) = delete;
  PhaseTimer& operator=(const PhaseTimer&) = delete;

 private:
  double* sum_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

ActiveSession::ActiveSession(Calibrator& calibrator, Strategy& strategy, const SafetyCheck& is_safe,
                             TestSet test_set, ProgressCallback on_progress)
    : calibrator_(calibrator),
      strategy_(strategy),
      is_safe_(is_safe),
      test_set_(std::move(test_set)),
      on_progress_(std::move(on_progress)),
      start_(std::chrono::steady_clock::now()) {
  const CalibratorOptions& o = calibrator_.options_;
  if (o.residual.approximation != GpApproximation::kExact) {
    throw std::invalid_argument(
        std::string("Calibrator: residual.approximation ") + ToString(o.residual.approximation) +
        " is for offline fits (FitOffline, twincal calibrate --gp inducing); an active run "
        "needs the exact GP (the strategies rank candidates on its pool posterior)");
  }
  const PoolRefinementOptions& refine = o.pool.refine;
  if (refine.enabled && !strategy_.has_acquisition()) {
    throw std::invalid_argument(
        "Calibrator: pool refinement needs a strategy with an acquisition (gp-ucb, ei, "
        "batch-ucb, ivr), got " +
        strategy_.name());
  }
  const CandidatePool pool = MakeCandidatePool(calibrator_.nominal_, o.pool, is_safe_);
  result_.pool_size = static_cast<int>(pool.q.cols());
  result_.pool_rejected_unsafe = pool.rejected_unsafe;
  if (pool.q.cols() == 0) {
    throw std::runtime_error("Calibrator: no safe candidate pose in the pool (" +
                             std::to_string(pool.drawn) + " drawn, all unsafe)");
  }
  box_ = PoolBox(calibrator_.nominal_, o.pool.range_fraction);
  domain_side_ = (box_.col(1) - box_.col(0)).maxCoeff();
  halton_size_ = pool.q.cols();

  calibrator_.ResetParametric();
  calibrator_.residual_.emplace(calibrator_.parametric_, o.residual);
  PoolPosteriorOptions ppo;
  ppo.capacity = o.budget;
  ppo.num_threads = o.pool_threads;
  ppo.storage = o.pool_storage;
  if (refine.enabled) {
    // Room for the most refinement can add (every round after the first refines), up to
    // doubling the pool; past that V grows by half when needed. Untouched columns cost
    // virtual memory only.
    const long m = pool.q.cols();
    const long rounds = (o.budget + o.batch_size - 1) / o.batch_size;
    const long most = (rounds - 1) * refine.centers * static_cast<long>(refine.per_center);
    ppo.column_capacity = static_cast<int>(m + std::min(most, m));
  }
  // The pool the strategy sees: the Halton pool, then its refinements appended.
  posterior_ = std::make_unique<PoolPosterior>(pool.q, ppo);
  taken_.assign(pool.q.cols(), false);

  if (const int rows = ParametricRows())
    parametric_posterior_.Reset(calibrator_.estimate(), posterior_->candidates(), rows);

  Eigen::MatrixXd Q(calibrator_.nominal_.num_joints(),
                    static_cast<Eigen::Index>(test_set_.q.size()));
  for (size_t i = 0; i < test_set_.q.size(); ++i)
    Q.col(static_cast<Eigen::Index>(i)) = test_set_.q[i];
  score_cache_ = std::make_unique<PredictionCache>(std::move(Q));
  result_.initial = calibrator_.Score(test_set_, nullptr, score_cache_.get());
  result_.initial.seconds = Elapsed();
}

int ActiveSession::ParametricRows() const {
  const CalibratorOptions& o = calibrator_.options_;
  if (!o.select_on_full_posterior || o.model == ModelKind::kNonparametric ||
      !strategy_.has_acquisition())
    return 0;
  switch (o.residual.outputs) {
    case ResidualOutputs::kPosition:
      return 3;
    case ResidualOutputs::kPositionRotation:
      return 6;
    case ResidualOutputs::kPositionQuaternion:
      return 0;  // a quaternion residual has no rotation-vector Jacobian here
  }
  return 0;
}

ActiveSession::~ActiveSession() = default;

double ActiveSession::Elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

bool ActiveSession::done() const {
  return finished_ || !result_.stop_reason.empty() ||
         num_measurements() >= calibrator_.options_.budget;
}

const std::vector<PendingPose>& ActiveSession::Ask(int k) {
  if (round_open_ || done()) return pending_;
  const CalibratorOptions& o = calibrator_.options_;
  if (k <= 0) k = o.batch_size;
  ++t_;
  PhaseTimer timer(&result_.phase_seconds.select);
  const Eigen::MatrixXd& candidates = posterior_->candidates();
  SelectionContext ctx;
  ctx.model = &*calibrator_.residual_;
  ctx.posterior = calibrator_.residual_->size() > 0 ? posterior_.get() : nullptr;
  ctx.pool = &candidates;
  ctx.taken = &taken_;
  ctx.t = t_;
  ctx.domain_side = domain_side_;
  if (ParametricRows() > 0) {
    ctx.extra_variance = &parametric_posterior_.variance();
    ctx.parametric = &parametric_posterior_;
    ctx.parametric_only = o.model == ModelKind::kParametric;
    if (!result_.measurements.empty()) {
      const Measurement& last = result_.measurements.back();
      ctx.noise_variance = Eigen::VectorXd::Constant(ParametricRows(), last.sigma_rotation);
      ctx.noise_variance.head(3).setConstant(last.sigma_position);
      ctx.noise_variance = ctx.noise_variance.cwiseAbs2();
    }
  }
  const PoolRefinementOptions& refine = o.pool.refine;
  if (refine.enabled && ctx.posterior != nullptr) {
    // Deterministic in (pool seed, t) and the model: a replayed session refines identically.
    if (const std::optional<Eigen::VectorXd> score = strategy_.Acquisition(ctx)) {
      const RefinedCandidates add =
          RefineCandidates(candidates, *score, taken_, box_, refine, o.pool.seed, t_, is_safe_);
      result_.refined_drawn += add.drawn;
      result_.refined_added += static_cast<int>(add.q.cols());
      result_.refined_rejected_out_of_limits += add.rejected_out_of_box;
      result_.refined_rejected_unsafe += add.rejected_unsafe;
      posterior_->AddCandidates(add.q, *calibrator_.residual_->gp());
      if (ParametricRows() > 0) parametric_posterior_.AddCandidates(add.q);
      taken_.resize(candidates.cols(), false);
    }
  }
  k = std::min(k, o.budget - num_measurements());
  const std::vector<int> picks = strategy_.Select(ctx, k);
  if (picks.empty()) {
    result_.stop_reason = "candidate pool exhausted";
    return pending_;
  }
  for (size_t s = 0; s < picks.size(); ++s) {
    const int i = picks[s];
    if (i < 0 || i >= candidates.cols() || taken_[i]) {
      throw std::logic_error("strategy " + strategy_.name() + " picked an invalid candidate");
    }
    taken_[i] = true;
    result_.refined_selected += i >= halton_size_;
    result_.commanded_out_of_limits += !calibrator_.nominal_.CheckLimits(candidates.col(i)).empty();
    result_.commanded_unsafe += !is_safe_(candidates.col(i));
    pending_.push_back({t_, static_cast<int>(s), i, candidates.col(i)});
  }
  round_open_ = true;
  return pending_;
}

namespace {

// The pending pose whose q matches (within kTellJointTolerance per joint), or end.
std::vector<PendingPose>::const_iterator FindPending(const std::vector<PendingPose>& pending,
                                                     const Eigen::VectorXd& q) {
  return std::find_if(pending.begin(), pending.end(), [&](const PendingPose& p) {
    return p.q.size() == q.size() && (p.q - q).cwiseAbs().maxCoeff() <= kTellJointTolerance;
  });
}

// Why a measurement would be refused with `pending` open and `count` measurements taken.
std::string RefusalReason(const Measurement& m, bool unplanned, int num_joints, int budget,
                          int count, const std::vector<PendingPose>& pending) {
  if (m.q.size() != num_joints)
    return "expected " + std::to_string(num_joints) + " joint values, got " +
           std::to_string(m.q.size());
  if (!m.q.allFinite()) return "joint values must be finite";
  if (!m.X_meas_tool.matrix().allFinite()) return "the pose must be finite";
  if (count >= budget)
    return "the budget of " + std::to_string(budget) + " measurements is reached";
  if (!unplanned && FindPending(pending, m.q) == pending.end())
    return pending.empty() ? "no pose is pending (ask first, or mark the measurement unplanned)"
                           : "q is not a pending pose (send the asked joint values, within 1e-9, "
                             "or mark the measurement unplanned)";
  return "";
}

}  // namespace

std::string ActiveSession::CheckTell(const Measurement& m, bool unplanned) const {
  if (finished_) return "the session has finished";
  if (!result_.stop_reason.empty()) return "the session has stopped: " + result_.stop_reason;
  return RefusalReason(m, unplanned, calibrator_.nominal_.num_joints(), calibrator_.options_.budget,
                       num_measurements(), pending_);
}

int ActiveSession::FirstRefused(const std::vector<Measurement>& ms,
                                const std::vector<bool>& unplanned, std::string* why) const {
  std::vector<PendingPose> pending = pending_;
  int count = num_measurements();
  for (size_t i = 0; i < ms.size(); ++i) {
    const bool u = i < unplanned.size() && unplanned[i];
    std::string reason = finished_ || !result_.stop_reason.empty()
                             ? "the session has stopped"
                             : RefusalReason(ms[i], u, calibrator_.nominal_.num_joints(),
                                             calibrator_.options_.budget, count, pending);
    if (!reason.empty()) {
      if (why) *why = std::move(reason);
      return static_cast<int>(i);
    }
    if (!u) pending.erase(FindPending(pending, ms[i].q));
    ++count;
  }
  return -1;
}

PendingPose ActiveSession::Tell(const Measurement& m, bool unplanned) {
  if (const std::string why = CheckTell(m, unplanned); !why.empty())
    throw std::invalid_argument(why);
  PendingPose answered;
  answered.slot = -1;
  answered.round = t_;
  answered.q = m.q;
  if (!unplanned) {
    const auto it = FindPending(pending_, m.q);
    answered = *it;
    pending_.erase(it);
  }
  const CalibratorOptions& o = calibrator_.options_;
  ++told_in_round_;
  result_.failed_poses.consecutive = 0;
  result_.measurements.push_back(m);
  calibrator_.residual_->Add(m);
  const int n = num_measurements();
  {
    PhaseTimer timer(&result_.phase_seconds.parametric);
    if (o.model != ModelKind::kNonparametric && o.parametric_every > 0 &&
        (n <= o.parametric_every || n % o.parametric_every == 0)) {
      calibrator_.RefreshParametric(result_.measurements, &result_.parametric_steps);
      if (const int rows = ParametricRows())
        parametric_posterior_.Reset(calibrator_.estimate(), posterior_->candidates(), rows);
    } else if (ParametricRows() > 0) {
      parametric_posterior_.Observe(m);
    }
  }
  if (o.refit_every > 0 && n % o.refit_every == 0 && n <= o.refit_until) {
    PhaseTimer timer(&result_.phase_seconds.refit);
    const RefitReport refit = calibrator_.residual_->RefitHyperparameters();
    ++(refit.skipped ? result_.refits_skipped : result_.refits_run);
  }
  // A round closes with its last pose; an unplanned measurement outside a round is one.
  if (pending_.empty()) CloseRound();
  return answered;
}

void ActiveSession::Skip(const Eigen::VectorXd& q, const std::string& why) {
  const auto it = FindPending(pending_, q);
  if (it == pending_.end()) throw std::invalid_argument("Skip: q is not a pending pose");
  pending_.erase(it);
  RunResult::FailedPoses& f = result_.failed_poses;
  ++f.failed;
  ++f.consecutive;
  f.last_failure = why;
  if (!pending_.empty()) return;
  if (told_in_round_ > 0) {
    CloseRound();
  } else {
    round_open_ = false;  // nothing new to learn from: no update, no score
  }
}

void ActiveSession::CloseRound() {
  round_open_ = false;
  told_in_round_ = 0;
  const CalibratorOptions& o = calibrator_.options_;
  {
    PhaseTimer timer(&result_.phase_seconds.pool_update);
    posterior_->Update(*calibrator_.residual_->gp());
  }
  const int n = num_measurements();
  const bool last = n >= o.budget;
  if (last || o.metrics_every <= 1 || n % o.metrics_every == 0) {
    Metrics metrics;
    {
      PhaseTimer timer(&result_.phase_seconds.score);
      metrics = calibrator_.Score(test_set_, nullptr, score_cache_.get());
    }
    metrics.seconds = Elapsed();
    result_.curve.push_back(metrics);
    if (on_progress_) on_progress_(metrics);
    if (o.stop_position_rms > 0 && metrics.position_rms < o.stop_position_rms)
      result_.stop_reason = "hold-out position RMS below the stop threshold";
  }
}

RunResult ActiveSession::Finish() {
  if (finished_) throw std::logic_error("ActiveSession::Finish called twice");
  finished_ = true;
  if (calibrator_.options_.model != ModelKind::kNonparametric) {
    // A last identification on every measurement; the final entry of the curve is rescored.
    {
      PhaseTimer timer(&result_.phase_seconds.parametric);
      calibrator_.RefreshParametric(result_.measurements, &result_.parametric_steps);
    }
    if (!result_.curve.empty()) {
      PhaseTimer timer(&result_.phase_seconds.score);
      result_.curve.back() = calibrator_.Score(test_set_, nullptr, score_cache_.get());
      result_.curve.back().seconds = Elapsed();
    }
  }
  if (result_.stop_reason.empty())
    result_.stop_reason = num_measurements() >= calibrator_.options_.budget
                              ? "budget reached"
                              : "finished after " + std::to_string(num_measurements()) + " of " +
                                    std::to_string(calibrator_.options_.budget) + " measurements";
  result_.pool_posterior_bytes = posterior_->storage_bytes();
  calibrator_.residual_->Finalize();  // the batch state that SaveCorrectedModel writes
  calibrator_.Score(test_set_, &result_.final_errors, score_cache_.get());
  return std::move(result_);
}

}  // namespace twincal::calib
