// SPDX-License-Identifier: MIT
#include "twincal/calib/physical_model.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace twincal::calib {

using kinematics::JointType;
using kinematics::RobotModel;

namespace {

constexpr double kMinBeamLength = 1e-3;  // m, shorter links do not bend
constexpr double kHingeFraction = 1.0 / 3.0;
constexpr double kUnloadedAxis = 1e-9;  // |z x g_hat| below: the axis is parallel to gravity

// A 6-vector twist column [v at the tool origin (m); w (rad)] of a unit rotation about the
// base-frame axis w through `point`.
Eigen::Matrix<double, 6, 1> RotationColumn(const Eigen::Vector3d& w, const Eigen::Vector3d& point,
                                           const Eigen::Vector3d& p_tool) {
  Eigen::Matrix<double, 6, 1> c;
  c << w.cross(p_tool - point), w;
  return c;
}

}  // namespace

std::vector<std::string> PhysicalParameterNames(const RobotModel& model) {
  const int n = model.num_joints();
  std::vector<std::string> names;
  for (int i = 0; i < n; ++i) names.push_back("compliance." + model.joints()[i].name);
  for (int i = 0; i < n; ++i) {
    for (const char* a : {".e1", ".e2"})
      names.push_back("bending." + model.bodies()[i + 1].name + a);
  }
  for (const char* s : {"mass", "mx", "my", "mz"}) names.push_back(std::string("payload.") + s);
  for (int i = 0; i < n; ++i) names.push_back("backlash." + model.joints()[i].name);
  return names;
}

std::vector<bool> PhysicalParameterMask(const RobotModel& model, const PhysicalTerms& terms) {
  const PhysicalLayout L{model.num_joints()};
  const BeamGeometry beams = BeamGeometry::Of(model);
  std::vector<bool> mask(L.size(), false);
  for (int i = 0; i < L.n; ++i) {
    const bool revolute = model.joints()[i].type != JointType::kPrismatic;
    mask[L.joint_compliance(i)] = terms.joint_compliance;
    mask[L.bending(i, 0)] = mask[L.bending(i, 1)] = terms.link_bending && beams.bends[i];
    mask[L.backlash(i)] = terms.backlash && revolute;
  }
  for (int k = 0; k < 4; ++k) mask[L.payload(k)] = terms.payload;
  return mask;
}

BeamGeometry BeamGeometry::Of(const RobotModel& nominal) {
  const int n = nominal.num_joints();
  BeamGeometry b;
  b.bends.assign(n, false);
  b.hinge.assign(n, Eigen::Vector3d::Zero());
  b.e1.assign(n, Eigen::Vector3d::UnitX());
  b.e2.assign(n, Eigen::Vector3d::UnitY());
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p_end =
        i + 1 < n ? nominal.joints()[i + 1].origin_xyz : nominal.tool_xyz();
    const double L = p_end.norm();
    if (L < kMinBeamLength || nominal.joints()[i].type == JointType::kPrismatic) continue;
    const Eigen::Vector3d u = p_end / L;
    b.bends[i] = true;
    b.hinge[i] = kHingeFraction * p_end;
    b.e1[i] = u.unitOrthogonal();
    b.e2[i] = u.cross(b.e1[i]);
  }
  return b;
}

PoseLoads ComputeLoads(const RobotModel& nominal, const BeamGeometry& beams,
                       const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Vector3d& gravity_base, const Eigen::VectorXd* q_previous,
                       const RobotModel* axis_model) {
  const int n = nominal.num_joints();
  std::vector<Eigen::Isometry3d> F, F_axis;
  nominal.FramePoses(q, &F);
  if (axis_model != nullptr) {
    if (axis_model->num_joints() != n)
      throw std::invalid_argument("ComputeLoads: the axis model has " +
                                  std::to_string(axis_model->num_joints()) +
                                  " joints, the load model " + std::to_string(n));
    axis_model->FramePoses(q, &F_axis);
  }
  const Eigen::Vector3d& g = gravity_base;
  const Eigen::Vector3d p_tool = F[n + 1].translation();
  const Eigen::Matrix3d& R_tool = F[n + 1].linear();
  const auto& bodies = nominal.bodies();
  PoseLoads L;
  L.tau0 = Eigen::VectorXd::Zero(n);
  L.A_tau = Eigen::MatrixXd::Zero(n, 4);
  L.M0 = Eigen::MatrixXd::Zero(n, 2);
  L.A_M = Eigen::MatrixXd::Zero(2 * n, 4);
  L.play_side = Eigen::VectorXd::Constant(n, -1.0);
  L.unloaded.assign(n, false);
  L.side_scale = Eigen::VectorXd::Constant(n, kBacklashTorqueScale);
  // Moment about `point` of gravity on the payload, as a row over pi = [m; m p_tool_payload]:
  // (p_tool + R_tool p - point) x m g = m (p_tool - point) x g + (R_tool s) x g.
  auto payload_moment = [&](const Eigen::Vector3d& point) {
    Eigen::Matrix<double, 3, 4> A;
    A.col(0) = (p_tool - point).cross(g);
    for (int k = 0; k < 3; ++k) A.col(1 + k) = R_tool.col(k).cross(g);
    return A;
  };
  const double g_norm = g.norm();
  for (int j = 0; j < n; ++j) {
    const int b = j + 1;
    const kinematics::Joint& joint = nominal.joints()[j];
    const Eigen::Vector3d z = F[b].linear() * joint.axis;
    const Eigen::Vector3d o = F[b].translation();
    if (joint.type == JointType::kPrismatic) {
      for (int c = b; c <= n; ++c) L.tau0[j] += z.dot(bodies[c].inertial.mass * g);
      L.A_tau(j, 0) = z.dot(g);
    } else {
      for (int c = b; c <= n; ++c) {
        const Eigen::Vector3d com = F[c] * bodies[c].inertial.p_body_com;
        L.tau0[j] += z.dot((com - o).cross(bodies[c].inertial.mass * g));
      }
      L.A_tau.row(j) = z.transpose() * payload_moment(o);
      const Eigen::Vector3d z_axis =
          axis_model == nullptr
              ? z
              : Eigen::Vector3d(F_axis[b].linear() * axis_model->joints()[j].axis);
      const double tilt = g_norm == 0.0 ? 0.0 : z_axis.cross(g / g_norm).norm();  // sin
      L.unloaded[j] = g_norm == 0.0 || tilt < kUnloadedAxis;
      L.side_scale[j] = kBacklashTorqueScale * std::min(1.0, tilt / kSideScaleTiltRad);
    }
    if (q_previous != nullptr && q[j] < (*q_previous)[j]) L.play_side[j] = 1.0;
    if (!beams.bends[j]) continue;
    // Beyond the hinge: 2/3 of the link's own mass, every later body, the payload.
    const Eigen::Vector3d h = F[b] * beams.hinge[j];
    const Eigen::Vector3d u = beams.hinge[j].normalized();
    const double L_beam = beams.hinge[j].norm() / kHingeFraction;
    const kinematics::Inertial& own = bodies[b].inertial;
    const Eigen::Vector3d c_distal_body =
        own.p_body_com - own.p_body_com.dot(u) * u +
        (kHingeFraction + 0.5 * (1 - kHingeFraction)) * L_beam * u;
    Eigen::Vector3d M = (F[b] * c_distal_body - h).cross((1 - kHingeFraction) * own.mass * g);
    for (int c = b + 1; c <= n; ++c) {
      M += (F[c] * bodies[c].inertial.p_body_com - h).cross(bodies[c].inertial.mass * g);
    }
    const Eigen::Matrix<double, 3, 4> A = payload_moment(h);
    for (int a = 0; a < 2; ++a) {
      const Eigen::Vector3d e = F[b].linear() * (a == 0 ? beams.e1[j] : beams.e2[j]);
      L.M0(j, a) = e.dot(M);
      L.A_M.row(2 * j + a) = e.transpose() * A;
    }
  }
  return L;
}

const Eigen::VectorXd* PreviousCommand(const std::vector<Eigen::VectorXd>& q, size_t k,
                                       const Eigen::VectorXd& home) {
  return k > 0 ? &q[k - 1] : &home;
}

std::vector<PoseLoads> ComputeSequenceLoads(const RobotModel& nominal,
                                            const std::vector<Eigen::VectorXd>& q,
                                            const Eigen::Vector3d& gravity_base,
                                            const RobotModel* axis_model) {
  const BeamGeometry beams = BeamGeometry::Of(nominal);
  std::vector<PoseLoads> out;
  out.reserve(q.size());
  const Eigen::VectorXd home = Eigen::VectorXd::Zero(nominal.num_joints());
  for (size_t k = 0; k < q.size(); ++k) {
    out.push_back(
        ComputeLoads(nominal, beams, q[k], gravity_base, PreviousCommand(q, k, home), axis_model));
  }
  return out;
}

Eigen::VectorXd TorqueStddev(const PoseLoads& loads, const Eigen::Matrix4d& payload_covariance) {
  const Eigen::MatrixXd AS = loads.A_tau * payload_covariance;  // n x 4
  return AS.cwiseProduct(loads.A_tau).rowwise().sum().cwiseMax(0.0).cwiseSqrt();
}

Eigen::Isometry3d PhysicalToolPose(const RobotModel& geometry, const BeamGeometry& beams,
                                   const PoseLoads& loads,
                                   const Eigen::Ref<const Eigen::VectorXd>& q,
                                   const Eigen::Ref<const Eigen::VectorXd>& phi,
                                   Eigen::MatrixXd* J_phi, Eigen::VectorXd* q_eff_out,
                                   std::vector<Eigen::Isometry3d>* X_deflection) {
  const int n = geometry.num_joints();
  const PhysicalLayout lay{n};
  if (q.size() != n || phi.size() != lay.size()) {
    throw std::invalid_argument("PhysicalToolPose: expected " + std::to_string(n) +
                                " joint values and " + std::to_string(lay.size()) +
                                " physical parameters, got " + std::to_string(q.size()) + " and " +
                                std::to_string(phi.size()));
  }
  const Eigen::Vector4d pi = phi.segment<4>(lay.payload(0));
  const Eigen::VectorXd tau = loads.tau0 + loads.A_tau * pi;
  Eigen::VectorXd side(n), dside(n);  // free-play side and d side / d tau
  for (int j = 0; j < n; ++j) {
    if (loads.unloaded[j]) {
      side[j] = loads.play_side[j];
      dside[j] = 0.0;
    } else {
      const double sd = loads.tau_sd.size() == n ? loads.tau_sd[j] : 0.0;
      const double scale =
          loads.side_scale.size() == n ? loads.side_scale[j] : kBacklashTorqueScale;
      if (sd > scale) {
        // E[sign tau] for tau ~ N(tau, sd^2) and its derivative: 2 Phi(z) - 1, 2 phi(z) / sd.
        const double z = tau[j] / sd;
        side[j] = std::erf(z / std::sqrt(2.0));
        dside[j] = std::sqrt(2.0 / std::numbers::pi) / sd * std::exp(-0.5 * z * z);
      } else {
        const double t = std::tanh(tau[j] / scale);
        side[j] = t;
        dside[j] = (1 - t * t) / scale;
      }
    }
  }
  Eigen::VectorXd q_eff(n);
  for (int j = 0; j < n; ++j) {
    q_eff[j] = q[j] + phi[lay.joint_compliance(j)] * tau[j] + phi[lay.backlash(j)] * side[j];
  }
  if (q_eff_out) *q_eff_out = q_eff;

  // The deflected chain, recording each joint's and hinge axis' twist data.
  std::vector<Eigen::Vector3d> joint_axis(n), joint_point(n), hinge_point(n);
  std::vector<Eigen::Vector3d> hinge_axis(2 * n, Eigen::Vector3d::Zero());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (X_deflection) X_deflection->assign(n, Eigen::Isometry3d::Identity());
  for (int j = 0; j < n; ++j) {
    const kinematics::Joint& joint = geometry.joints()[j];
    X = X * joint.Origin();
    joint_axis[j] = X.linear() * joint.axis;
    joint_point[j] = X.translation();
    const double v = q_eff[j] + joint.offset;
    if (joint.type == JointType::kPrismatic) {
      X.translate(v * joint.axis);
    } else {
      X.rotate(Eigen::AngleAxisd(v, joint.axis));
    }
    if (!beams.bends[j]) continue;
    const double theta1 = phi[lay.bending(j, 0)] * (loads.M0(j, 0) + loads.A_M.row(2 * j).dot(pi));
    const double theta2 =
        phi[lay.bending(j, 1)] * (loads.M0(j, 1) + loads.A_M.row(2 * j + 1).dot(pi));
    X.translate(beams.hinge[j]);
    hinge_point[j] = X.translation();
    hinge_axis[2 * j] = X.linear() * beams.e1[j];
    X.rotate(Eigen::AngleAxisd(theta1, beams.e1[j]));
    hinge_axis[2 * j + 1] = X.linear() * beams.e2[j];
    X.rotate(Eigen::AngleAxisd(theta2, beams.e2[j]));
    X.translate(-beams.hinge[j]);
    if (X_deflection) {
      Eigen::Isometry3d& D = (*X_deflection)[j];
      D.translate(beams.hinge[j]);
      D.rotate(Eigen::AngleAxisd(theta1, beams.e1[j]));
      D.rotate(Eigen::AngleAxisd(theta2, beams.e2[j]));
      D.translate(-beams.hinge[j]);
    }
  }
  X = X * geometry.X_last_tool();
  if (!J_phi) return X;

  const Eigen::Vector3d p_tool = X.translation();
  J_phi->setZero(6, lay.size());
  auto joint_column = [&](int j) -> Eigen::Matrix<double, 6, 1> {
    if (geometry.joints()[j].type == JointType::kPrismatic) {
      Eigen::Matrix<double, 6, 1> c;
      c << joint_axis[j], Eigen::Vector3d::Zero();
      return c;
    }
    return RotationColumn(joint_axis[j], joint_point[j], p_tool);
  };
  for (int j = 0; j < n; ++j) {
    const Eigen::Matrix<double, 6, 1> Jj = joint_column(j);
    J_phi->col(lay.joint_compliance(j)) = tau[j] * Jj;
    J_phi->col(lay.backlash(j)) = side[j] * Jj;
    // d q_eff_j / d pi = (c_joint_j + beta_j ds_j/dtau_j) A_tau(j, :)
    const double w = phi[lay.joint_compliance(j)] + phi[lay.backlash(j)] * dside[j];
    J_phi->middleCols<4>(lay.payload(0)) += Jj * (w * loads.A_tau.row(j));
    if (!beams.bends[j]) continue;
    for (int a = 0; a < 2; ++a) {
      const Eigen::Matrix<double, 6, 1> H =
          RotationColumn(hinge_axis[2 * j + a], hinge_point[j], p_tool);
      const double M = loads.M0(j, a) + loads.A_M.row(2 * j + a).dot(pi);
      J_phi->col(lay.bending(j, a)) = M * H;
      J_phi->middleCols<4>(lay.payload(0)) +=
          H * (phi[lay.bending(j, a)] * loads.A_M.row(2 * j + a));
    }
  }
  return X;
}

}  // namespace twincal::calib
