// SPDX-License-Identifier: MIT
// The forward-kinematics residual Delta F(q) = measured pose - base-model FK, one GP per
// output over joint space (the paper's eq. RP4KC), and the corrected FK it gives.
//
// Outputs (ResidualOutputs):
//   kPositionRotation (6, default): [p_meas - p_model (m); Log(R_meas R_model^T) (rad)],
//     the rotation error as a rotation vector in the measurement frame;
//   kPositionQuaternion (7, the paper's literal F): [p (m); quaternion w x y z], the measured
//     quaternion's sign chosen continuous with the model's, component-wise difference;
//   kPosition (3): position only (a laser tracker).
// The base model is the nominal RobotModel (nonparametric calibration) or a parametrically
// calibrated one (hybrid); see Calibrator. Inputs are joint values q (rad or m), size n.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <vector>

#include "twincal/calib/hyperparameter_fit.h"
#include "twincal/calib/inducing_gp.h"
#include "twincal/calib/measurement.h"
#include "twincal/calib/multi_output_gp.h"
#include "twincal/calib/prediction_cache.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

enum class ResidualOutputs { kPositionRotation, kPositionQuaternion, kPosition };

int NumOutputs(ResidualOutputs outputs);
const char* ToString(ResidualOutputs outputs);

/// Residual target of one measurement against a model pose X_meas_model (size NumOutputs).
Eigen::VectorXd ResidualOf(ResidualOutputs outputs, const Eigen::Isometry3d& X_meas_tool,
                           const Eigen::Isometry3d& X_meas_model);
/// The pose X_meas_model corrected by residual r (inverse of ResidualOf). For kPosition the
/// orientation is the model's.
Eigen::Isometry3d ApplyResidual(ResidualOutputs outputs, const Eigen::Isometry3d& X_meas_model,
                                const Eigen::Ref<const Eigen::VectorXd>& r);

/// Lower bound of the residual GPs' lengthscales (rad). A forward-kinematics residual is a
/// sum of products of sines and cosines of the joint angles (geometric errors, offsets) plus
/// smooth load effects, so it varies on scales of a radian. A marginal-likelihood optimum at
/// a lengthscale of 0.06 to 0.1 rad is the GP memorising a few dozen points, not structure.
/// On the 2R arm (30 GP-UCB measurements, seeds 1..10) this optimum left two seeds at 114
/// and 169 mm; with the floor at 0.3 rad they end at 7.9 and 9.0 mm (docs/calibration.md).
inline constexpr double kResidualLengthscaleMin = 0.3;

/// Coarse points of the residual GPs' hyperparameter fits (HyperparameterFitOptions::
/// coarse_rows): fits on 900 rows or more (offline logs; the online loop refits up to 200)
/// run their starts on 300 strided rows first. On the 6477-row offline hybrid benchmark
/// (fit on 1000 rows) this cut the fit from 10.5 s to 6.3 s; docs/performance.md.
inline constexpr int kResidualCoarseFitRows = 300;

/// HyperparameterFitOptions with bounds.lengthscale_min = kResidualLengthscaleMin and
/// coarse_rows = kResidualCoarseFitRows.
HyperparameterFitOptions ResidualFitDefaults();

struct ResidualModelOptions {
  ResidualOutputs outputs = ResidualOutputs::kPositionRotation;
  KernelType kernel = KernelType::kSquaredExponential;
  bool ard = false;
  MultiOutputGpOptions gp;
  /// Marginal-likelihood fit. Its lengthscale floor defaults to kResidualLengthscaleMin
  /// rather than the generic GP's 1e-2 rad. Its num_threads is also the number of threads
  /// over which every factorisation of the output groups runs (exact or inducing).
  HyperparameterFitOptions fit = ResidualFitDefaults();
  /// Most rows the marginal-likelihood fit uses (0: all). Above it, RefitHyperparameters fits
  /// on evenly strided rows (rows i * N / fit_max_rows) and then factorises
  /// all N rows once: each NLML evaluation is O(fit_max_rows^3) instead of O(N^3). The online
  /// loop never reaches it (refit_until = 200); offline logs of thousands of rows do.
  int fit_max_rows = 1000;
  /// The GP over all rows (inducing_gp.h). kExact (default): the exact GP, the only one the
  /// online loop and the active strategies use (they need its pool posterior; ActiveSession
  /// refuses anything else). kInducing: an offline fit (Calibrator::FitOffline, `twincal
  /// calibrate --gp inducing`) builds the DTC/VFE inducing-point GP on all N rows with
  /// inducing inputs at the rows inducing_selection picks, O(N m^2) time and O(m^2)
  /// memory per output group instead of O(N^3) and O(N^2); the hyperparameters are fitted by
  /// the exact marginal likelihood on StridedRows(N, fit_max_rows) (fit_max_rows must then be
  /// >= 1). The groups are fitted on fit.num_threads threads. Add (an online append) throws
  /// std::logic_error.
  GpApproximation approximation = GpApproximation::kExact;
  /// m, the inducing inputs of kInducing (>= 1; all rows when m >= N: the exact GP's mean and
  /// variance to rounding). Read only with kInducing.
  int inducing_points = 1000;
  /// Which m rows are the inducing inputs of kInducing: kStrided (default) the rows
  /// StridedRows(N, m); kPivotedCholesky, per output group, the rows the pivoted Cholesky of
  /// K(X, X) with the group's fitted kernel picks (pivoted_cholesky.h; O(N m^2) more, and
  /// closer to the exact GP at the same m). Read only with kInducing.
  InducingSelection inducing_selection = InducingSelection::kStrided;
  /// Refit gate (nats, >= 0; 0: every scheduled refit runs in full). After the first refit, a
  /// scheduled one starts with a warm-start-only fit of each group on the current data; a
  /// group whose negative log marginal likelihood falls by less than gate nats keeps its
  /// kernel (a likelihood ratio below e^gate between the current and the refitted
  /// hyperparameters is not evidence worth a refit; 1 nat: a Bayes factor of 2.7). The
  /// others get the full fit (fit.num_starts starts, after a fresh normalisation). When no
  /// group moved nothing changes at all (the pool posterior keeps its incremental state);
  /// groups that keep their kernel keep their factor and pool rows either way.
  double refit_gate_nats = 0.0;
  /// Initial kernel hyperparameters, in normalised output units.
  double initial_lengthscale = 1.0;  ///< rad
  double initial_signal_std = 1.0;
  double initial_noise_std = 1e-2;

  /// fit valid, fit_max_rows >= 0 (>= 1 with kInducing), inducing_points >= 1, finite
  /// positive initial hyperparameters, gp valid (MultiOutputGpOptions::IsValid) with
  /// jitter_initial <= jitter_max; else false with *why naming the field.
  bool IsValid(std::string* why) const;
};

/// What ResidualModel::RefitHyperparameters did.
struct RefitReport {
  /// The gate kept every kernel: no fit installed, the GP untouched.
  bool skipped = false;
  /// Per output group, with the gate on (after the first refit): how far the warm start
  /// lowered the NLML on the current data (nats, >= 0). Empty without the gate.
  std::vector<double> warm_gain_nats;
  /// The full fit, one result per output group; empty when skipped or with fewer than 2
  /// measurements.
  std::vector<HyperparameterFitResult> fits;
};

/// Corrected forward kinematics with uncertainty.
struct CorrectedPose {
  Eigen::Isometry3d X_meas_tool;  ///< base-model FK corrected by the GP mean
  Eigen::VectorXd mean;           ///< residual mean, size P (m, rad)
  Eigen::VectorXd stddev;         ///< residual standard deviation, size P (m, rad)
};

/// A base model richer than a RobotModel's FK (the hybrid's MAP model with physical terms):
/// the measured pose X_meas_tool predicted at commanded q reached from q_previous (nullptr:
/// a pose with no history, approached from below).
using BasePredictor =
    std::function<Eigen::Isometry3d(const Eigen::VectorXd& q, const Eigen::VectorXd* q_previous)>;

class ResidualModel {
 public:
  /// \param[in] base_model the model whose FK the residual corrects (copied).
  ResidualModel(kinematics::RobotModel base_model, ResidualModelOptions options);

  /// Residual of measurement `index` (of measurements()) against the current base model.
  Eigen::VectorXd Residual(int index) const;

  /// Appends one measurement: an O(N^2) incremental update of every output's GP. Throws
  /// std::logic_error with the inducing approximation (offline only).
  FactorReport Add(const Measurement& m);
  /// Replaces the measurements (each with n joint values; throws std::invalid_argument naming
  /// the row otherwise). With fit_gp, one batch factorisation per output group, O(N^3), in
  /// place of N appends; without, the measurements are only recorded (a parametric model saves
  /// them but never predicts with the GP) and no GP exists until the next fit.
  FactorReport SetMeasurements(std::vector<Measurement> measurements, bool fit_gp = true);
  /// Refits the hyperparameters by marginal likelihood (warm-started) on all data so far, or
  /// on options().fit_max_rows of them, and leaves the GP in the state of Finalize, unless the
  /// refit gate (ResidualModelOptions::refit_gate_nats) finds the likelihood has not moved.
  RefitReport RefitHyperparameters();
  /// Replaces the base model (hybrid refresh) and refits the GP targets to it. With a
  /// predictor, the base pose is the predictor's (base_model stays the rigid geometry that
  /// strategies and exports read); without, base_model's FK. Without a GP (measurements set
  /// with fit_gp false) nothing is factorised: the next fit does it once.
  FactorReport SetBaseModel(kinematics::RobotModel base_model, BasePredictor predictor = {});
  /// The base model's prediction of X_meas_tool at q from q_previous (BasePredictor).
  Eigen::Isometry3d BasePose(const Eigen::Ref<const Eigen::VectorXd>& q,
                             const Eigen::VectorXd* q_previous = nullptr) const;

  /// Refits every output on all data at the current hyperparameters (fresh normalisation):
  /// the state that Save/Load reproduce exactly.
  FactorReport Finalize() { return measurements_.empty() ? FactorReport{} : FitAll(); }
  /// Kernel hyperparameters per output group; SetKernels refactorises.
  const std::vector<Kernel>& kernels() const { return kernels_; }
  FactorReport SetKernels(std::vector<Kernel> kernels);

  /// Corrected FK at q with the residual's standard deviation per output.
  CorrectedPose Predict(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// Corrected FK at the M columns of Q (n x M) with one batched GP prediction: the same
  /// values as M calls of Predict (to rounding). With PredictWhat::kMeanOnly the stddev of
  /// each pose is left empty and no variance is computed.
  std::vector<CorrectedPose> PredictMany(const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                         PredictWhat what = PredictWhat::kMeanAndVariance) const;
  /// PredictMany(cache.queries(), kMeanOnly), the same values, with the cross-kernel and the
  /// base poses kept in `cache` from one call to the next (prediction_cache.h).
  std::vector<CorrectedPose> PredictMany(PredictionCache& cache) const;
  /// Changes whenever the base model does (SetBaseModel): keys cached base poses.
  std::uint64_t base_version() const { return base_version_; }

  int size() const { return static_cast<int>(measurements_.size()); }
  int num_outputs() const { return NumOutputs(options_.outputs); }
  const ResidualModelOptions& options() const { return options_; }
  const kinematics::RobotModel& base_model() const { return base_model_; }
  /// The exact GP, nullptr before the first measurement and with the inducing approximation.
  const MultiOutputGp* gp() const { return gp_.get(); }
  /// The inducing-point GP (options().approximation kInducing), nullptr before the first fit
  /// and with the exact GP.
  const InducingMultiOutputGp* inducing_gp() const { return sparse_.get(); }
  const std::vector<Measurement>& measurements() const { return measurements_; }

 private:
  FactorReport FitAll();
  // New targets (a fresh normalisation) for the same rows, keeping every factor; FitAll when
  // the GP does not hold every measurement yet or a factor is not valid.
  FactorReport RetargetAll();
  bool has_gp() const { return gp_ || sparse_; }
  // The GP's posterior (exact or inducing) at Q, output units; empty without a GP.
  MultiOutputPrediction GpPredict(const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                  PredictWhat what) const;
  // Corrected poses from the base poses and the GP's mean (T x P) and variance (T x P, or
  // empty: no stddev), both in output units.
  std::vector<CorrectedPose> Corrected(const std::vector<Eigen::Isometry3d>& X_base,
                                       const Eigen::MatrixXd& mean,
                                       const Eigen::MatrixXd& variance) const;

  kinematics::RobotModel base_model_;
  BasePredictor predictor_;
  ResidualModelOptions options_;
  std::vector<Measurement> measurements_;
  std::vector<Kernel> kernels_;  // per output group, kept across refits (warm start)
  bool refitted_ = false;        // a full refit has run: the gate applies from now on
  std::uint64_t base_version_ = NextModelVersion();
  std::unique_ptr<MultiOutputGp> gp_;
  std::unique_ptr<InducingMultiOutputGp> sparse_;
};

}  // namespace twincal::calib
