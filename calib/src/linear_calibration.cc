// SPDX-License-Identifier: MIT
#include "twincal/calib/linear_calibration.h"

#include <Eigen/QR>
#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "calibration_checks.h"
#include "twincal/calib/bounded_least_squares.h"
#include "twincal/calib/measurement_residual.h"

namespace twincal::calib {

using kinematics::RobotModel;

bool LinearCalibrationOptions::IsValid(std::string* error) const {
  std::ostringstream os;
  std::string sub;
  if (max_iterations < 1)
    os << "max_iterations must be >= 1, got " << max_iterations;
  else if (!(step_tolerance >= 0) || !(function_tolerance >= 0))
    os << "tolerances must be >= 0, got step " << step_tolerance << ", function "
       << function_tolerance;
  else if (!identifiability.IsValid(&sub))
    os << sub;
  if (os.str().empty()) return true;
  if (error) *error = "LinearCalibrationOptions: " + os.str();
  return false;
}

void LinearizeMeasurements(const RobotModel& model, ParameterSet set,
                           const std::vector<Measurement>& measurements,
                           const Eigen::Isometry3d& X_meas_base,
                           const Eigen::Vector3d& p_tool_marker, Eigen::VectorXd* r,
                           Eigen::MatrixXd* J, bool identification) {
  int rows = 0;
  for (const Measurement& m : measurements) rows += NumResiduals(m);
  r->resize(rows);
  if (J) J->resize(rows, NumGeometricParameters(model, set));
  int row = 0;
  for (const Measurement& m : measurements) {
    const PoseResidual e =
        EvaluatePoseResidual(m, model.ToolPose(m.q), X_meas_base, p_tool_marker, identification);
    const int k = NumResiduals(m);
    r->segment(row, k) = e.r;
    if (J) J->middleRows(row, k) = e.T * GeometricParameterJacobian(model, set, m.q);
    row += k;
  }
}

namespace {

// Identifiability of the masked columns at the nominal (identification Jacobian) into
// summary; returns the entries to estimate (masked and identifiable).
std::vector<int> AnalyzeMasked(const RobotModel& model, ParameterSet set,
                               const std::vector<Measurement>& measurements,
                               const LinearCalibrationOptions& options,
                               const std::vector<bool>& mask, const std::vector<std::string>& names,
                               Eigen::Index rows, CalibrationSummary* summary) {
  Eigen::MatrixXd J_id;
  {
    Eigen::VectorXd r_unused;
    LinearizeMeasurements(model, set, measurements, options.X_meas_base, options.p_tool_marker,
                          &r_unused, &J_id, /*identification=*/true);
  }
  const int P = static_cast<int>(mask.size());
  std::vector<int> masked;
  for (int i = 0; i < P; ++i) {
    if (mask[i]) masked.push_back(i);
  }
  Eigen::MatrixXd J_masked(rows, static_cast<Eigen::Index>(masked.size()));
  for (size_t k = 0; k < masked.size(); ++k) J_masked.col(k) = J_id.col(masked[k]);
  summary->identifiability =
      AnalyzeIdentifiability(J_masked, summary->num_measurements, internal::Subset(names, masked),
                             options.identifiability);
  std::vector<int> free;
  for (const int k : summary->identifiability.identifiable) free.push_back(masked[k]);
  for (int& k : summary->identifiability.unidentifiable) k = masked[k];
  for (int& k : summary->identifiability.identifiable) k = masked[k];
  summary->num_estimated = static_cast<int>(free.size());
  summary->estimated_names = internal::Subset(names, free);
  return free;
}

// The iterations from result->model with residual r and Jacobian J at it (moved from).
void Iterate(ParameterSet set, const std::vector<Measurement>& measurements,
             const LinearCalibrationOptions& options, const ParameterBounds& bounds, bool bounded,
             const std::vector<int>& free, Eigen::VectorXd r, Eigen::MatrixXd J,
             LinearCalibrationResult* result) {
  CalibrationSummary& summary = result->summary;
  RobotModel& model = result->model;
  double cost = 0.5 * r.squaredNorm();
  summary.initial_cost = cost;
  summary.termination_type = TerminationType::kNoConvergence;
  summary.message = "iteration limit reached";
  Eigen::VectorXd& p = result->parameters;
  const Eigen::Index nf = static_cast<Eigen::Index>(free.size());
  if (nf == 0) {
    summary.termination_type = TerminationType::kConvergence;
    summary.message = "no parameter to estimate";
  }
  for (int iter = 0; iter < options.max_iterations && nf > 0; ++iter) {
    Eigen::MatrixXd A(J.rows(), nf);
    for (Eigen::Index k = 0; k < nf; ++k) A.col(k) = J.col(free[k]);
    Eigen::VectorXd dp_free;
    if (bounded) {
      Eigen::VectorXd lo(nf), hi(nf);
      for (Eigen::Index k = 0; k < nf; ++k) {
        const int i = free[k];
        const double delta = p[i] - result->nominal_parameters[i];
        lo[k] = std::min(0.0, bounds.lower_delta[i] - delta);
        hi[k] = std::max(0.0, bounds.upper_delta[i] - delta);
      }
      dp_free = SolveBoundedLeastSquares(A, -r, lo, hi).x;
    } else {
      dp_free = A.completeOrthogonalDecomposition().solve(-r);
    }
    Eigen::VectorXd p_new = p;
    for (Eigen::Index k = 0; k < nf; ++k) p_new[free[k]] += dp_free[k];
    RobotModel trial = model;
    SetGeometricParameters(p_new, set, &trial);
    Eigen::VectorXd r_new;
    Eigen::MatrixXd J_new;
    LinearizeMeasurements(trial, set, measurements, options.X_meas_base, options.p_tool_marker,
                          &r_new, &J_new);
    const double cost_new = 0.5 * r_new.squaredNorm();
    if (!(cost_new <= cost)) {
      summary.termination_type = TerminationType::kConvergence;
      summary.message = "the cost stopped decreasing (last step undone)";
      break;
    }
    summary.iterations = iter + 1;
    const double decrease = cost - cost_new;
    p = p_new;
    model = std::move(trial);
    r = std::move(r_new);
    J = std::move(J_new);
    cost = cost_new;
    if (dp_free.lpNorm<Eigen::Infinity>() <= options.step_tolerance) {
      summary.termination_type = TerminationType::kConvergence;
      summary.message = "step below step_tolerance";
      break;
    }
    if (decrease <= options.function_tolerance * (cost + decrease)) {
      summary.termination_type = TerminationType::kConvergence;
      summary.message = "relative cost decrease below function_tolerance";
      break;
    }
  }
  summary.final_cost = cost;
}

}  // namespace

LinearCalibrationResult CalibrateLinearized(const RobotModel& nominal,
                                            const std::vector<Measurement>& measurements,
                                            const LinearCalibrationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
  internal::CheckMeasurements(nominal, measurements, "CalibrateLinearized");
  LinearCalibrationResult result;
  result.model = nominal;
  result.parameter_set = ResolveParameterSet(nominal, options.parameter_set);
  const ParameterSet set = result.parameter_set;
  const int P = NumGeometricParameters(nominal, set);
  result.parameter_names = GeometricParameterNames(nominal, set);
  result.nominal_parameters = GetGeometricParameters(nominal, set);
  result.parameters = result.nominal_parameters;
  const std::vector<bool> mask = internal::CheckMask(options.mask, P, "CalibrateLinearized");
  const bool bounded = options.method == LinearCalibrationOptions::Method::kBounded;
  const ParameterBounds bounds =
      bounded ? internal::CheckBounds(options.bounds, P, "CalibrateLinearized")
              : ParameterBounds::Unbounded(P);
  CalibrationSummary& summary = result.summary;
  summary.num_measurements = static_cast<int>(measurements.size());

  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  LinearizeMeasurements(result.model, set, measurements, options.X_meas_base, options.p_tool_marker,
                        &r, &J);
  summary.num_residuals = static_cast<int>(r.size());
  const std::vector<int> free = AnalyzeMasked(result.model, set, measurements, options, mask,
                                              result.parameter_names, J.rows(), &summary);
  Iterate(set, measurements, options, bounds, bounded, free, std::move(r), std::move(J), &result);
  const ResidualStatistics stats = ComputeResidualStatistics(
      result.model, measurements, options.X_meas_base, options.p_tool_marker);
  summary.rms_position = stats.rms_position;
  summary.max_position = stats.max_position;
  summary.rms_rotation = stats.rms_rotation;
  return result;
}

IdentifiabilityReport AnalyzeCalibrationIdentifiability(
    const RobotModel& nominal, const std::vector<Measurement>& measurements,
    const LinearCalibrationOptions& options) {
  LinearCalibrationOptions analyse = options;
  analyse.max_iterations = 1;
  analyse.method = LinearCalibrationOptions::Method::kPseudoInverse;
  return CalibrateLinearized(nominal, measurements, analyse).summary.identifiability;
}

}  // namespace twincal::calib
