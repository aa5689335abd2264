// SPDX-License-Identifier: MIT
#include "twincal/calib/parametric_calibration.h"

#include <ceres/ceres.h>
#include <ceres/normal_prior.h>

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
// [geometry (P), X_meas_base (6), p_tool_marker (3), physics (4 n + 4)]. With link bending in
// play the geometry block is differentiated numerically (central differences of the deflected
// chain): the rigid chain's analytic parameter Jacobian misses the hinge rotations between
// joints; every other block is exact.
class MeasurementCost final : public ceres::CostFunction {
 public:
  MeasurementCost(SharedModel* shared, const BeamGeometry* beams, const Measurement& m,
                  PoseLoads loads, bool numeric_geometry)
      : shared_(shared),
        beams_(beams),
        m_(m),
        loads_(std::move(loads)),
        numeric_geometry_(numeric_geometry) {
    set_num_residuals(NumResiduals(m));
    *mutable_parameter_block_sizes() = {static_cast<int>(shared->params.size()), kFrameSize,
                                        kMarkerSize,
                                        PhysicalLayout{static_cast<int>(m.q.size())}.size()};
  }

  /// Evaluate the identification Jacobian (EvaluateResidual) instead of the exact one.
  void set_identification(bool on) { identification_ = on; }

  bool Evaluate(const double* const* x, double* residuals, double** jacobians) const override {
    shared_->Update(x[0]);
    const RobotModel& model = shared_->model;
    const int P = static_cast<int>(shared_->params.size());
    const int n = static_cast<int>(m_.q.size());
    const int nphi = PhysicalLayout{n}.size();
    const int k = num_residuals();
    const Eigen::Isometry3d X_meas_base = FrameFromVector(x[1]);
    const Eigen::Vector3d p_tool_marker(x[2][0], x[2][1], x[2][2]);
    const Eigen::Map<const Eigen::VectorXd> phi(x[3], nphi);
    const bool want_phi = jacobians && jacobians[3];
    Eigen::MatrixXd J_phi;
    Eigen::VectorXd q_eff;
    const Eigen::Isometry3d X_base_tool =
        PhysicalToolPose(model, *beams_, loads_, m_.q, phi, want_phi ? &J_phi : nullptr, &q_eff);
    const ResidualAndMap e =
        EvaluateResidual(m_, X_base_tool, X_meas_base, p_tool_marker, identification_);
    Eigen::Map<Eigen::VectorXd>(residuals, k) = e.r;
    if (!jacobians) return true;
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    if (jacobians[0]) {
      Eigen::Map<RowMajor>(jacobians[0], k, P) =
          e.T * (numeric_geometry_ ? NumericGeometryJacobian(x[0], phi)
                                   : GeometricParameterJacobian(model, shared_->set, q_eff));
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
    if (want_phi) Eigen::Map<RowMajor>(jacobians[3], k, nphi) = e.T * J_phi;
    return true;
  }

 private:
  // d PoseError(X(p + dp), X(p)) / dp of the deflected chain by central differences, 6 x P.
  Eigen::MatrixXd NumericGeometryJacobian(const double* p0,
                                          const Eigen::Ref<const Eigen::VectorXd>& phi) const {
    const int P = static_cast<int>(shared_->params.size());
    constexpr double kStep = 1e-7;  // m or rad: truncation ~1e-14, rounding ~1e-9 relative
    Eigen::VectorXd p = Eigen::Map<const Eigen::VectorXd>(p0, P);
    Eigen::MatrixXd J(6, P);
    for (int i = 0; i < P; ++i) {
      const double v = p[i];
      p[i] = v + kStep;
      shared_->Update(p.data());
      const Eigen::Isometry3d Xp = PhysicalToolPose(shared_->model, *beams_, loads_, m_.q, phi);
      p[i] = v - kStep;
      shared_->Update(p.data());
      const Eigen::Isometry3d Xm = PhysicalToolPose(shared_->model, *beams_, loads_, m_.q, phi);
      p[i] = v;
      J.col(i) = PoseError(Xp, Xm) / (2 * kStep);
    }
    shared_->Update(p0);
    return J;
  }

  SharedModel* shared_;
  const BeamGeometry* beams_;
  Measurement m_;
  PoseLoads loads_;
  bool numeric_geometry_ = false;
  bool identification_ = false;
};

}  // namespace

MeasurementResidual EvaluateMeasurementResidual(
    const RobotModel& nominal, ParameterSet set, const Measurement& m,
    const Eigen::VectorXd* q_previous, const Eigen::VectorXd& geometry,
    const Eigen::Matrix<double, 6, 1>& frame, const Eigen::Vector3d& marker,
    const Eigen::VectorXd& physics, const Eigen::Vector3d& gravity_base, bool numeric_geometry) {
  const ParameterSet resolved = ResolveParameterSet(nominal, set);
  const int P = NumGeometricParameters(nominal, resolved);
  const int n = nominal.num_joints();
  const int nphi = PhysicalLayout{n}.size();
  if (geometry.size() != P || physics.size() != nphi || m.q.size() != n) {
    throw std::invalid_argument("EvaluateMeasurementResidual: block sizes do not fit the model");
  }
  const BeamGeometry beams = BeamGeometry::Of(nominal);
  SharedModel shared{nominal, resolved,
                     Eigen::VectorXd::Constant(P, std::numeric_limits<double>::quiet_NaN())};
  MeasurementCost cost(&shared, &beams, m,
                       ComputeLoads(nominal, beams, m.q, gravity_base, q_previous),
                       numeric_geometry);
  const int k = cost.num_residuals();
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajor J0(k, P), J1(k, kFrameSize), J2(k, kMarkerSize), J3(k, nphi);
  double* jac[] = {J0.data(), J1.data(), J2.data(), J3.data()};
  const double* x[] = {geometry.data(), frame.data(), marker.data(), physics.data()};
  MeasurementResidual out;
  out.r.resize(k);
  cost.Evaluate(x, out.r.data(), jac);
  out.J_geometry = J0;
  out.J_frame = J1;
  out.J_marker = J2;
  out.J_physics = J3;
  return out;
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

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Prior means of [geometry, X_meas_base, p_tool_marker, physics]: the nominal geometry, the
// initial frame and marker, zero physical terms or the given mean.
Eigen::VectorXd PriorMean(const Eigen::VectorXd& nominal_geometry, const double* frame,
                          const Eigen::Vector3d& marker, const Eigen::VectorXd& physics_mean,
                          int nphi) {
  Eigen::VectorXd mu(nominal_geometry.size() + kFrameSize + kMarkerSize + nphi);
  mu << nominal_geometry, Eigen::Map<const Eigen::VectorXd>(frame, kFrameSize), marker,
      physics_mean.size() == nphi ? physics_mean : Eigen::VectorXd::Zero(nphi);
  return mu;
}

// Prior standard deviations (NonlinearCalibrationOptions::PriorOptions).
Eigen::VectorXd PriorSigma(const RobotModel& nominal, ParameterSet set,
                           const ParameterBounds& solver_bounds,
                           const NonlinearCalibrationOptions::PriorOptions& o, int nphi) {
  const int P = NumGeometricParameters(nominal, set);
  const int n = nominal.num_joints();
  Eigen::VectorXd sigma(P + kFrameSize + kMarkerSize + nphi);
  if (o.geometry_sigma.size() == P) {
    sigma.head(P) = o.geometry_sigma;
  } else {
    const ParameterBounds& b = o.bounds.size() == P ? o.bounds : solver_bounds;
    const std::vector<std::string> names = GeometricParameterNames(nominal, set);
    const std::vector<bool> offsets = EncoderOffsetEntries(nominal, set);
    for (int i = 0; i < P; ++i) {
      const double width = b.size() == P ? b.upper_delta[i] - b.lower_delta[i] : kInf;
      if (std::isfinite(width)) {
        sigma[i] = width / std::sqrt(12.0);  // uniform on [lo, hi]; +-b gives b / sqrt(3)
        continue;
      }
      const std::string suffix = names[i].substr(names[i].rfind('.') + 1);
      const bool length =
          suffix == "d" || suffix == "a" || suffix == "x" || suffix == "y" || suffix == "z";
      sigma[i] = offsets[i] ? o.encoder_offset_rad : length ? o.length_m : o.angle_rad;
    }
  }
  sigma.segment<3>(P).setConstant(o.tracker_position_m);
  sigma.segment<3>(P + 3).setConstant(o.tracker_rotation_rad);
  sigma.segment<3>(P + kFrameSize).setConstant(o.marker_m);
  const PhysicalLayout lay{n};
  Eigen::VectorXd phys(nphi);
  for (int i = 0; i < n; ++i) {
    phys[lay.joint_compliance(i)] = o.compliance;
    phys[lay.bending(i, 0)] = phys[lay.bending(i, 1)] = o.compliance;
    phys[lay.backlash(i)] = o.backlash_rad;
  }
  phys[lay.payload(0)] = o.payload_mass_kg;
  for (int k = 1; k < 4; ++k) phys[lay.payload(k)] = o.payload_moment_kgm;
  sigma.tail(nphi) = phys;
  return sigma;
}

// Gauss-Newton posterior covariance over the estimated entries at the current blocks:
// (sum_k J_k^T J_k + diag(1 / sigma^2))^-1 with whitened J_k; zero rows and columns for the
// fixed entries.
Eigen::MatrixXd PosteriorCovariance(const std::vector<MeasurementCost*>& costs,
                                    const std::vector<double*>& blocks,
                                    const std::vector<bool>& estimated,
                                    const Eigen::VectorXd& prior_sigma, int P, int nphi) {
  const int total = static_cast<int>(estimated.size());
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(total, total);
  for (MeasurementCost* cost : costs) {
    const int k = cost->num_residuals();
    RowMajor J0(k, P), J1(k, kFrameSize), J2(k, kMarkerSize), J3(k, nphi);
    double* jac[] = {J0.data(), J1.data(), J2.data(), J3.data()};
    Eigen::VectorXd r(k);
    cost->Evaluate(blocks.data(), r.data(), jac);
    Eigen::MatrixXd J(k, total);
    J << J0, J1, J2, J3;
    H.noalias() += J.transpose() * J;
  }
  std::vector<int> idx;
  for (int i = 0; i < total; ++i) {
    if (estimated[i]) idx.push_back(i);
  }
  const Eigen::Index m = static_cast<Eigen::Index>(idx.size());
  Eigen::MatrixXd Hs(m, m);
  for (Eigen::Index a = 0; a < m; ++a) {
    for (Eigen::Index b = 0; b < m; ++b) Hs(a, b) = H(idx[a], idx[b]);
    const double s = prior_sigma[idx[a]];
    if (std::isfinite(s) && s > 0) Hs(a, a) += 1.0 / (s * s);
  }
  const Eigen::MatrixXd Cs = Hs.completeOrthogonalDecomposition().pseudoInverse();
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(total, total);
  for (Eigen::Index a = 0; a < m; ++a) {
    for (Eigen::Index b = 0; b < m; ++b) C(idx[a], idx[b]) = Cs(a, b);
  }
  return C;
}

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
  result.load_model = options.load_model ? *options.load_model : nominal;
  if (result.load_model.num_joints() != nominal.num_joints())
    throw std::invalid_argument("CalibrateNonlinear: load_model has " +
                                std::to_string(result.load_model.num_joints()) +
                                " joints, the nominal " + std::to_string(nominal.num_joints()));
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
  const PhysicalLayout lay{n};
  const int nphi = lay.size();
  auto check_size = [](const Eigen::VectorXd& v, int size, const char* what) {
    if (v.size() != 0 && v.size() != size) {
      throw std::invalid_argument(std::string("CalibrateNonlinear: ") + what + " has " +
                                  std::to_string(v.size()) + " entries, expected " +
                                  std::to_string(size));
    }
  };
  check_size(options.compliance_initial, n, "compliance_initial");
  check_size(options.physics_initial, nphi, "physics_initial");
  check_size(options.physics_prior_mean, nphi, "physics_prior_mean");
  check_size(options.geometry_initial, P, "geometry_initial");
  check_size(options.priors.geometry_sigma, P, "priors.geometry_sigma");
  PhysicalTerms terms = options.physics;
  terms.joint_compliance = terms.joint_compliance || options.estimate_compliance;
  result.beams = BeamGeometry::Of(result.load_model);

  // Parameter blocks (owned here, Ceres works in place).
  Eigen::VectorXd geometry =
      options.geometry_initial.size() == P ? options.geometry_initial : result.nominal_parameters;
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
  Eigen::VectorXd physics = Eigen::VectorXd::Zero(nphi);
  if (options.physics_initial.size() == nphi) {
    physics = options.physics_initial;
  } else if (options.compliance_initial.size() == n) {
    physics.head(n) = options.compliance_initial;
  }

  // Names and candidate columns of the stacked Jacobian: [geometry, frame, marker, compliance].
  std::vector<std::string> names = result.parameter_names;
  for (const char* s : {"x", "y", "z", "rx", "ry", "rz"})
    names.push_back(std::string("X_meas_base.") + s);
  for (const char* s : {"x", "y", "z"}) names.push_back(std::string("p_tool_marker.") + s);
  for (const std::string& name : PhysicalParameterNames(nominal)) names.push_back(name);
  const int total = P + kFrameSize + kMarkerSize + nphi;
  const std::vector<bool> physics_mask = PhysicalParameterMask(nominal, terms);
  std::vector<bool> candidate(total, false);
  for (int i = 0; i < P; ++i) candidate[i] = geometry_mask[i];
  for (int i = 0; i < kFrameSize; ++i) candidate[P + i] = options.estimate_X_meas_base;
  for (int i = 0; i < kMarkerSize; ++i)
    candidate[P + kFrameSize + i] = options.estimate_p_tool_marker;
  for (int i = 0; i < nphi; ++i) candidate[P + kFrameSize + kMarkerSize + i] = physics_mask[i];

  SharedModel shared{nominal, set,
                     Eigen::VectorXd::Constant(P, std::numeric_limits<double>::quiet_NaN())};
  ceres::Problem problem;
  std::vector<MeasurementCost*> costs;
  std::vector<double*> blocks = {geometry.data(), frame, marker.data(), physics.data()};
  // Loads in the measurements' order (the last-move side of unloaded joints).
  std::vector<Eigen::VectorXd> qs;
  for (const Measurement& m : measurements) qs.push_back(m.q);
  std::vector<PoseLoads> loads =
      ComputeSequenceLoads(result.load_model, qs, options.gravity_base, &nominal);
  bool numeric_geometry = terms.link_bending;
  for (int i = 0; i < n; ++i) {
    numeric_geometry =
        numeric_geometry || physics[lay.bending(i, 0)] != 0.0 || physics[lay.bending(i, 1)] != 0.0;
  }
  int num_residuals = 0;
  for (size_t k = 0; k < measurements.size(); ++k) {
    const Measurement& m = measurements[k];
    auto* cost =
        new MeasurementCost(&shared, &result.beams, m, std::move(loads[k]), numeric_geometry);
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
      RowMajor J0(k, P), J1(k, kFrameSize), J2(k, kMarkerSize), J3(k, nphi);
      double* jac[] = {J0.data(), J1.data(), J2.data(), J3.data()};
      Eigen::VectorXd r(k);
      cost->set_identification(true);
      cost->Evaluate(blocks.data(), r.data(), jac);
      cost->set_identification(false);
      J_all.block(row, 0, k, P) = J0;
      J_all.block(row, P, k, kFrameSize) = J1;
      J_all.block(row, P + kFrameSize, k, kMarkerSize) = J2;
      J_all.block(row, P + kFrameSize + kMarkerSize, k, nphi) = J3;
      row += k;
    }
    Eigen::MatrixXd J_cand(num_residuals, static_cast<Eigen::Index>(cand_idx.size()));
    for (size_t k = 0; k < cand_idx.size(); ++k) J_cand.col(k) = J_all.col(cand_idx[k]);
    summary.identifiability = AnalyzeIdentifiability(
        J_cand, summary.num_measurements, Subset(names, cand_idx), options.identifiability);
    IdentifiabilityReport& id = summary.identifiability;
    for (int& k : id.identifiable) k = cand_idx[k];
    for (int& k : id.unidentifiable) k = cand_idx[k];
    if (options.hold_unidentifiable_fixed && !options.priors.enabled) {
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

  // Priors: one whitened linear residual block per parameter block.
  const Eigen::VectorXd prior_mean =
      PriorMean(result.nominal_parameters, frame, marker, options.physics_prior_mean, nphi);
  const Eigen::VectorXd prior_sigma = options.priors.enabled
                                          ? PriorSigma(nominal, set, bounds, options.priors, nphi)
                                          : Eigen::VectorXd::Constant(total, kInf);
  if (options.priors.enabled) {
    for (int b = 0; b < 4; ++b) {
      const int size = offsets[b + 1] - offsets[b];
      std::vector<int> rows;
      for (int i = 0; i < size; ++i) {
        const int g = offsets[b] + i;
        if (estimated[g] && std::isfinite(prior_sigma[g]) && prior_sigma[g] > 0) rows.push_back(i);
      }
      if (rows.empty()) continue;
      ceres::Matrix A = ceres::Matrix::Zero(static_cast<Eigen::Index>(rows.size()), size);
      for (size_t r = 0; r < rows.size(); ++r) {
        A(static_cast<Eigen::Index>(r), rows[r]) = 1.0 / prior_sigma[offsets[b] + rows[r]];
      }
      const ceres::Vector mu = prior_mean.segment(offsets[b], size);
      problem.AddResidualBlock(new ceres::NormalPrior(A, mu), nullptr, blocks[b]);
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
  result.physics = physics;
  result.compliance = physics.head(n);
  result.all_names = names;
  result.all_values.resize(total);
  result.all_values << geometry, Eigen::Map<const Eigen::VectorXd>(frame, kFrameSize), marker,
      physics;
  result.covariance = PosteriorCovariance(costs, blocks, estimated, prior_sigma, P, nphi);
  result.stddev = result.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  // Each measurement predicted as it was taken: reached from the one before (the side of a
  // free play with no static load depends on it).
  const Eigen::VectorXd home = Eigen::VectorXd::Zero(n);
  size_t index = 0;
  const ResidualStatistics stats = Statistics(measurements, [&](const Eigen::VectorXd& q) {
    const size_t k = index++;
    return result.PredictMeasurement(q, PreviousCommand(qs, k, home));
  });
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

std::string ExportCalibratedUrdf(const RobotModel& calibrated, const std::string& comment) {
  std::string urdf = ExportCalibratedUrdf(calibrated);
  if (comment.empty()) return urdf;
  std::string safe = comment;  // "--" may not appear inside an XML comment
  for (size_t k; (k = safe.find("--")) != std::string::npos;) safe.replace(k, 2, "- ");
  const size_t at =
      urdf.rfind("?>", urdf.find('\n')) != std::string::npos ? urdf.find('\n') + 1 : 0;
  urdf.insert(at, "<!-- " + safe + " -->\n");
  return urdf;
}

std::string UncarriedTerms(const NonlinearCalibrationResult& e) {
  if (e.physics.size() == 0 || e.physics.isZero(0)) return "";
  std::ostringstream os;
  os << "twincal: this URDF carries the calibrated geometry only; the calibration also "
        "estimated physical terms a URDF cannot carry (the model file has them):";
  const std::vector<std::string> names = PhysicalParameterNames(e.nominal);
  for (Eigen::Index i = 0; i < e.physics.size(); ++i) {
    if (e.physics[i] != 0.0) os << " " << names[i] << "=" << e.physics[i];
  }
  os << " (SI units: rad/(N m), kg, kg m, rad)";
  return os.str();
}

void WriteCalibratedUrdf(const RobotModel& calibrated, const std::string& path) {
  std::ofstream out(path);
  out << ExportCalibratedUrdf(calibrated);
  out.close();
  if (!out) throw std::runtime_error("WriteCalibratedUrdf: cannot write '" + path + "'");
}

}  // namespace twincal::calib
