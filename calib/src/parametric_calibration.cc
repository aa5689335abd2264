// SPDX-License-Identifier: MIT
#include "twincal/calib/parametric_calibration.h"

#include <ceres/ceres.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "twincal/calib/bounded_least_squares.h"
#include "twincal/kinematics/pose.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::calib {

using kinematics::PoseError;
using kinematics::RobotModel;
using kinematics::RotationExp;
using kinematics::RotationLog;

const char* ToString(TerminationType type) {
  switch (type) {
    case TerminationType::kConvergence:
      return "CONVERGENCE";
    case TerminationType::kNoConvergence:
      return "NO_CONVERGENCE";
    case TerminationType::kFailure:
      return "FAILURE";
  }
  return "?";
}

std::string CalibrationSummary::BriefReport() const {
  std::ostringstream os;
  os << ToString(termination_type) << " after " << iterations << " iterations (" << message << "); "
     << num_measurements << " measurements, " << num_residuals << " residuals, " << num_estimated
     << " parameters estimated; cost " << initial_cost << " -> " << final_cost << "; RMS position "
     << rms_position << " m (max " << max_position << " m), rotation " << rms_rotation << " rad\n"
     << identifiability.Report();
  return os.str();
}

namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// Left Jacobian of SO(3): Exp(phi + d) = Exp(J_l(phi) d) Exp(phi) to first order.
Eigen::Matrix3d LeftJacobian(const Eigen::Vector3d& phi) {
  const double t = phi.norm();
  const Eigen::Matrix3d P = Skew(phi);
  if (t < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * P + P * P / 6.0;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(t)) / (t * t) * P +
         (t - std::sin(t)) / (t * t * t) * P * P;
}

Eigen::Matrix3d LeftJacobianInverse(const Eigen::Vector3d& phi) {
  const double t = phi.norm();
  const Eigen::Matrix3d P = Skew(phi);
  if (t < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * P + P * P / 12.0;
  return Eigen::Matrix3d::Identity() - 0.5 * P +
         (1 / (t * t) - (1 + std::cos(t)) / (2 * t * std::sin(t))) * P * P;
}

double PositionWeight(const Measurement& m) {
  return m.sigma_position > 0 ? 1.0 / m.sigma_position : 1.0;
}
double RotationWeight(const Measurement& m) {
  return m.sigma_rotation > 0 ? 1.0 / m.sigma_rotation : 1.0;
}
int NumResiduals(const Measurement& m) { return m.position_only ? 3 : 6; }

void CheckMeasurements(const RobotModel& model, const std::vector<Measurement>& measurements,
                       const char* who) {
  if (measurements.empty()) {
    throw std::invalid_argument(std::string(who) + ": no measurements");
  }
  for (size_t k = 0; k < measurements.size(); ++k) {
    const Measurement& m = measurements[k];
    if (m.q.size() != model.num_joints() || !m.q.allFinite() ||
        !m.X_meas_tool.matrix().allFinite() || m.sigma_position < 0 || m.sigma_rotation < 0) {
      std::ostringstream os;
      os << who << ": measurement " << k << ": expected " << model.num_joints()
         << " finite joint values, a finite pose and sigmas >= 0; got q of size " << m.q.size()
         << ", sigma_position " << m.sigma_position << ", sigma_rotation " << m.sigma_rotation;
      throw std::invalid_argument(os.str());
    }
  }
}

std::vector<bool> CheckMask(const std::vector<bool>& mask, int size, const char* who) {
  if (mask.empty()) return std::vector<bool>(size, true);
  if (static_cast<int>(mask.size()) != size) {
    std::ostringstream os;
    os << who << ": mask has " << mask.size() << " entries, the parameter vector " << size;
    throw std::invalid_argument(os.str());
  }
  return mask;
}

ParameterBounds CheckBounds(const ParameterBounds& bounds, int size, const char* who) {
  if (bounds.size() == 0 && bounds.upper_delta.size() == 0) return ParameterBounds::Unbounded(size);
  std::string error;
  if (bounds.size() != size || !bounds.IsValid(&error)) {
    std::ostringstream os;
    os << who << ": bounds for " << bounds.size() << " entries, the parameter vector has " << size
       << (error.empty() ? "" : "; " + error);
    throw std::invalid_argument(os.str());
  }
  return bounds;
}

// The whitened residual of one measurement (layout in the header) and the matrix T mapping a
// first-order perturbation [dp_tool (m); dtheta (rad)] of X_base_tool (base frame, at the
// tool origin) to the residual: dr = T * [dp; dtheta]. With `identification` the rotation rows
// are those at zero rotation error (no J_l^-1(phi) factor): the classical identification
// Jacobian, which depends on the poses and sensor set-up but not on the measured values.
struct ResidualAndMap {
  Eigen::VectorXd r;                                        // 3 or 6
  Eigen::Matrix<double, Eigen::Dynamic, 6> T;               // 3 or 6 rows
  Eigen::Vector3d phi = Eigen::Vector3d::Zero();            // unweighted rotation error
  Eigen::Vector3d p_meas_marker = Eigen::Vector3d::Zero();  // predicted
};

ResidualAndMap EvaluateResidual(const Measurement& m, const Eigen::Isometry3d& X_base_tool,
                                const Eigen::Isometry3d& X_meas_base,
                                const Eigen::Vector3d& p_tool_marker, bool identification = false) {
  ResidualAndMap out;
  const int k = NumResiduals(m);
  const double wp = PositionWeight(m), wr = RotationWeight(m);
  const Eigen::Matrix3d& R_mb = X_meas_base.linear();
  const Eigen::Matrix3d& R_bt = X_base_tool.linear();
  const Eigen::Vector3d p_base_marker = X_base_tool * p_tool_marker;
  out.p_meas_marker = X_meas_base * p_base_marker;
  out.r.resize(k);
  out.T.setZero(k, 6);
  out.r.head<3>() = wp * (out.p_meas_marker - m.X_meas_tool.translation());
  out.T.block<3, 3>(0, 0) = wp * R_mb;
  out.T.block<3, 3>(0, 3) = -wp * R_mb * Skew(R_bt * p_tool_marker);
  if (!m.position_only) {
    out.phi = RotationLog(R_mb * R_bt * m.X_meas_tool.linear().transpose());
    out.r.tail<3>() = wr * out.phi;
    out.T.block<3, 3>(3, 3) = identification
                                  ? Eigen::Matrix3d(wr * R_mb)
                                  : Eigen::Matrix3d(wr * LeftJacobianInverse(out.phi) * R_mb);
  }
  return out;
}

// Unweighted error statistics from a prediction function q -> X_meas_tool (marker position).
template <typename Predict>
ResidualStatistics Statistics(const std::vector<Measurement>& measurements, Predict predict) {
  ResidualStatistics s;
  double sp = 0, sr = 0;
  int nr = 0;
  for (const Measurement& m : measurements) {
    const Eigen::Isometry3d X = predict(m.q);
    const kinematics::Vector6d e = PoseError(X, m.X_meas_tool);
    const double ep = e.head<3>().norm();
    sp += ep * ep;
    s.max_position = std::max(s.max_position, ep);
    if (!m.position_only) {
      sr += e.tail<3>().squaredNorm();
      ++nr;
    }
  }
  s.rms_position = std::sqrt(sp / static_cast<double>(measurements.size()));
  s.rms_rotation = nr > 0 ? std::sqrt(sr / nr) : 0.0;
  return s;
}

std::vector<std::string> Subset(const std::vector<std::string>& names,
                                const std::vector<int>& idx) {
  std::vector<std::string> out;
  for (const int i : idx) out.push_back(names[i]);
  return out;
}

}  // namespace

ResidualStatistics ComputeResidualStatistics(const RobotModel& model,
                                             const std::vector<Measurement>& measurements,
                                             const Eigen::Isometry3d& X_meas_base,
                                             const Eigen::Vector3d& p_tool_marker) {
  CheckMeasurements(model, measurements, "ComputeResidualStatistics");
  return Statistics(measurements, [&](const Eigen::VectorXd& q) {
    Eigen::Isometry3d X = X_meas_base * model.ToolPose(q);
    X.translation() = X * p_tool_marker;
    return X;
  });
}

// ---- Linearized ------------------------------------------------------------------------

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

namespace {

// Stacked whitened residual r (sum 3 or 6 per measurement) and Jacobian dr/dp (all P columns)
// of `model` at its current parameters.
void Linearize(const RobotModel& model, ParameterSet set,
               const std::vector<Measurement>& measurements, const Eigen::Isometry3d& X_meas_base,
               const Eigen::Vector3d& p_tool_marker, Eigen::VectorXd* r, Eigen::MatrixXd* J,
               bool identification = false) {
  int rows = 0;
  for (const Measurement& m : measurements) rows += NumResiduals(m);
  r->resize(rows);
  if (J) J->resize(rows, NumGeometricParameters(model, set));
  int row = 0;
  for (const Measurement& m : measurements) {
    const ResidualAndMap e =
        EvaluateResidual(m, model.ToolPose(m.q), X_meas_base, p_tool_marker, identification);
    const int k = NumResiduals(m);
    r->segment(row, k) = e.r;
    if (J) J->middleRows(row, k) = e.T * GeometricParameterJacobian(model, set, m.q);
    row += k;
  }
}

}  // namespace

LinearCalibrationResult CalibrateLinearized(const RobotModel& nominal,
                                            const std::vector<Measurement>& measurements,
                                            const LinearCalibrationOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
  CheckMeasurements(nominal, measurements, "CalibrateLinearized");
  LinearCalibrationResult result;
  result.model = nominal;
  result.parameter_set = ResolveParameterSet(nominal, options.parameter_set);
  const ParameterSet set = result.parameter_set;
  const int P = NumGeometricParameters(nominal, set);
  result.parameter_names = GeometricParameterNames(nominal, set);
  result.nominal_parameters = GetGeometricParameters(nominal, set);
  result.parameters = result.nominal_parameters;
  const std::vector<bool> mask = CheckMask(options.mask, P, "CalibrateLinearized");
  const bool bounded = options.method == LinearCalibrationOptions::Method::kBounded;
  const ParameterBounds bounds = bounded ? CheckBounds(options.bounds, P, "CalibrateLinearized")
                                         : ParameterBounds::Unbounded(P);
  CalibrationSummary& summary = result.summary;
  summary.num_measurements = static_cast<int>(measurements.size());

  RobotModel& model = result.model;
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  Linearize(model, set, measurements, options.X_meas_base, options.p_tool_marker, &r, &J);
  summary.num_residuals = static_cast<int>(r.size());

  // Identifiability of the masked columns at the nominal (identification Jacobian).
  Eigen::MatrixXd J_id;
  {
    Eigen::VectorXd r_unused;
    Linearize(model, set, measurements, options.X_meas_base, options.p_tool_marker, &r_unused,
              &J_id, /*identification=*/true);
  }
  std::vector<int> masked;
  for (int i = 0; i < P; ++i) {
    if (mask[i]) masked.push_back(i);
  }
  Eigen::MatrixXd J_masked(J.rows(), static_cast<Eigen::Index>(masked.size()));
  for (size_t k = 0; k < masked.size(); ++k) J_masked.col(k) = J_id.col(masked[k]);
  summary.identifiability =
      AnalyzeIdentifiability(J_masked, summary.num_measurements,
                             Subset(result.parameter_names, masked), options.identifiability);
  std::vector<int> free;
  for (const int k : summary.identifiability.identifiable) free.push_back(masked[k]);
  for (int& k : summary.identifiability.unidentifiable) k = masked[k];
  for (int& k : summary.identifiability.identifiable) k = masked[k];
  summary.num_estimated = static_cast<int>(free.size());
  summary.estimated_names = Subset(result.parameter_names, free);

  double cost = 0.5 * r.squaredNorm();
  summary.initial_cost = cost;
  summary.termination_type = TerminationType::kNoConvergence;
  summary.message = "iteration limit reached";
  Eigen::VectorXd& p = result.parameters;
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
        const double delta = p[i] - result.nominal_parameters[i];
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
    Linearize(trial, set, measurements, options.X_meas_base, options.p_tool_marker, &r_new, &J_new);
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
  const ResidualStatistics stats =
      ComputeResidualStatistics(model, measurements, options.X_meas_base, options.p_tool_marker);
  summary.rms_position = stats.rms_position;
  summary.max_position = stats.max_position;
  summary.rms_rotation = stats.rms_rotation;
  return result;
}

// ---- Nonlinear -------------------------------------------------------------------------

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
  else if (!identifiability.IsValid(&sub))
    os << sub;
  if (os.str().empty()) return true;
  if (error) *error = "NonlinearCalibrationOptions: " + os.str();
  return false;
}

Eigen::VectorXd GravityTorques(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Vector3d& gravity_base) {
  std::vector<Eigen::Isometry3d> frames;
  model.FramePoses(q, &frames);
  const int n = model.num_joints();
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    const kinematics::Joint& joint = model.joints()[i];
    const Eigen::Vector3d z = frames[i + 1].linear() * joint.axis;
    const Eigen::Vector3d o = frames[i + 1].translation();
    for (int b = i + 1; b <= n; ++b) {
      const kinematics::Inertial& in = model.bodies()[b].inertial;
      const Eigen::Vector3d force = in.mass * gravity_base;
      if (joint.type == kinematics::JointType::kPrismatic) {
        tau[i] += z.dot(force);
      } else {
        const Eigen::Vector3d c = frames[b] * in.p_body_com;
        tau[i] += z.dot((c - o).cross(force));
      }
    }
  }
  return tau;
}

namespace {

// The geometric model shared by all residual blocks, updated when Ceres moves the parameter
// block (the solver runs single-threaded, so no lock is needed).
struct SharedModel {
  RobotModel model;
  ParameterSet set;
  Eigen::VectorXd params;

  void Update(const double* p) {
    const Eigen::Map<const Eigen::VectorXd> v(p, params.size());
    if (v == params) return;
    params = v;
    SetGeometricParameters(params, set, &model);
  }
};

constexpr int kFrameSize = 6;   // X_meas_base: [translation m; rotation vector rad]
constexpr int kMarkerSize = 3;  // p_tool_marker, m

Eigen::Isometry3d FrameFromVector(const double* x) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x[0], x[1], x[2]);
  X.linear() = RotationExp(Eigen::Vector3d(x[3], x[4], x[5]));
  return X;
}

// One measurement's residual with analytic Jacobians for the blocks
// [geometry (P), X_meas_base (6), p_tool_marker (3), compliance (n)].
class MeasurementCost final : public ceres::CostFunction {
 public:
  MeasurementCost(SharedModel* shared, const Measurement& m, Eigen::VectorXd tau)
      : shared_(shared), m_(m), tau_(std::move(tau)) {
    set_num_residuals(NumResiduals(m));
    *mutable_parameter_block_sizes() = {static_cast<int>(shared->params.size()), kFrameSize,
                                        kMarkerSize, static_cast<int>(m.q.size())};
  }

  /// Evaluate the identification Jacobian (EvaluateResidual) instead of the exact one.
  void set_identification(bool on) { identification_ = on; }

  bool Evaluate(const double* const* x, double* residuals, double** jacobians) const override {
    shared_->Update(x[0]);
    const RobotModel& model = shared_->model;
    const int P = static_cast<int>(shared_->params.size());
    const int n = static_cast<int>(m_.q.size());
    const int k = num_residuals();
    const Eigen::Isometry3d X_meas_base = FrameFromVector(x[1]);
    const Eigen::Vector3d p_tool_marker(x[2][0], x[2][1], x[2][2]);
    const Eigen::Map<const Eigen::VectorXd> c(x[3], n);
    const Eigen::VectorXd q_eff = m_.q + c.cwiseProduct(tau_);
    const Eigen::Isometry3d X_base_tool = model.ToolPose(q_eff);
    const ResidualAndMap e =
        EvaluateResidual(m_, X_base_tool, X_meas_base, p_tool_marker, identification_);
    Eigen::Map<Eigen::VectorXd>(residuals, k) = e.r;
    if (!jacobians) return true;
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    if (jacobians[0]) {
      Eigen::Map<RowMajor>(jacobians[0], k, P) =
          e.T * GeometricParameterJacobian(model, shared_->set, q_eff);
    }
    if (jacobians[1]) {
      Eigen::Map<RowMajor> J(jacobians[1], k, kFrameSize);
      J.setZero();
      const double wp = PositionWeight(m_), wr = RotationWeight(m_);
      const Eigen::Vector3d w(x[1][3], x[1][4], x[1][5]);
      const Eigen::Matrix3d Jl = LeftJacobian(w);
      const Eigen::Vector3d p_rotated = e.p_meas_marker - X_meas_base.translation();
      J.block<3, 3>(0, 0) = wp * Eigen::Matrix3d::Identity();
      J.block<3, 3>(0, 3) = -wp * Skew(p_rotated) * Jl;
      if (k == 6) {
        J.block<3, 3>(3, 3) = identification_
                                  ? Eigen::Matrix3d(wr * Jl)
                                  : Eigen::Matrix3d(wr * LeftJacobianInverse(e.phi) * Jl);
      }
    }
    if (jacobians[2]) {
      Eigen::Map<RowMajor> J(jacobians[2], k, kMarkerSize);
      J.setZero();
      J.topRows<3>() = PositionWeight(m_) * X_meas_base.linear() * X_base_tool.linear();
    }
    if (jacobians[3]) {
      Eigen::Map<RowMajor>(jacobians[3], k, n) =
          e.T * model.GeometricJacobian(q_eff) * tau_.asDiagonal();
    }
    return true;
  }

 private:
  SharedModel* shared_;
  Measurement m_;
  Eigen::VectorXd tau_;
  bool identification_ = false;
};

}  // namespace

Eigen::Isometry3d NonlinearCalibrationResult::PredictMeasurement(const Eigen::VectorXd& q) const {
  Eigen::VectorXd q_eff = q;
  if (compliance.size() == q.size() && !compliance.isZero(0)) {
    q_eff += compliance.cwiseProduct(GravityTorques(nominal, q, gravity_base));
  }
  Eigen::Isometry3d X = X_meas_base * model.ToolPose(q_eff);
  X.translation() = X * p_tool_marker;
  return X;
}

namespace {

NonlinearCalibrationResult CalibrateNonlinearImpl(const RobotModel& nominal,
                                                  const std::vector<Measurement>& measurements,
                                                  const NonlinearCalibrationOptions& options,
                                                  bool analyse_only) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
  CheckMeasurements(nominal, measurements, "CalibrateNonlinear");
  const int n = nominal.num_joints();
  NonlinearCalibrationResult result;
  result.model = nominal;
  result.nominal = nominal;
  result.parameter_set = ResolveParameterSet(nominal, options.parameter_set);
  const ParameterSet set = result.parameter_set;
  const int P = NumGeometricParameters(nominal, set);
  result.parameter_names = GeometricParameterNames(nominal, set);
  result.nominal_parameters = GetGeometricParameters(nominal, set);
  result.gravity_base = options.gravity_base;
  std::vector<bool> geometry_mask = CheckMask(options.mask, P, "CalibrateNonlinear");
  if (!options.estimate_encoder_offsets) {
    const std::vector<bool> offsets = EncoderOffsetEntries(nominal, set);
    for (int i = 0; i < P; ++i) geometry_mask[i] = geometry_mask[i] && !offsets[i];
  }
  const ParameterBounds bounds = CheckBounds(options.bounds, P, "CalibrateNonlinear");
  if (options.compliance_initial.size() != 0 && options.compliance_initial.size() != n) {
    throw std::invalid_argument("CalibrateNonlinear: compliance_initial has " +
                                std::to_string(options.compliance_initial.size()) +
                                " entries, expected " + std::to_string(n));
  }

  // Parameter blocks (owned here, Ceres works in place).
  Eigen::VectorXd geometry = result.nominal_parameters;
  double frame[kFrameSize];
  {
    const Eigen::Vector3d t = options.X_meas_base_initial.translation();
    const Eigen::Vector3d w = RotationLog(options.X_meas_base_initial.linear());
    for (int i = 0; i < 3; ++i) {
      frame[i] = t[i];
      frame[3 + i] = w[i];
    }
  }
  Eigen::Vector3d marker = options.p_tool_marker_initial;
  Eigen::VectorXd compliance = options.compliance_initial.size() == n ? options.compliance_initial
                                                                      : Eigen::VectorXd::Zero(n);

  // Names and candidate columns of the stacked Jacobian: [geometry, frame, marker, compliance].
  std::vector<std::string> names = result.parameter_names;
  for (const char* s : {"x", "y", "z", "rx", "ry", "rz"})
    names.push_back(std::string("X_meas_base.") + s);
  for (const char* s : {"x", "y", "z"}) names.push_back(std::string("p_tool_marker.") + s);
  for (const auto& j : nominal.joints()) names.push_back("compliance." + j.name);
  const int total = P + kFrameSize + kMarkerSize + n;
  std::vector<bool> candidate(total, false);
  for (int i = 0; i < P; ++i) candidate[i] = geometry_mask[i];
  for (int i = 0; i < kFrameSize; ++i) candidate[P + i] = options.estimate_X_meas_base;
  for (int i = 0; i < kMarkerSize; ++i)
    candidate[P + kFrameSize + i] = options.estimate_p_tool_marker;
  for (int i = 0; i < n; ++i)
    candidate[P + kFrameSize + kMarkerSize + i] = options.estimate_compliance;

  SharedModel shared{nominal, set,
                     Eigen::VectorXd::Constant(P, std::numeric_limits<double>::quiet_NaN())};
  ceres::Problem problem;
  std::vector<MeasurementCost*> costs;
  std::vector<double*> blocks = {geometry.data(), frame, marker.data(), compliance.data()};
  int num_residuals = 0;
  for (const Measurement& m : measurements) {
    Eigen::VectorXd tau = options.estimate_compliance || !compliance.isZero(0)
                              ? GravityTorques(nominal, m.q, options.gravity_base)
                              : Eigen::VectorXd::Zero(n);
    auto* cost = new MeasurementCost(&shared, m, std::move(tau));
    costs.push_back(cost);
    num_residuals += NumResiduals(m);
    ceres::LossFunction* loss =
        options.huber_delta > 0 ? new ceres::HuberLoss(options.huber_delta) : nullptr;
    problem.AddResidualBlock(cost, loss, blocks);
  }
  CalibrationSummary& summary = result.summary;
  summary.num_measurements = static_cast<int>(measurements.size());
  summary.num_residuals = num_residuals;

  // Identifiability of the candidate columns at the initial point.
  std::vector<int> cand_idx;
  for (int i = 0; i < total; ++i) {
    if (candidate[i]) cand_idx.push_back(i);
  }
  std::vector<bool> estimated(total, false);
  {
    Eigen::MatrixXd J_all(num_residuals, total);
    int row = 0;
    for (MeasurementCost* cost : costs) {
      const int k = cost->num_residuals();
      using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
      RowMajor J0(k, P), J1(k, kFrameSize), J2(k, kMarkerSize), J3(k, n);
      double* jac[] = {J0.data(), J1.data(), J2.data(), J3.data()};
      Eigen::VectorXd r(k);
      cost->set_identification(true);
      cost->Evaluate(blocks.data(), r.data(), jac);
      cost->set_identification(false);
      J_all.block(row, 0, k, P) = J0;
      J_all.block(row, P, k, kFrameSize) = J1;
      J_all.block(row, P + kFrameSize, k, kMarkerSize) = J2;
      J_all.block(row, P + kFrameSize + kMarkerSize, k, n) = J3;
      row += k;
    }
    Eigen::MatrixXd J_cand(num_residuals, static_cast<Eigen::Index>(cand_idx.size()));
    for (size_t k = 0; k < cand_idx.size(); ++k) J_cand.col(k) = J_all.col(cand_idx[k]);
    summary.identifiability = AnalyzeIdentifiability(
        J_cand, summary.num_measurements, Subset(names, cand_idx), options.identifiability);
    IdentifiabilityReport& id = summary.identifiability;
    for (int& k : id.identifiable) k = cand_idx[k];
    for (int& k : id.unidentifiable) k = cand_idx[k];
    if (options.hold_unidentifiable_fixed) {
      for (const int k : id.identifiable) estimated[k] = true;
    } else {
      for (const int k : cand_idx) estimated[k] = true;
    }
  }
  for (int i = 0; i < total; ++i) {
    if (estimated[i]) summary.estimated_names.push_back(names[i]);
  }
  summary.num_estimated = static_cast<int>(summary.estimated_names.size());
  if (analyse_only) return result;

  // Constant blocks and entries.
  const int offsets[] = {0, P, P + kFrameSize, P + kFrameSize + kMarkerSize, total};
  for (int b = 0; b < 4; ++b) {
    const int size = offsets[b + 1] - offsets[b];
    std::vector<int> constant;
    for (int i = 0; i < size; ++i) {
      if (!estimated[offsets[b] + i]) constant.push_back(i);
    }
    if (static_cast<int>(constant.size()) == size) {
      problem.SetParameterBlockConstant(blocks[b]);
    } else if (!constant.empty()) {
      problem.SetManifold(blocks[b], new ceres::SubsetManifold(size, constant));
    }
  }
  for (int i = 0; i < P; ++i) {
    if (!estimated[i]) continue;
    if (std::isfinite(bounds.lower_delta[i])) {
      problem.SetParameterLowerBound(geometry.data(), i,
                                     result.nominal_parameters[i] + bounds.lower_delta[i]);
    }
    if (std::isfinite(bounds.upper_delta[i])) {
      problem.SetParameterUpperBound(geometry.data(), i,
                                     result.nominal_parameters[i] + bounds.upper_delta[i]);
    }
  }

  ceres::Solver::Options solver_options;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.num_threads = 1;  // SharedModel is not thread-safe
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  using LS = NonlinearCalibrationOptions::LinearSolver;
  const bool sparse_available =
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE);
  bool sparse =
      options.linear_solver == LS::kSparseNormalCholesky ||
      (options.linear_solver == LS::kAuto &&
       static_cast<double>(num_residuals) * summary.num_estimated > options.sparse_threshold);
  sparse = sparse && sparse_available;
  solver_options.linear_solver_type = sparse ? ceres::SPARSE_NORMAL_CHOLESKY : ceres::DENSE_QR;
  if (sparse) solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;

  ceres::Solver::Summary ceres_summary;
  if (summary.num_estimated > 0) {
    ceres::Solve(solver_options, &problem, &ceres_summary);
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
        std::string(sparse ? "SPARSE_NORMAL_CHOLESKY" : "DENSE_QR") + ": " + ceres_summary.message;
    summary.iterations = static_cast<int>(ceres_summary.iterations.size()) - 1;
    summary.initial_cost = ceres_summary.initial_cost;
    summary.final_cost = ceres_summary.final_cost;
  } else {
    summary.termination_type = TerminationType::kConvergence;
    summary.message = "no parameter to estimate";
    double cost = 0;
    ceres::Problem::EvaluateOptions eval;
    problem.Evaluate(eval, &cost, nullptr, nullptr, nullptr);
    summary.initial_cost = summary.final_cost = cost;
  }

  if (summary.termination_type == TerminationType::kFailure) {
    geometry = result.nominal_parameters;
  }
  result.parameters = geometry;
  SetGeometricParameters(geometry, set, &result.model);
  result.X_meas_base = FrameFromVector(frame);
  result.p_tool_marker = marker;
  result.compliance = compliance;
  const ResidualStatistics stats = Statistics(
      measurements, [&](const Eigen::VectorXd& q) { return result.PredictMeasurement(q); });
  summary.rms_position = stats.rms_position;
  summary.max_position = stats.max_position;
  summary.rms_rotation = stats.rms_rotation;
  return result;
}

}  // namespace

NonlinearCalibrationResult CalibrateNonlinear(const RobotModel& nominal,
                                              const std::vector<Measurement>& measurements,
                                              const NonlinearCalibrationOptions& options) {
  return CalibrateNonlinearImpl(nominal, measurements, options, false);
}

IdentifiabilityReport AnalyzeCalibrationIdentifiability(
    const RobotModel& nominal, const std::vector<Measurement>& measurements,
    const NonlinearCalibrationOptions& options) {
  return CalibrateNonlinearImpl(nominal, measurements, options, true).summary.identifiability;
}

IdentifiabilityReport AnalyzeCalibrationIdentifiability(
    const RobotModel& nominal, const std::vector<Measurement>& measurements,
    const LinearCalibrationOptions& options) {
  LinearCalibrationOptions analyse = options;
  analyse.max_iterations = 1;
  analyse.method = LinearCalibrationOptions::Method::kPseudoInverse;
  return CalibrateLinearized(nominal, measurements, analyse).summary.identifiability;
}

// ---- Export ------------------------------------------------------------------------------

std::string ExportCalibratedUrdf(const RobotModel& calibrated) {
  return kinematics::ExportUrdf(calibrated);
}

void WriteCalibratedUrdf(const RobotModel& calibrated, const std::string& path) {
  std::ofstream out(path);
  out << ExportCalibratedUrdf(calibrated);
  out.close();
  if (!out) throw std::runtime_error("WriteCalibratedUrdf: cannot write '" + path + "'");
}

}  // namespace twincal::calib
