// SPDX-License-Identifier: MIT
// The calibration loop (the paper's Algorithm 1 and its baselines) with hold-out metrics.
//
// for t = 1..budget:  [pool refinement around the best candidates, options.pool.refine]
//                     strategy picks q_t from the safe pool -> source.Measure(q_t)
//                     -> on_measurement callback (the app journals it) -> model update
//                     -> metrics on the hold-out test set (scored against its truth)
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "twincal/calib/candidate_pool.h"
#include "twincal/calib/measurement_source.h"
#include "twincal/calib/parametric_refresh.h"
#include "twincal/calib/pool_posterior.h"
#include "twincal/calib/residual_model.h"
#include "twincal/calib/strategy.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

enum class ModelKind { kNonparametric, kHybrid, kParametric };
const char* ToString(ModelKind kind);

/// Hold-out test set: configurations and their noise-free poses in the measurement frame.
struct TestSet {
  std::vector<Eigen::VectorXd> q;
  std::vector<Eigen::Isometry3d> X_meas_tool_true;
};

/// Errors of a model on the test set. Position in m, orientation in rad.
struct Metrics {
  int num_measurements = 0;
  double position_rms = 0, position_median = 0, position_max = 0;
  double rotation_rms = 0, rotation_median = 0, rotation_max = 0;
  /// The paper's ||F~ - F||: mean over the test set of the norm of the 7-vector difference
  /// [p (m); quaternion w x y z] between the truth and the prediction.
  double paper_norm = 0;
  double seconds = 0;  ///< wall time since the run started
};

/// Per-test-point errors of the final model (position error vector in m and its norm).
struct TestErrors {
  std::vector<Eigen::Vector3d> position_error;  ///< truth - prediction, measurement frame
  std::vector<double> rotation_error;           ///< rad
};

/// How many poses in a row may fail to be measured before Calibrator::Run gives up: as many
/// as the budget (a source that fails that often is misconfigured, e.g. a twin step cap too
/// small for the arm).
inline int MaxConsecutiveFailures(int budget) { return budget; }

/// Default CalibratorOptions::max_gp_rows (`twincal calibrate --max-gp-rows`): the exact GP
/// of a 5000-row position-only hybrid fit takes about half a minute and 3 x 200 MB; past it
/// FitOffline asks for the inducing approximation (or a raised cap) instead of growing as N^3.
inline constexpr int kDefaultMaxGpRows = 5000;

struct CalibratorOptions {
  ModelKind model = ModelKind::kNonparametric;
  ResidualModelOptions residual;
  ParametricStepOptions parametric;  ///< the parametric step of hybrid and parametric models
  CandidatePoolOptions pool;
  int budget = 30;        ///< measurements
  int batch_size = 1;     ///< poses chosen per round (batch-ucb)
  int refit_every = 5;    ///< hyperparameter refit period (measurements); 0: never
  int refit_until = 200;  ///< no periodic refits past this many measurements
  /// Hybrid and parametric models: gp-ucb and ei rank candidates on the whole model's
  /// predictive variance, the GP's plus the parametric part's (parametric_posterior.h); false:
  /// the GP's alone (the paper's form).
  bool select_on_full_posterior = true;
  /// Hybrid/parametric refresh period (measurements): after each of the first
  /// parametric_every measurements (the MAP step needs no minimum count), then every
  /// parametric_every.
  int parametric_every = 10;
  double stop_position_rms = 0;  ///< stop when the hold-out position RMS (m) is below; 0: off
  int metrics_every = 1;         ///< hold-out scoring period (the last one always scored)
  /// Most measurements FitOffline gives an exact GP (hybrid, nonparametric): its factors take
  /// 8 N^2 bytes per output group (N = 10000: 0.8 GB each, 3 to 7 groups) and O(N^3) time.
  /// The parametric model builds no GP and has no cap; with residual.approximation inducing
  /// the rows are not capped, but inducing_points and fit_max_rows must be at most this.
  /// 0: no cap.
  int max_gp_rows = kDefaultMaxGpRows;
  /// Threads sharing the candidates of each pool-posterior update and rebuild (>= 1).
  /// Results are reproducible for a given seed and thread count.
  int pool_threads = 2;
  /// Element type of the pool posterior's V matrices (pool_posterior.h): float64 (default)
  /// or float32, which halves their memory (6 x 600 x 20000 doubles are 576 MB) and the
  /// memory traffic of each O(N M) update; selection then ranks on variances with a relative
  /// error of about 1e-7 and may pick another candidate in a near tie.
  PoolStorage pool_storage = PoolStorage::kFloat64;

  /// budget and batch_size >= 1, periods >= 0 (metrics_every >= 1), stop_position_rms >= 0,
  /// max_gp_rows >= 0, pool_threads >= 1, the inducing sizes within max_gp_rows, and the
  /// residual, parametric and pool options valid; else false with *why. Checked by the
  /// Calibrator's constructor.
  bool IsValid(std::string* why) const;
};

struct RunResult {
  std::vector<Metrics> curve;  ///< one entry per scored iteration
  std::vector<Measurement> measurements;
  Metrics initial;  ///< the uncalibrated (nominal) model on the test set
  TestErrors final_errors;
  std::string stop_reason;
  int pool_size = 0, pool_rejected_unsafe = 0;  ///< the initial Halton pool
  /// Bytes allocated for the pool posterior's V matrices at the end of the run (groups x rows
  /// x column capacity x 8 or 4; CalibratorOptions::pool_storage).
  std::size_t pool_posterior_bytes = 0;
  /// Pool refinement (options.pool.refine): perturbations drawn, appended to the pool, and
  /// dropped for leaving the pool box (the joint limits) or for being unsafe; measurements
  /// taken at refined candidates.
  int refined_drawn = 0, refined_added = 0;
  int refined_rejected_out_of_limits = 0, refined_rejected_unsafe = 0;
  int refined_selected = 0;
  /// Commanded poses (every measurement, replayed ones included) outside the nominal joint
  /// limits or unsafe for the source (MeasurementSource::IsSafe), checked as they are
  /// commanded; 0 by construction of the pool, counted as a guard.
  int commanded_out_of_limits = 0, commanded_unsafe = 0;
  /// Where the loop's wall time went (s): strategy selection and pool refinement, parametric
  /// identification and its posterior, hyperparameter refits (their factorisations included),
  /// pool-posterior updates and rebuilds, hold-out scoring. Measuring (the source) is the rest.
  struct PhaseSeconds {
    double select = 0, parametric = 0, refit = 0, pool_update = 0, score = 0;
  } phase_seconds;
  /// Scheduled hyperparameter refits: run, and skipped by the refit gate because the marginal
  /// likelihood had not moved enough (ResidualModelOptions::refit_gate).
  int refits_run = 0, refits_skipped = 0;
  /// Parametric identifications (hybrid, parametric): run, skipped for too few measurements,
  /// and failed (every solve failed: the previous estimate was kept and the run went on),
  /// with the last failure's "termination: message".
  struct ParametricSteps {
    int run = 0, skipped = 0, failed = 0;
    std::string last_failure;
  } parametric_steps;
  /// Poses the source could not measure (MeasurementSource::Measure threw MeasurementFailed:
  /// the twin did not settle): recorded, skipped (their candidate stays taken, so the strategy
  /// picks another), with the last failure's message. Replayed failures of a resumed run
  /// included. `consecutive`: failures since the last measurement.
  struct FailedPoses {
    int failed = 0, consecutive = 0;
    std::string last_failure;
  } failed_poses;
};

/// What Calibrator::FitOffline did, in RunResult's vocabulary (counts and the last failure's
/// message): the rows fitted, the parametric identification (hybrid, parametric) and the
/// hyperparameter fits, one per output group (hybrid, nonparametric; a fit fails when no start
/// reaches a finite NLML: the kernel is kept). `message`: one line saying all of it.
struct OfflineFitSummary {
  int rows = 0;
  RunResult::ParametricSteps parametric_steps;
  struct HyperparameterFits {
    int run = 0, failed = 0;
    std::string last_failure;
  } hyperparameter_fits;
  std::string message;
};

/// A pose that could not be measured, as the journal keeps it: after how many measurements
/// it was commanded, its q (rad or m) and the source's message.
struct FailedPose {
  int after = 0;
  Eigen::VectorXd q;
  std::string message;
};

/// Called after each measurement, before the model uses it (journal it durably there).
using MeasurementCallback = std::function<void(int index, const Measurement&)>;
/// Called after each scored iteration (progress display).
using ProgressCallback = std::function<void(const Metrics&)>;
/// Called when a pose could not be measured, before the loop goes on (journal it there).
using FailureCallback = std::function<void(const FailedPose&)>;

/// What a resumed run has already recorded, in the order it happened: the failures with
/// `after` == i came before measurements[i].
struct RecordedRun {
  std::vector<Measurement> measurements;
  std::vector<FailedPose> failures;  ///< ordered by `after`, then by the time they happened
};

class Calibrator {
 public:
  Calibrator(kinematics::RobotModel nominal, CalibratorOptions options);

  /// Runs the loop. `replay` holds what a resumed run already recorded: its measurements and
  /// failed poses are taken in order instead of measuring, as long as their q equals the
  /// strategy's choice. A pose the source cannot measure (MeasurementFailed) is passed to
  /// on_failure, counted in RunResult::failed_poses and skipped; after
  /// MaxConsecutiveFailures(budget) failures in a row Run throws MeasurementFailed (a
  /// run-time failure: everything before it went through the callbacks). With pool
  /// refinement on, throws std::invalid_argument if the strategy has no acquisition
  /// (Strategy::has_acquisition: random, d-optimal).
  RunResult Run(MeasurementSource& source, Strategy& strategy, const TestSet& test_set,
                const MeasurementCallback& on_measurement = {},
                const ProgressCallback& on_progress = {}, const RecordedRun& replay = {},
                const FailureCallback& on_failure = {});

  /// Fits a model to given measurements in one go (offline calibration): the parametric
  /// identification (hybrid, parametric), then for hybrid and nonparametric one batch
  /// factorisation and the hyperparameter fit (ResidualModel::RefitHyperparameters). The
  /// parametric model only records the measurements (no GP). With
  /// options().residual.approximation inducing the GP over all rows is the inducing-point one
  /// (residual_model.h). Throws std::invalid_argument when an exact GP model gets more than
  /// options().max_gp_rows measurements (the message names the options that lift it).
  OfflineFitSummary FitOffline(const std::vector<Measurement>& measurements);

  /// The corrected FK of the current model.
  CorrectedPose Predict(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// The corrected FK at the M columns of Q (n x M) in one batched prediction
  /// (ResidualModel::PredictMany; for the parametric model the GP is not consulted).
  std::vector<CorrectedPose> PredictMany(const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                         PredictWhat what = PredictWhat::kMeanAndVariance) const;
  /// PredictMany(cache.queries(), kMeanOnly) with what can be kept from one call to the next
  /// kept in `cache` (prediction_cache.h): the same values.
  std::vector<CorrectedPose> PredictMany(PredictionCache& cache) const;
  /// Metrics of the current model on the test set: one mean-only batched prediction. With a
  /// cache (made from the test set's q, in order), through PredictMany(cache): the same
  /// metrics; throws std::invalid_argument when the cache's size differs from the test set's.
  Metrics Score(const TestSet& test_set, TestErrors* errors = nullptr,
                PredictionCache* cache = nullptr) const;

  const kinematics::RobotModel& nominal() const { return nominal_; }
  /// The parametric part's rigid geometry with the measurement frame and marker folded in
  /// (nominal for a nonparametric model): what a URDF can carry.
  const kinematics::RobotModel& parametric() const { return parametric_; }
  /// The parametric part in full: geometry, frame, marker, physical terms, covariance.
  const ParametricEstimate& estimate() const { return estimate_; }
  const ResidualModel* residual() const { return residual_ ? &*residual_ : nullptr; }
  const CalibratorOptions& options() const { return options_; }

 private:
  friend class ActiveSession;  // the loop of Run, one step at a time (active_session.h)
  /// Identifies the parametric part on `measurements` (hybrid, parametric); counts the
  /// outcome in *steps when given (RunResult::ParametricSteps).
  void RefreshParametric(const std::vector<Measurement>& measurements,
                         RunResult::ParametricSteps* steps = nullptr);
  void ResetParametric();

  kinematics::RobotModel nominal_;
  kinematics::RobotModel parametric_;
  ParametricEstimate estimate_;
  std::uint64_t estimate_version_ = NextModelVersion();  // changes with estimate_
  CalibratorOptions options_;
  std::optional<ResidualModel> residual_;
};

}  // namespace twincal::calib
