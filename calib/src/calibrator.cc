// SPDX-License-Identifier: MIT
#include "twincal/calib/calibrator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "twincal/calib/active_session.h"
#include "twincal/calib/candidate_refinement.h"
#include "twincal/calib/parametric_refresh.h"
#include "twincal/kinematics/pose.h"

namespace twincal::calib {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + mid));
  return m;
}

double Rms(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

}  // namespace

const char* ToString(ModelKind kind) {
  switch (kind) {
    case ModelKind::kNonparametric:
      return "nonparametric";
    case ModelKind::kHybrid:
      return "hybrid";
    case ModelKind::kParametric:
      return "parametric";
  }
  return "?";
}

Calibrator::Calibrator(kinematics::RobotModel nominal, CalibratorOptions options)
    : nominal_(std::move(nominal)),
      parametric_(nominal_),
      estimate_(NominalEstimate(nominal_, options.parametric)),
      options_(std::move(options)) {
  if (options_.budget < 1 || options_.batch_size < 1) {
    throw std::invalid_argument("Calibrator: budget and batch_size must be >= 1, got " +
                                std::to_string(options_.budget) + " and " +
                                std::to_string(options_.batch_size));
  }
  CheckRefinementOptions(options_.pool.refine);
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("Calibrator: " + why);
  ParametricStepOptions& ps = options_.parametric;
  if (!ps.prior_bounds_file.empty() && ps.priors.bounds.size() == 0) {
    ps.priors.bounds = LoadDhBounds(ps.prior_bounds_file, nominal_);
  }
  residual_.emplace(parametric_, options_.residual);
}

void Calibrator::ResetParametric() {
  estimate_ = NominalEstimate(nominal_, options_.parametric);
  estimate_version_ = NextModelVersion();
  parametric_ = nominal_;
}

void Calibrator::RefreshParametric(const std::vector<Measurement>& measurements,
                                   RunResult::ParametricSteps* steps) {
  if (options_.model == ModelKind::kNonparametric) return;
  bool ok = false;
  std::string failure;
  estimate_ =
      IdentifyParametric(nominal_, estimate_, measurements, options_.parametric, &ok, &failure);
  if (steps) {
    ++steps->run;
    if (!failure.empty()) {
      ++steps->failed;
      steps->last_failure = failure;
    } else if (!ok) {
      ++steps->skipped;
    }
  }
  estimate_version_ = NextModelVersion();
  parametric_ = FoldedModel(estimate_);
  if (options_.model == ModelKind::kHybrid) {
    auto shared = std::make_shared<const ParametricEstimate>(estimate_);
    residual_->SetBaseModel(parametric_,
                            [shared](const Eigen::VectorXd& q, const Eigen::VectorXd* previous) {
                              return shared->PredictMeasurement(q, previous);
                            });
  }
}

CorrectedPose Calibrator::Predict(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  if (options_.model == ModelKind::kParametric) {
    CorrectedPose out;
    out.X_meas_tool = estimate_.PredictMeasurement(q);
    out.mean = Eigen::VectorXd::Zero(residual_->num_outputs());
    out.stddev = Eigen::VectorXd::Zero(residual_->num_outputs());
    return out;
  }
  return residual_->Predict(q);
}

std::vector<CorrectedPose> Calibrator::PredictMany(const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                                   PredictWhat what) const {
  if (options_.model != ModelKind::kParametric) return residual_->PredictMany(Q, what);
  std::vector<CorrectedPose> out(Q.cols());
  const int p = residual_->num_outputs();
  for (Eigen::Index j = 0; j < Q.cols(); ++j) {
    out[j].X_meas_tool = estimate_.PredictMeasurement(Q.col(j));
    out[j].mean = Eigen::VectorXd::Zero(p);
    if (what == PredictWhat::kMeanAndVariance) out[j].stddev = Eigen::VectorXd::Zero(p);
  }
  return out;
}

std::vector<CorrectedPose> Calibrator::PredictMany(PredictionCache& cache) const {
  if (options_.model != ModelKind::kParametric) return residual_->PredictMany(cache);
  const Eigen::MatrixXd& Q = cache.queries();
  const std::vector<Eigen::Isometry3d>& X = cache.BasePoses(
      estimate_version_, [&](Eigen::Index j) { return estimate_.PredictMeasurement(Q.col(j)); });
  std::vector<CorrectedPose> out(X.size());
  for (size_t j = 0; j < X.size(); ++j) {
    out[j].X_meas_tool = X[j];
    out[j].mean = Eigen::VectorXd::Zero(residual_->num_outputs());
  }
  return out;
}

Metrics Calibrator::Score(const TestSet& test_set, TestErrors* errors,
                          PredictionCache* cache) const {
  Metrics m;
  m.num_measurements = residual_->size();
  std::vector<double> ep, er;
  double paper = 0.0;
  if (errors) *errors = {};
  const bool position_only = options_.residual.outputs == ResidualOutputs::kPosition;
  Eigen::MatrixXd Q(nominal_.num_joints(), static_cast<Eigen::Index>(test_set.q.size()));
  for (size_t i = 0; i < test_set.q.size(); ++i)
    Q.col(static_cast<Eigen::Index>(i)) = test_set.q[i];
  if (cache != nullptr && cache->size() != static_cast<int>(test_set.q.size())) {
    throw std::invalid_argument("Calibrator::Score: the cache holds " +
                                std::to_string(cache->size()) + " queries, the test set " +
                                std::to_string(test_set.q.size()));
  }
  const std::vector<CorrectedPose> predicted =
      cache != nullptr ? PredictMany(*cache) : PredictMany(Q, PredictWhat::kMeanOnly);
  for (size_t i = 0; i < test_set.q.size(); ++i) {
    const Eigen::Isometry3d& X_pred = predicted[i].X_meas_tool;
    const Eigen::Isometry3d& X_true = test_set.X_meas_tool_true[i];
    const kinematics::Vector6d e = kinematics::PoseError(X_true, X_pred);
    ep.push_back(e.head<3>().norm());
    er.push_back(position_only ? 0.0 : e.tail<3>().norm());
    const auto pv_true = kinematics::ToPoseVector(X_true);
    const auto pv_pred = kinematics::ToPoseVector(X_pred, &pv_true.quaternion_wxyz);
    Eigen::Matrix<double, 7, 1> d;
    d << pv_true.position - pv_pred.position,
        position_only ? Eigen::Vector4d::Zero()
                      : Eigen::Vector4d(pv_true.quaternion_wxyz - pv_pred.quaternion_wxyz);
    paper += d.norm();
    if (errors) {
      errors->position_error.push_back(e.head<3>());
      errors->rotation_error.push_back(er.back());
    }
  }
  m.position_rms = Rms(ep);
  m.position_median = Median(ep);
  m.position_max = ep.empty() ? 0.0 : *std::max_element(ep.begin(), ep.end());
  m.rotation_rms = Rms(er);
  m.rotation_median = Median(er);
  m.rotation_max = er.empty() ? 0.0 : *std::max_element(er.begin(), er.end());
  m.paper_norm = test_set.q.empty() ? 0.0 : paper / test_set.q.size();
  return m;
}

OfflineFitSummary Calibrator::FitOffline(const std::vector<Measurement>& measurements) {
  const bool gp = options_.model != ModelKind::kParametric;
  const int n = static_cast<int>(measurements.size());
  if (gp && options_.residual.approximation == GpApproximation::kExact &&
      options_.max_gp_rows > 0 && n > options_.max_gp_rows) {
    throw std::invalid_argument(
        "Calibrator::FitOffline: " + std::to_string(n) +
        " measurements exceed the exact-GP cap max_gp_rows = " +
        std::to_string(options_.max_gp_rows) + " of the " + ToString(options_.model) +
        " model (O(N^3) time, 8 N^2 bytes per output group); set residual.approximation to "
        "inducing (residual.inducing_points m: O(N m^2)), raise max_gp_rows (0: no cap), or "
        "use the parametric model");
  }
  OfflineFitSummary summary;
  summary.rows = n;
  ResetParametric();
  residual_.emplace(parametric_, options_.residual);
  residual_->SetMeasurements(measurements, /*fit_gp=*/false);
  // The hybrid's SetBaseModel only records the base: no GP exists yet.
  RefreshParametric(measurements, &summary.parametric_steps);
  if (gp) {
    // One batch factorisation inside the refit (none of the N appends of the online loop);
    // with fewer than 2 measurements there is nothing to fit and Finalize factorises.
    const RefitReport refit = residual_->RefitHyperparameters();
    if (refit.fits.empty()) residual_->Finalize();
    for (const HyperparameterFitResult& f : refit.fits) {
      ++summary.hyperparameter_fits.run;
      if (!f.ok) {
        ++summary.hyperparameter_fits.failed;
        summary.hyperparameter_fits.last_failure = f.message;
      }
    }
  }
  const RunResult::ParametricSteps& ps = summary.parametric_steps;
  const OfflineFitSummary::HyperparameterFits& hf = summary.hyperparameter_fits;
  summary.message = std::to_string(n) + " rows; parametric identification: " +
                    (ps.run == 0       ? "none"
                     : ps.failed > 0   ? "failed (" + ps.last_failure + "), nominal kept"
                     : ps.skipped > 0  ? "skipped (too few residuals), nominal kept"
                                       : "ok") +
                    "; hyperparameter fits: " + std::to_string(hf.run) + " run, " +
                    std::to_string(hf.failed) + " failed" +
                    (hf.failed > 0 ? " (" + hf.last_failure + ")" : "");
  return summary;
}

RunResult Calibrator::Run(MeasurementSource& source, Strategy& strategy, const TestSet& test_set,
                          const MeasurementCallback& on_measurement,
                          const ProgressCallback& on_progress, const RecordedRun& replay,
                          const FailureCallback& on_failure) {
  // The ask/tell session with the source answering every ask: one code path for the twin
  // and for a live arm (twincal ask/tell).
  ActiveSession session(
      *this, strategy, [&](const Eigen::VectorXd& q) { return source.IsSafe(q, nullptr); },
      test_set, on_progress);
  size_t replayed = 0, refailed = 0;
  auto mismatch = [](const char* what, size_t index) {
    return std::runtime_error("resume: recorded " + std::string(what) + " " +
                              std::to_string(index) +
                              " was taken at another pose than this run chooses (the "
                              "journal belongs to another scenario or seed)");
  };
  auto skip = [&](const PendingPose& p, const std::string& why) {
    session.Skip(p.q, why);
    const int cap = MaxConsecutiveFailures(options_.budget);
    if (session.result().failed_poses.consecutive >= cap) {
      throw MeasurementFailed(std::to_string(cap) +
                              " poses in a row could not be measured, the last: " + why +
                              "; the measurements and failures so far are journaled");
    }
  };
  while (!session.done()) {
    const std::vector<PendingPose> asked = session.Ask(options_.batch_size);
    if (asked.empty()) break;
    for (const PendingPose& p : asked) {
      const int n = session.num_measurements();
      // A journaled failure at this point of the run came before measurement n.
      if (refailed < replay.failures.size() && replay.failures[refailed].after == n) {
        const FailedPose& f = replay.failures[refailed];
        if (!f.q.isApprox(p.q, 0.0)) throw mismatch("failed pose", refailed);
        ++refailed;
        skip(p, f.message);
        continue;
      }
      Measurement m;
      if (replayed < replay.measurements.size()) {
        if (!replay.measurements[replayed].q.isApprox(p.q, 0.0))
          throw mismatch("measurement", replayed);
        m = replay.measurements[replayed++];
      } else {
        try {
          m = source.Measure(p.q);
        } catch (const MeasurementFailed& e) {
          if (on_failure) on_failure(FailedPose{n, p.q, e.what()});
          skip(p, e.what());
          continue;
        }
        if (on_measurement) on_measurement(n, m);
      }
      session.Tell(m);
    }
  }
  return session.Finish();
}

}  // namespace twincal::calib
