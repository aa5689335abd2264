// SPDX-License-Identifier: MIT
#include "twincal/calib/residual_model.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "twincal/kinematics/pose.h"

namespace twincal::calib {

HyperparameterFitOptions ResidualFitDefaults() {
  HyperparameterFitOptions fit;
  fit.bounds.lengthscale_min = kResidualLengthscaleMin;
  fit.coarse_rows = kResidualCoarseFitRows;
  return fit;
}

int NumOutputs(ResidualOutputs outputs) {
  switch (outputs) {
    case ResidualOutputs::kPositionRotation:
      return 6;
    case ResidualOutputs::kPositionQuaternion:
      return 7;
    case ResidualOutputs::kPosition:
      return 3;
  }
  return 0;
}

const char* ToString(ResidualOutputs outputs) {
  switch (outputs) {
    case ResidualOutputs::kPositionRotation:
      return "position-rotation";
    case ResidualOutputs::kPositionQuaternion:
      return "position-quaternion";
    case ResidualOutputs::kPosition:
      return "position";
  }
  return "?";
}

Eigen::VectorXd ResidualOf(ResidualOutputs outputs, const Eigen::Isometry3d& X_meas_tool,
                           const Eigen::Isometry3d& X_meas_model) {
  Eigen::VectorXd r(NumOutputs(outputs));
  r.head<3>() = X_meas_tool.translation() - X_meas_model.translation();
  if (outputs == ResidualOutputs::kPositionRotation) {
    r.tail<3>() = kinematics::RotationLog(X_meas_tool.linear() * X_meas_model.linear().transpose());
  } else if (outputs == ResidualOutputs::kPositionQuaternion) {
    const kinematics::PoseVector model = kinematics::ToPoseVector(X_meas_model);
    const kinematics::PoseVector meas =
        kinematics::ToPoseVector(X_meas_tool, &model.quaternion_wxyz);
    r.tail<4>() = meas.quaternion_wxyz - model.quaternion_wxyz;
  }
  return r;
}

Eigen::Isometry3d ApplyResidual(ResidualOutputs outputs, const Eigen::Isometry3d& X_meas_model,
                                const Eigen::Ref<const Eigen::VectorXd>& r) {
  Eigen::Isometry3d X = X_meas_model;
  X.translation() += r.head<3>();
  if (outputs == ResidualOutputs::kPositionRotation) {
    X.linear() = kinematics::RotationExp(r.tail<3>()) * X_meas_model.linear();
  } else if (outputs == ResidualOutputs::kPositionQuaternion) {
    const Eigen::Vector4d q = kinematics::ToPoseVector(X_meas_model).quaternion_wxyz + r.tail<4>();
    X.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  }
  return X;
}

ResidualModel::ResidualModel(kinematics::RobotModel base_model, ResidualModelOptions options)
    : base_model_(std::move(base_model)), options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ResidualModel: " + why);
  Kernel prototype(options_.kernel, base_model_.num_joints(), options_.ard);
  prototype.SetLengthscale(options_.initial_lengthscale);
  prototype.SetSignalStd(options_.initial_signal_std);
  prototype.SetNoiseStd(options_.initial_noise_std);
  const int groups = options_.gp.shared_kernel ? 1 : num_outputs();
  kernels_.assign(groups, prototype);
}

Eigen::Isometry3d ResidualModel::BasePose(const Eigen::Ref<const Eigen::VectorXd>& q,
                                          const Eigen::VectorXd* q_previous) const {
  if (predictor_) return predictor_(q, q_previous);
  return base_model_.ToolPose(q);
}

Eigen::VectorXd ResidualModel::Residual(int index) const {
  const Measurement& m = measurements_[index];
  // The first pose is reached from home (q = 0), as ComputeSequenceLoads takes it.
  const Eigen::VectorXd home = Eigen::VectorXd::Zero(m.q.size());
  const Eigen::VectorXd* previous = index > 0 ? &measurements_[index - 1].q : &home;
  return ResidualOf(options_.outputs, m.X_meas_tool, BasePose(m.q, previous));
}

namespace {

// Observations from which ResidualModel::Add appends the output groups on fit.num_threads
// threads. One group's O(N^2) append takes 0.14 ms at N = 600 (bench/gp_vs_sklearn), so about
// 25 us at 256; starting and joining a thread takes about 35 us on the 2-core machine. From
// 256 rows, splitting seven groups over two threads saves time; below, the thread costs more.
constexpr int kParallelAddRows = 256;

// Joint values (n x N) and residual targets (N x P) of the rows `rows` of ms, the model's own
// measurements (a row's base pose depends on the row before it).
void DataOf(const ResidualModel& model, const std::vector<Measurement>& ms,
            const std::vector<int>& rows, Eigen::MatrixXd* X, Eigen::MatrixXd* Y) {
  X->resize(model.base_model().num_joints(), static_cast<Eigen::Index>(rows.size()));
  Y->resize(static_cast<Eigen::Index>(rows.size()), model.num_outputs());
  for (size_t i = 0; i < rows.size(); ++i) {
    X->col(static_cast<Eigen::Index>(i)) = ms[rows[i]].q;
    Y->row(static_cast<Eigen::Index>(i)) = model.Residual(rows[i]).transpose();
  }
}

std::vector<int> AllRows(int n) {
  std::vector<int> rows(n);
  for (int i = 0; i < n; ++i) rows[i] = i;
  return rows;
}

}  // namespace

FactorReport ResidualModel::FitAll() {
  Eigen::MatrixXd X, Y;
  DataOf(*this, measurements_, AllRows(size()), &X, &Y);
  if (options_.approximation == GpApproximation::kInducing) {
    if (!sparse_) {
      sparse_ =
          std::make_unique<InducingMultiOutputGp>(kernels_.front(), num_outputs(), options_.gp);
    }
    return sparse_->Fit(X, Y, kernels_, options_.inducing_points, options_.fit.num_threads,
                        options_.inducing_selection);
  }
  // One GP object for the model's lifetime: its factor version then grows monotonically,
  // which is how a PoolPosterior tells an appended row from a refactorisation.
  if (!gp_) gp_ = std::make_unique<MultiOutputGp>(kernels_.front(), num_outputs(), options_.gp);
  return gp_->Fit(X, Y, kernels_, options_.fit.num_threads);
}

FactorReport ResidualModel::RetargetAll() {
  if (options_.approximation == GpApproximation::kInducing) return FitAll();  // O(N m^2)
  bool valid = gp_ && gp_->size() == size() && size() > 0;
  for (int g = 0; valid && g < gp_->num_groups(); ++g) valid = gp_->group(g).ok();
  if (!valid) return FitAll();
  Eigen::MatrixXd X, Y;
  DataOf(*this, measurements_, AllRows(size()), &X, &Y);
  gp_->SetTargets(Y);
  FactorReport report;
  for (int g = 0; g < gp_->num_groups(); ++g)
    report.jitter = std::max(report.jitter, gp_->group(g).jitter());
  return report;
}

FactorReport ResidualModel::Add(const Measurement& m) {
  if (m.q.size() != base_model_.num_joints()) {
    throw std::invalid_argument("ResidualModel::Add: expected " +
                                std::to_string(base_model_.num_joints()) + " joint values, got " +
                                std::to_string(m.q.size()));
  }
  if (options_.approximation != GpApproximation::kExact) {
    throw std::logic_error(
        "ResidualModel::Add: the inducing approximation is for offline fits; appending a "
        "measurement needs the exact GP");
  }
  measurements_.push_back(m);
  // Renormalise while the data set is tiny; afterwards append in O(N^2).
  if (!gp_ || size() <= 3) return FitAll();
  // The groups' O(N^2) appends in parallel once each outlasts starting a thread.
  const int threads = size() >= kParallelAddRows ? options_.fit.num_threads : 1;
  return gp_->Add(m.q, Residual(size() - 1), threads);
}

FactorReport ResidualModel::SetMeasurements(std::vector<Measurement> measurements, bool fit_gp) {
  for (size_t i = 0; i < measurements.size(); ++i) {
    if (measurements[i].q.size() != base_model_.num_joints()) {
      throw std::invalid_argument("ResidualModel::SetMeasurements: row " + std::to_string(i + 1) +
                                  ": expected " + std::to_string(base_model_.num_joints()) +
                                  " joint values, got " +
                                  std::to_string(measurements[i].q.size()));
    }
  }
  measurements_ = std::move(measurements);
  if (!fit_gp) {
    gp_.reset();
    sparse_.reset();
    return {};
  }
  return measurements_.empty() ? FactorReport{} : FitAll();
}

RefitReport ResidualModel::RefitHyperparameters() {
  RefitReport report;
  if (size() < 2) return report;
  const int n = size();
  const int cap = options_.fit_max_rows;
  // The inducing GP is always built on all rows after an exact fit on at most cap of them.
  const bool subset_fit =
      options_.approximation == GpApproximation::kInducing || (cap > 0 && n > cap);
  std::vector<bool> refit;  // the groups to fit (empty: all)
  if (options_.refit_gate_nats > 0.0 && refitted_ && gp_ && !subset_fit) {
    // The gate: one warm start per group on the GP's current (normalised) data.
    HyperparameterFitOptions warm = options_.fit;
    warm.num_starts = 1;
    const std::vector<HyperparameterFitResult> w = FitGroupHyperparameters(*gp_, warm);
    bool moved = false;
    for (const HyperparameterFitResult& r : w) {
      const double gain = r.ok ? std::max(0.0, r.initial_nlml - r.nlml) : 0.0;
      report.warm_gain_nats.push_back(gain);
      refit.push_back(!r.ok || gain >= options_.refit_gate_nats);
      moved = moved || refit.back();
    }
    if (!moved) {
      report.skipped = true;
      return report;
    }
  }
  if (!subset_fit) {
    RetargetAll();  // fresh normalisation on all data, factors kept
    FactorReport factor;
    report.fits = FitHyperparameters(*gp_, options_.fit, &factor, refit);
  } else {
    // The fit on evenly strided rows (a recorded trajectory stays covered end to end), in a
    // GP of their own; the full data is factorised once, below.
    const std::vector<int> rows = StridedRows(n, cap);
    Eigen::MatrixXd X, Y;
    DataOf(*this, measurements_, rows, &X, &Y);
    MultiOutputGp subset(kernels_.front(), num_outputs(), options_.gp);
    subset.Fit(X, Y, kernels_, options_.fit.num_threads);
    report.fits = FitHyperparameters(subset, options_.fit);
  }
  bool all_ok = true;
  for (size_t g = 0; g < report.fits.size() && g < kernels_.size(); ++g) {
    if (report.fits[g].ok) kernels_[g] = report.fits[g].kernel;
    all_ok = all_ok && report.fits[g].ok;
  }
  refitted_ = true;
  // FitHyperparameters left the full-data GP at the fitted kernels (the Finalize state) unless
  // a group failed or the fit ran on a subset.
  if (!all_ok || subset_fit) FitAll();
  return report;
}

FactorReport ResidualModel::SetKernels(std::vector<Kernel> kernels) {
  if (kernels.size() != kernels_.size()) {
    throw std::invalid_argument("ResidualModel::SetKernels: expected " +
                                std::to_string(kernels_.size()) + " kernels, got " +
                                std::to_string(kernels.size()));
  }
  kernels_ = std::move(kernels);
  if (measurements_.empty()) return {};
  return FitAll();
}

FactorReport ResidualModel::SetBaseModel(kinematics::RobotModel base_model,
                                         BasePredictor predictor) {
  base_model_ = std::move(base_model);
  predictor_ = std::move(predictor);
  base_version_ = NextModelVersion();
  // No GP yet (SetMeasurements without fit_gp): the next fit factorises, against this base.
  if (measurements_.empty() || !has_gp()) return {};
  return RetargetAll();
}

CorrectedPose ResidualModel::Predict(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  CorrectedPose out;
  const Eigen::Isometry3d X_model = BasePose(q);
  if (!has_gp()) {
    out.mean = Eigen::VectorXd::Zero(num_outputs());
    out.stddev = Eigen::VectorXd::Constant(num_outputs(), std::numeric_limits<double>::infinity());
    out.X_meas_tool = X_model;
    return out;
  }
  const MultiOutputPrediction p = GpPredict(q, PredictWhat::kMeanAndVariance);
  out.mean = p.mean.row(0).transpose();
  out.stddev = p.variance.row(0).transpose().cwiseMax(0.0).cwiseSqrt();
  out.X_meas_tool = ApplyResidual(options_.outputs, X_model, out.mean);
  return out;
}

std::vector<CorrectedPose> ResidualModel::Corrected(const std::vector<Eigen::Isometry3d>& X_base,
                                                    const Eigen::MatrixXd& mean,
                                                    const Eigen::MatrixXd& variance) const {
  std::vector<CorrectedPose> out(X_base.size());
  for (size_t j = 0; j < X_base.size(); ++j) {
    CorrectedPose& c = out[j];
    const Eigen::Index r = static_cast<Eigen::Index>(j);
    if (!has_gp()) {
      c.mean = Eigen::VectorXd::Zero(num_outputs());
      if (variance.size() > 0) {
        c.stddev =
            Eigen::VectorXd::Constant(num_outputs(), std::numeric_limits<double>::infinity());
      }
      c.X_meas_tool = X_base[j];
      continue;
    }
    c.mean = mean.row(r).transpose();
    if (variance.size() > 0) c.stddev = variance.row(r).transpose().cwiseMax(0.0).cwiseSqrt();
    c.X_meas_tool = ApplyResidual(options_.outputs, X_base[j], c.mean);
  }
  return out;
}

std::vector<CorrectedPose> ResidualModel::PredictMany(const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                                      PredictWhat what) const {
  if (Q.rows() != base_model_.num_joints()) {
    throw std::invalid_argument("ResidualModel::PredictMany: expected Q with " +
                                std::to_string(base_model_.num_joints()) + " rows, got " +
                                std::to_string(Q.rows()));
  }
  MultiOutputPrediction p = GpPredict(Q, what);
  std::vector<Eigen::Isometry3d> X_base(Q.cols());
  for (Eigen::Index j = 0; j < Q.cols(); ++j) X_base[j] = BasePose(Q.col(j));
  if (what == PredictWhat::kMeanAndVariance && !has_gp())
    p.variance.resize(Q.cols(), num_outputs());
  return Corrected(X_base, p.mean, what == PredictWhat::kMeanAndVariance ? p.variance
                                                                         : Eigen::MatrixXd());
}

std::vector<CorrectedPose> ResidualModel::PredictMany(PredictionCache& cache) const {
  const Eigen::MatrixXd& Q = cache.queries();
  if (Q.rows() != base_model_.num_joints()) {
    throw std::invalid_argument("ResidualModel::PredictMany: expected queries with " +
                                std::to_string(base_model_.num_joints()) + " rows, got " +
                                std::to_string(Q.rows()));
  }
  const std::vector<Eigen::Isometry3d>& X_base =
      cache.BasePoses(base_version_, [&](Eigen::Index j) { return BasePose(Q.col(j)); });
  // The cache holds the exact GP's cross-kernel; the inducing GP's is m x T, made anew.
  const Eigen::MatrixXd mean = gp_       ? cache.Mean(*gp_)
                               : sparse_ ? sparse_->Predict(Q, PredictWhat::kMeanOnly).mean
                                         : Eigen::MatrixXd();
  return Corrected(X_base, mean, Eigen::MatrixXd());
}

MultiOutputPrediction ResidualModel::GpPredict(const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                               PredictWhat what) const {
  if (sparse_) return sparse_->Predict(Q, what);
  if (gp_) return gp_->Predict(Q, what);
  return {};
}

}  // namespace twincal::calib
