// SPDX-License-Identifier: MIT
#include "twincal/calib/nonlinear_calibration.h"

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "calibration_checks.h"
#include "measurement_cost_internal.h"
#include "nonlinear_priors.h"
#include "twincal/kinematics/check.h"
#include "twincal/calib/measurement_residual.h"

namespace twincal::calib {

using kinematics::RobotModel;
using namespace internal;

bool NonlinearCalibrationOptions::IsValid(std::string* error) const {
  std::ostringstream os;
  std::string sub;
  if (max_iterations < 1)
    os << "max_iterations must be >= 1, got " << max_iterations;
  else if (!(huber_delta >= 0))
    os << "huber_delta must be >= 0, got " << huber_delta;
  else if (!(function_tolerance >= 0) || !(gradient_tolerance >= 0) || !(parameter_tolerance >= 0))
    os << "tolerances must be >= 0";
  else if (!(sparse_threshold >= 0))
    os << "sparse_threshold must be >= 0";
  else if (!gravity_base.allFinite())
    os << "gravity_base must be finite";
  else if (!(payload_radius_m > 0))
    os << "payload_radius_m must be > 0 (+inf: no bound), got " << payload_radius_m;
  else if (!identifiability.IsValid(&sub))
    os << sub;
  if (os.str().empty()) return true;
  if (error) *error = "NonlinearCalibrationOptions: " + os.str();
  return false;
}

Eigen::Isometry3d NonlinearCalibrationResult::PredictMeasurement(
    const Eigen::VectorXd& q, const Eigen::VectorXd* q_previous) const {
  Eigen::Isometry3d X_base_tool;
  if (physics.size() == 0 || physics.isZero(0)) {
    X_base_tool = model.ToolPose(q);
  } else {
    const PoseLoads loads = ComputeLoads(load_model, beams, q, gravity_base, q_previous, &nominal);
    X_base_tool = PhysicalToolPose(model, beams, loads, q, physics);
  }
  Eigen::Isometry3d X = X_meas_base * X_base_tool;
  X.translation() = X * p_tool_marker;
  return X;
}

Eigen::MatrixXd NonlinearCalibrationResult::PredictionJacobians(const Eigen::MatrixXd& Q,
                                                                bool position_only,
                                                                bool expected_side) const {
  const int K = static_cast<int>(all_values.size());
  const int P = static_cast<int>(parameters.size());
  const int n = nominal.num_joints();
  const int nphi = static_cast<int>(physics.size());
  if (K == 0 || nphi != PhysicalLayout{n}.size()) return {};
  // Callers pass configurations of this arm and an estimate that CalibrateNonlinear filled.
  TWINCAL_CHECK(Q.rows() == n && K == P + kFrameSize + kMarkerSize + nphi, Q.rows(), n, K, P,
                nphi);
  const Eigen::Index M = Q.cols();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero((position_only ? 3 : 6) * M, K);
  SharedModel shared = SharedModel::Unset(nominal, parameter_set);
  double frame[kFrameSize];
  FrameToVector(X_meas_base, frame);
  const double* x[] = {parameters.data(), frame, p_tool_marker.data(), physics.data()};
  const int payload = P + kFrameSize + kMarkerSize + PhysicalLayout{n}.payload(0);
  const bool spread = expected_side && covariance.rows() == K;
  const Eigen::Matrix4d payload_covariance =
      spread ? Eigen::Matrix4d(covariance.block<4, 4>(payload, payload)) : Eigen::Matrix4d::Zero();
  for (Eigen::Index j = 0; j < M; ++j) {
    Measurement m;  // measured = predicted: the Jacobian at zero error, unit weights
    m.q = Q.col(j);
    m.X_meas_tool = PredictMeasurement(m.q);
    m.position_only = position_only;
    m.sigma_position = m.sigma_rotation = 1.0;
    PoseLoads loads = ComputeLoads(load_model, beams, m.q, gravity_base, nullptr, &nominal);
    if (spread) loads.tau_sd = TorqueStddev(loads, payload_covariance);
    MeasurementCost cost(&shared, &beams, m, std::move(loads));
    cost.set_identification(true);
    Eigen::VectorXd r;
    const RowMajorMatrix row = cost.EvaluateStacked(x, &r);
    J.middleRows(3 * j, 3) = row.topRows(3);
    if (!position_only) J.middleRows(3 * M + 3 * j, 3) = row.bottomRows(3);
  }
  return J;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// How far (kg m) the payload's first moment may stray past the radius bound for one unit of
// whitened cost, as much as one measurement's sigma: a violation of 1e-5 kg m is 1e-5 m on a
// 1 kg payload, far below every posterior sd of the moments seen (1e-3 to 5e-3 kg m).
constexpr double kPayloadRadiusToleranceKgM = 1e-5;

// The payload's centre of mass lies within `radius` (m) of the tool frame's origin:
// |pi_moment| <= radius pi_mass (kg m), pi = [m; m p_tool_com] at physics[mass..mass+3]. One
// residual, (|pi_moment| - radius pi_mass) / tolerance where positive, else 0: a squared
// hinge, continuously differentiable, zero wherever the constraint holds.
class PayloadRadiusCost : public ceres::CostFunction {
 public:
  PayloadRadiusCost(int nphi, int mass, double radius, double tolerance)
      : mass_(mass), radius_(radius), tolerance_(tolerance) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(nphi);
  }
  bool Evaluate(double const* const* x, double* residual, double** jacobians) const override {
    const double* phi = x[0];
    const Eigen::Map<const Eigen::Vector3d> moment(phi + mass_ + 1);
    const double norm = moment.norm();
    const double excess = norm - radius_ * phi[mass_];
    const bool active = excess > 0 && norm > 0;
    residual[0] = active ? excess / tolerance_ : 0.0;
    if (jacobians && jacobians[0]) {
      const int nphi = parameter_block_sizes()[0];
      std::fill(jacobians[0], jacobians[0] + nphi, 0.0);
      if (active) {
        jacobians[0][mass_] = -radius_ / tolerance_;
        for (int k = 0; k < 3; ++k) jacobians[0][mass_ + 1 + k] = moment[k] / (norm * tolerance_);
      }
    }
    return true;
  }

 private:
  int mass_;
  double radius_, tolerance_;
};

// One nonlinear calibration, step by step: the options checked against the model, the
// parameter blocks and their candidate entries, the Ceres problem, the identifiability
// analysis that fixes what is estimated, constraints and priors, the solve and the result.
// The parameter blocks live here and Ceres works on them in place: do not copy or move.
class NonlinearProblem {
 public:
  NonlinearProblem(const RobotModel& nominal, const std::vector<Measurement>& measurements,
                   const NonlinearCalibrationOptions& options)
      : nominal_(nominal), measurements_(measurements), options_(options) {}
  NonlinearProblem(const NonlinearProblem&) = delete;
  NonlinearProblem& operator=(const NonlinearProblem&) = delete;

  /// Up to the identifiability analysis (what AnalyzeCalibrationIdentifiability reports).
  void Analyze() {
    Setup();
    InitialBlocks();
    CandidateEntries();
    AddMeasurements();
    Identify();
  }
  /// The rest: constraints, priors, the solve and the result.
  void SolveAndFinish() {
    Constrain();
    AddPriors();
    Solve();
    Finish();
  }

  NonlinearCalibrationResult result;

 private:
  void Setup();
  void InitialBlocks();
  void CandidateEntries();
  void AddMeasurements();
  void Identify();
  void Constrain();
  void AddPriors();
  void Solve();
  void Finish();
  int total() const { return P_ + kFrameSize + kMarkerSize + nphi_; }

  const RobotModel& nominal_;
  const std::vector<Measurement>& measurements_;
  const NonlinearCalibrationOptions& options_;
  int n_ = 0, P_ = 0, nphi_ = 0, num_residuals_ = 0;
  ParameterSet set_ = ParameterSet::kDh;
  std::vector<bool> geometry_mask_;
  ParameterBounds bounds_;
  PhysicalTerms terms_;
  // Parameter blocks [geometry, X_meas_base, p_tool_marker, physics].
  Eigen::VectorXd geometry_;
  double frame_[kFrameSize] = {};
  Eigen::Vector3d marker_ = Eigen::Vector3d::Zero();
  Eigen::VectorXd physics_;
  std::vector<double*> blocks_;
  std::vector<std::string> names_;
  std::vector<bool> candidate_, estimated_;
  Eigen::VectorXd prior_sigma_;
  std::vector<Eigen::VectorXd> qs_;
  std::unique_ptr<SharedModel> shared_;
  ceres::Problem problem_;  // owns the costs
  std::vector<MeasurementCost*> costs_;
  bool sparse_ = false;
};

void NonlinearProblem::Setup() {
  std::string error;
  if (!options_.IsValid(&error)) throw std::invalid_argument(error);
  CheckMeasurements(nominal_, measurements_, "CalibrateNonlinear");
  n_ = nominal_.num_joints();
  result.model = nominal_;
  result.nominal = nominal_;
  result.load_model = options_.load_model ? *options_.load_model : nominal_;
  if (result.load_model.num_joints() != nominal_.num_joints())
    throw std::invalid_argument("CalibrateNonlinear: load_model has " +
                                std::to_string(result.load_model.num_joints()) +
                                " joints, the nominal " + std::to_string(nominal_.num_joints()));
  result.parameter_set = ResolveParameterSet(nominal_, options_.parameter_set);
  set_ = result.parameter_set;
  P_ = NumGeometricParameters(nominal_, set_);
  result.parameter_names = GeometricParameterNames(nominal_, set_);
  result.nominal_parameters = GetGeometricParameters(nominal_, set_);
  result.gravity_base = options_.gravity_base;
  geometry_mask_ = CheckMask(options_.mask, P_, "CalibrateNonlinear");
  if (!options_.estimate_encoder_offsets) {
    const std::vector<bool> offsets = EncoderOffsetEntries(nominal_, set_);
    for (int i = 0; i < P_; ++i) geometry_mask_[i] = geometry_mask_[i] && !offsets[i];
  }
  bounds_ = CheckBounds(options_.bounds, P_, "CalibrateNonlinear");
  nphi_ = PhysicalLayout{n_}.size();
  auto check_size = [](const Eigen::VectorXd& v, int size, const char* what) {
    if (v.size() != 0 && v.size() != size) {
      throw std::invalid_argument(std::string("CalibrateNonlinear: ") + what + " has " +
                                  std::to_string(v.size()) + " entries, expected " +
                                  std::to_string(size));
    }
  };
  check_size(options_.compliance_initial, n_, "compliance_initial");
  check_size(options_.physics_initial, nphi_, "physics_initial");
  check_size(options_.physics_prior_mean, nphi_, "physics_prior_mean");
  check_size(options_.geometry_initial, P_, "geometry_initial");
  check_size(options_.priors.geometry_sigma, P_, "priors.geometry_sigma");
  terms_ = options_.physics;
  terms_.joint_compliance = terms_.joint_compliance || options_.estimate_compliance;
  result.beams = BeamGeometry::Of(result.load_model);
}

void NonlinearProblem::InitialBlocks() {
  geometry_ = options_.geometry_initial.size() == P_ ? options_.geometry_initial
                                                     : result.nominal_parameters;
  FrameToVector(options_.X_meas_base_initial, frame_);
  marker_ = options_.p_tool_marker_initial;
  physics_ = Eigen::VectorXd::Zero(nphi_);
  if (options_.physics_initial.size() == nphi_) {
    physics_ = options_.physics_initial;
  } else if (options_.compliance_initial.size() == n_) {
    physics_.head(n_) = options_.compliance_initial;
  }
  blocks_ = {geometry_.data(), frame_, marker_.data(), physics_.data()};
}

// Names and candidate columns of the stacked Jacobian: [geometry, frame, marker, physics].
void NonlinearProblem::CandidateEntries() {
  names_ = result.parameter_names;
  for (const char* s : {"x", "y", "z", "rx", "ry", "rz"})
    names_.push_back(std::string("X_meas_base.") + s);
  for (const char* s : {"x", "y", "z"}) names_.push_back(std::string("p_tool_marker.") + s);
  for (const std::string& name : PhysicalParameterNames(nominal_)) names_.push_back(name);
  const std::vector<bool> physics_mask = PhysicalParameterMask(nominal_, terms_);
  candidate_.assign(total(), false);
  for (int i = 0; i < P_; ++i) candidate_[i] = geometry_mask_[i];
  for (int i = 0; i < kFrameSize; ++i) candidate_[P_ + i] = options_.estimate_X_meas_base;
  for (int i = 0; i < kMarkerSize; ++i)
    candidate_[P_ + kFrameSize + i] = options_.estimate_p_tool_marker;
  for (int i = 0; i < nphi_; ++i) candidate_[P_ + kFrameSize + kMarkerSize + i] = physics_mask[i];
}

void NonlinearProblem::AddMeasurements() {
  shared_ = std::make_unique<SharedModel>(SharedModel::Unset(nominal_, set_));
  // Loads in the measurements' order (the last-move side of unloaded joints).
  for (const Measurement& m : measurements_) qs_.push_back(m.q);
  std::vector<PoseLoads> loads =
      ComputeSequenceLoads(result.load_model, qs_, options_.gravity_base, &nominal_);
  for (size_t k = 0; k < measurements_.size(); ++k) {
    const Measurement& m = measurements_[k];
    auto* cost =
        new MeasurementCost(shared_.get(), &result.beams, m, std::move(loads[k]));
    costs_.push_back(cost);
    num_residuals_ += NumResiduals(m);
    ceres::LossFunction* loss =
        options_.huber_delta > 0 ? new ceres::HuberLoss(options_.huber_delta) : nullptr;
    problem_.AddResidualBlock(cost, loss, blocks_);
  }
  result.summary.num_measurements = static_cast<int>(measurements_.size());
  result.summary.num_residuals = num_residuals_;
}

// Identifiability of the candidate columns at the initial point fixes what is estimated.
void NonlinearProblem::Identify() {
  CalibrationSummary& summary = result.summary;
  std::vector<int> cand_idx;
  for (int i = 0; i < total(); ++i) {
    if (candidate_[i]) cand_idx.push_back(i);
  }
  estimated_.assign(total(), false);
  Eigen::MatrixXd J_all(num_residuals_, total());
  int row = 0;
  for (MeasurementCost* cost : costs_) {
    const int k = cost->num_residuals();
    Eigen::VectorXd r;
    cost->set_identification(true);
    J_all.middleRows(row, k) = cost->EvaluateStacked(blocks_.data(), &r);
    cost->set_identification(false);
    row += k;
  }
  Eigen::MatrixXd J_cand(num_residuals_, static_cast<Eigen::Index>(cand_idx.size()));
  for (size_t k = 0; k < cand_idx.size(); ++k) J_cand.col(k) = J_all.col(cand_idx[k]);
  summary.identifiability = AnalyzeIdentifiability(
      J_cand, summary.num_measurements, Subset(names_, cand_idx), options_.identifiability);
  IdentifiabilityReport& id = summary.identifiability;
  for (int& k : id.identifiable) k = cand_idx[k];
  for (int& k : id.unidentifiable) k = cand_idx[k];
  if (options_.hold_unidentifiable_fixed && !options_.priors.enabled) {
    for (const int k : id.identifiable) estimated_[k] = true;
  } else {
    for (const int k : cand_idx) estimated_[k] = true;
  }
  for (int i = 0; i < total(); ++i) {
    if (estimated_[i]) summary.estimated_names.push_back(names_[i]);
  }
  summary.num_estimated = static_cast<int>(summary.estimated_names.size());
}

// Constant blocks and entries, and the geometric bounds around the nominal.
void NonlinearProblem::Constrain() {
  const int offsets[] = {0, P_, P_ + kFrameSize, P_ + kFrameSize + kMarkerSize, total()};
  for (int b = 0; b < 4; ++b) {
    const int size = offsets[b + 1] - offsets[b];
    std::vector<int> constant;
    for (int i = 0; i < size; ++i) {
      if (!estimated_[offsets[b] + i]) constant.push_back(i);
    }
    if (static_cast<int>(constant.size()) == size) {
      problem_.SetParameterBlockConstant(blocks_[b]);
    } else if (!constant.empty()) {
      problem_.SetManifold(blocks_[b], new ceres::SubsetManifold(size, constant));
    }
  }
  for (int i = 0; i < P_; ++i) {
    if (!estimated_[i]) continue;
    if (std::isfinite(bounds_.lower_delta[i])) {
      problem_.SetParameterLowerBound(geometry_.data(), i,
                                      result.nominal_parameters[i] + bounds_.lower_delta[i]);
    }
    if (std::isfinite(bounds_.upper_delta[i])) {
      problem_.SetParameterUpperBound(geometry_.data(), i,
                                      result.nominal_parameters[i] + bounds_.upper_delta[i]);
    }
  }
  // The payload's mass is not negative. Unbounded, a fit whose measurements sit near backlash
  // switches can settle in a mirror basin the data do not rule out (a lander seed: -10.6 kg,
  // with a first moment to match).
  const int mass = PhysicalLayout{n_}.payload(0);
  if (estimated_[P_ + kFrameSize + kMarkerSize + mass]) {
    physics_[mass] = std::max(physics_[mass], 0.0);
    problem_.SetParameterLowerBound(physics_.data(), mass, 0.0);
    // With a finite payload_radius_m the centre of mass is bounded too (PayloadRadiusCost).
    if (std::isfinite(options_.payload_radius_m)) {
      problem_.AddResidualBlock(
          new PayloadRadiusCost(nphi_, mass, options_.payload_radius_m, kPayloadRadiusToleranceKgM),
          nullptr, physics_.data());
    }
  }
}

// Priors: one whitened linear residual block per parameter block.
void NonlinearProblem::AddPriors() {
  const Eigen::VectorXd prior_mean =
      PriorMean(result.nominal_parameters, frame_, marker_, options_.physics_prior_mean, nphi_);
  prior_sigma_ = options_.priors.enabled
                     ? PriorSigma(nominal_, set_, bounds_, options_.priors, nphi_)
                     : Eigen::VectorXd::Constant(total(), kInf);
  result.prior_stddev = prior_sigma_;
  if (!options_.priors.enabled) return;
  const int offsets[] = {0, P_, P_ + kFrameSize, P_ + kFrameSize + kMarkerSize, total()};
  for (int b = 0; b < 4; ++b) {
    const int size = offsets[b + 1] - offsets[b];
    std::vector<int> rows;
    for (int i = 0; i < size; ++i) {
      const int g = offsets[b] + i;
      if (estimated_[g] && std::isfinite(prior_sigma_[g]) && prior_sigma_[g] > 0) rows.push_back(i);
    }
    if (rows.empty()) continue;
    ceres::Matrix A = ceres::Matrix::Zero(static_cast<Eigen::Index>(rows.size()), size);
    for (size_t r = 0; r < rows.size(); ++r) {
      A(static_cast<Eigen::Index>(r), rows[r]) = 1.0 / prior_sigma_[offsets[b] + rows[r]];
    }
    const ceres::Vector mu = prior_mean.segment(offsets[b], size);
    problem_.AddResidualBlock(new ceres::NormalPrior(A, mu), nullptr, blocks_[b]);
  }
}

void NonlinearProblem::Solve() {
  CalibrationSummary& summary = result.summary;
  ceres::Solver::Options solver_options;
  solver_options.max_num_iterations = options_.max_iterations;
  solver_options.function_tolerance = options_.function_tolerance;
  solver_options.gradient_tolerance = options_.gradient_tolerance;
  solver_options.parameter_tolerance = options_.parameter_tolerance;
  solver_options.num_threads = 1;  // SharedModel is not thread-safe
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  using LS = NonlinearCalibrationOptions::LinearSolver;
  const bool sparse_available =
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE);
  sparse_ =
      options_.linear_solver == LS::kSparseNormalCholesky ||
      (options_.linear_solver == LS::kAuto &&
       static_cast<double>(num_residuals_) * summary.num_estimated > options_.sparse_threshold);
  sparse_ = sparse_ && sparse_available;
  solver_options.linear_solver_type = sparse_ ? ceres::SPARSE_NORMAL_CHOLESKY : ceres::DENSE_QR;
  if (sparse_) solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;

  if (summary.num_estimated > 0) {
    ceres::Solver::Summary ceres_summary;
    ceres::Solve(solver_options, &problem_, &ceres_summary);
    switch (ceres_summary.termination_type) {
      case ceres::CONVERGENCE:
        summary.termination_type = TerminationType::kConvergence;
        break;
      case ceres::NO_CONVERGENCE:
        summary.termination_type = TerminationType::kNoConvergence;
        break;
      default:
        summary.termination_type = TerminationType::kFailure;
    }
    summary.message =
        std::string(sparse_ ? "SPARSE_NORMAL_CHOLESKY" : "DENSE_QR") + ": " + ceres_summary.message;
    summary.iterations = static_cast<int>(ceres_summary.iterations.size()) - 1;
    summary.initial_cost = ceres_summary.initial_cost;
    summary.final_cost = ceres_summary.final_cost;
  } else {
    summary.termination_type = TerminationType::kConvergence;
    summary.message = "no parameter to estimate";
    double cost = 0;
    ceres::Problem::EvaluateOptions eval;
    problem_.Evaluate(eval, &cost, nullptr, nullptr, nullptr);
    summary.initial_cost = summary.final_cost = cost;
  }
}

void NonlinearProblem::Finish() {
  CalibrationSummary& summary = result.summary;
  if (summary.termination_type == TerminationType::kFailure) {
    geometry_ = result.nominal_parameters;  // same size: the block stays where Ceres saw it
  }
  result.parameters = geometry_;
  SetGeometricParameters(geometry_, set_, &result.model);
  result.X_meas_base = FrameFromVector(frame_);
  result.p_tool_marker = marker_;
  result.physics = physics_;
  result.compliance = physics_.head(n_);
  result.all_names = names_;
  result.all_values.resize(total());
  result.all_values << geometry_, Eigen::Map<const Eigen::VectorXd>(frame_, kFrameSize), marker_,
      physics_;
  result.covariance = PosteriorCovariance(costs_, blocks_, estimated_, prior_sigma_);
  result.stddev = result.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  // Each measurement predicted as it was taken: reached from the one before (the side of a
  // free play with no static load depends on it).
  const Eigen::VectorXd home = Eigen::VectorXd::Zero(n_);
  size_t index = 0;
  const ResidualStatistics stats =
      ComputeResidualStatistics(measurements_, [&](const Eigen::VectorXd& q) {
        const size_t k = index++;
        return result.PredictMeasurement(q, PreviousCommand(qs_, k, home));
      });
  summary.rms_position = stats.rms_position;
  summary.max_position = stats.max_position;
  summary.rms_rotation = stats.rms_rotation;
}

}  // namespace

NonlinearCalibrationResult CalibrateNonlinear(const RobotModel& nominal,
                                              const std::vector<Measurement>& measurements,
                                              const NonlinearCalibrationOptions& options) {
  NonlinearProblem problem(nominal, measurements, options);
  problem.Analyze();
  problem.SolveAndFinish();
  return std::move(problem.result);
}

IdentifiabilityReport AnalyzeCalibrationIdentifiability(
    const RobotModel& nominal, const std::vector<Measurement>& measurements,
    const NonlinearCalibrationOptions& options) {
  NonlinearProblem problem(nominal, measurements, options);
  problem.Analyze();
  return problem.result.summary.identifiability;
}

}  // namespace twincal::calib
