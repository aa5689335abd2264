// SPDX-License-Identifier: MIT
#include "twincal/calib/measurement_cost.h"

#include <limits>

#include "measurement_cost_internal.h"
#include "twincal/kinematics/check.h"
#include "twincal/calib/measurement_residual.h"
#include "twincal/kinematics/pose.h"
#include "twincal/kinematics/so3.h"

namespace twincal::calib {
namespace internal {

using kinematics::RobotModel;

Eigen::Isometry3d FrameFromVector(const double* x) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x[0], x[1], x[2]);
  X.linear() = kinematics::RotationExp(Eigen::Vector3d(x[3], x[4], x[5]));
  return X;
}

void FrameToVector(const Eigen::Isometry3d& X, double* x) {
  const Eigen::Vector3d t = X.translation();
  const Eigen::Vector3d w = kinematics::RotationLog(X.linear());
  for (int i = 0; i < 3; ++i) {
    x[i] = t[i];
    x[3 + i] = w[i];
  }
}

SharedModel SharedModel::Unset(const RobotModel& model, ParameterSet set) {
  const int P = NumGeometricParameters(model, set);
  return SharedModel{model, set,
                     Eigen::VectorXd::Constant(P, std::numeric_limits<double>::quiet_NaN())};
}

void SharedModel::Update(const double* p) {
  const Eigen::Map<const Eigen::VectorXd> v(p, params.size());
  if (v == params) return;
  params = v;
  SetGeometricParameters(params, set, &model);
}

MeasurementCost::MeasurementCost(SharedModel* shared, const BeamGeometry* beams,
                                 const Measurement& m, PoseLoads loads)
    : shared_(shared), beams_(beams), m_(m), loads_(std::move(loads)) {
  set_num_residuals(NumResiduals(m));
  *mutable_parameter_block_sizes() = {static_cast<int>(shared->params.size()), kFrameSize,
                                      kMarkerSize,
                                      PhysicalLayout{static_cast<int>(m.q.size())}.size()};
}

bool MeasurementCost::Evaluate(const double* const* x, double* residuals,
                               double** jacobians) const {
  using kinematics::Skew;
  using kinematics::SO3LeftJacobian;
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
  std::vector<Eigen::Isometry3d> X_deflection;
  const Eigen::Isometry3d X_base_tool = PhysicalToolPose(
      model, *beams_, loads_, m_.q, phi, want_phi ? &J_phi : nullptr, &q_eff, &X_deflection);
  const PoseResidual e =
      EvaluatePoseResidual(m_, X_base_tool, X_meas_base, p_tool_marker, identification_);
  Eigen::Map<Eigen::VectorXd>(residuals, k) = e.r;
  if (!jacobians) return true;
  if (jacobians[0]) {
    // Loads and q_eff are held: the deflections are constants of the geometry.
    Eigen::Map<RowMajorMatrix>(jacobians[0], k, P) =
        e.T * GeometricParameterJacobian(model, shared_->set, q_eff, X_deflection);
  }
  if (jacobians[1]) {
    Eigen::Map<RowMajorMatrix> J(jacobians[1], k, kFrameSize);
    J.setZero();
    const double wp = PositionWeight(m_), wr = RotationWeight(m_);
    const Eigen::Vector3d w(x[1][3], x[1][4], x[1][5]);
    const Eigen::Matrix3d Jl = SO3LeftJacobian(w);
    const Eigen::Vector3d p_rotated = e.p_meas_marker - X_meas_base.translation();
    J.block<3, 3>(0, 0) = wp * Eigen::Matrix3d::Identity();
    J.block<3, 3>(0, 3) = -wp * Skew(p_rotated) * Jl;
    if (k == 6) {
      J.block<3, 3>(3, 3) =
          identification_ ? Eigen::Matrix3d(wr * Jl)
                          : Eigen::Matrix3d(wr * kinematics::SO3LeftJacobianInverse(e.phi) * Jl);
    }
  }
  if (jacobians[2]) {
    Eigen::Map<RowMajorMatrix> J(jacobians[2], k, kMarkerSize);
    J.setZero();
    J.topRows<3>() = PositionWeight(m_) * X_meas_base.linear() * X_base_tool.linear();
  }
  if (want_phi) Eigen::Map<RowMajorMatrix>(jacobians[3], k, nphi) = e.T * J_phi;
  return true;
}

RowMajorMatrix MeasurementCost::EvaluateStacked(const double* const* x, Eigen::VectorXd* r) const {
  const int k = num_residuals();
  const int P = static_cast<int>(shared_->params.size());
  const int nphi = PhysicalLayout{static_cast<int>(m_.q.size())}.size();
  RowMajorMatrix J0(k, P), J1(k, kFrameSize), J2(k, kMarkerSize), J3(k, nphi);
  double* jac[] = {J0.data(), J1.data(), J2.data(), J3.data()};
  r->resize(k);
  Evaluate(x, r->data(), jac);
  RowMajorMatrix J(k, P + kFrameSize + kMarkerSize + nphi);
  J << J0, J1, J2, J3;
  return J;
}

}  // namespace internal

MeasurementResidual EvaluateMeasurementResidual(
    const kinematics::RobotModel& nominal, ParameterSet set, const Measurement& m,
    const Eigen::VectorXd* q_previous, const Eigen::VectorXd& geometry,
    const Eigen::Matrix<double, 6, 1>& frame, const Eigen::Vector3d& marker,
    const Eigen::VectorXd& physics, const Eigen::Vector3d& gravity_base) {
  using namespace internal;
  const ParameterSet resolved = ResolveParameterSet(nominal, set);
  const int P = NumGeometricParameters(nominal, resolved);
  const int n = nominal.num_joints();
  const int nphi = PhysicalLayout{n}.size();
  TWINCAL_CHECK(geometry.size() == P && physics.size() == nphi && m.q.size() == n,
                geometry.size(), P, physics.size(), nphi, m.q.size(), n);
  const BeamGeometry beams = BeamGeometry::Of(nominal);
  SharedModel shared = SharedModel::Unset(nominal, resolved);
  MeasurementCost cost(&shared, &beams, m,
                       ComputeLoads(nominal, beams, m.q, gravity_base, q_previous));
  const double* x[] = {geometry.data(), frame.data(), marker.data(), physics.data()};
  MeasurementResidual out;
  const RowMajorMatrix J = cost.EvaluateStacked(x, &out.r);
  out.J_geometry = J.leftCols(P);
  out.J_frame = J.middleCols(P, kFrameSize);
  out.J_marker = J.middleCols(P + kFrameSize, kMarkerSize);
  out.J_physics = J.rightCols(nphi);
  return out;
}

}  // namespace twincal::calib
