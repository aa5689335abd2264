// SPDX-License-Identifier: MIT
#include "link_layout.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace twincal::twin::internal {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using kinematics::JointType;

constexpr double kMinInertia = 1e-4;     // kg m^2, floor of a principal moment
constexpr double kMinBeamLength = 1e-3;  // m, shorter bodies do not bend
constexpr double kHingeFraction = 1.0 / 3.0;
constexpr double kOmegaDtMax = 0.4;  // stability bound of the explicit springs
// kg, rotor link: negligible, so that the gravity loads are those of the model's inertials (the
// rotor sits at its joint's pivot, but a mass there loads every joint before it: 0.1 kg moved
// the zero-load pose of the lander's shoulder by up to 0.35 N m)
constexpr double kRotorMass = kMinMass;
constexpr double kPseudoMassFraction = 1e-3;

Matrix3d Shift(double m, const Vector3d& d) {
  return m * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
}

/// A spring joint of the bending split, before its damping is known.
struct PendingSpring {
  int def;
  double k;
  Vector3d hinge, axis;  // body frame
  int body;
};

/// Body i's own inertial (without payload).
Mass OwnMass(const kinematics::RobotModel& model, int i) {
  const auto& in = model.bodies()[i].inertial;
  return Mass{in.mass, in.p_body_com, in.I_com_body};
}

/// The payload as a point mass in the last body's frame.
Mass PayloadMass(const kinematics::RobotModel& model, const Payload& payload) {
  return Mass{payload.mass, model.X_last_tool() * payload.p_tool_com, Matrix3d::Zero()};
}

/// The rotor link of joint i's backlash, before `main` (which it becomes the parent of);
/// records the motor and free-play links.
void AddRotor(const kinematics::Joint& jt, const JointBacklash& bl, int i, LinkDef* main,
              LinkLayout* L) {
  LinkDef rotor;
  rotor.parent = main->parent;
  rotor.body = i;
  rotor.X_parentbody_J = jt.Origin();
  rotor.axis_J = jt.axis;
  rotor.mass.m = kRotorMass;
  rotor.mass.I = bl.rotor_inertia * Matrix3d::Identity();
  L->motor_link[i - 1] = static_cast<int>(L->defs.size());
  L->defs.push_back(rotor);
  main->parent = L->motor_link[i - 1];
  main->X_parentbody_J = Isometry3d::Identity();
  L->free_link[i - 1] = static_cast<int>(L->defs.size());
}

/// Body i split at the hinge on its beam p_end (body frame, length >= kMinBeamLength): the
/// proximal part on `main`, then the pseudo and distal links on the two spring joints.
void AddBendingBody(const kinematics::RobotModel& model, const BuildSpec& spec, int i,
                    const Vector3d& p_end, double k_bend, LinkDef main, LinkLayout* L,
                    std::vector<PendingSpring>* pending) {
  const int n = model.num_joints();
  const double len = p_end.norm();
  const Vector3d u = p_end / len;
  Vector3d e1 = u.unitOrthogonal();
  Vector3d e2 = u.cross(e1);
  const Vector3d hinge = kHingeFraction * p_end;
  // Split the body's own mass by length; the payload stays on the distal part.
  const Mass own = OwnMass(model, i);
  const double fd = 1.0 - kHingeFraction;
  Mass distal{fd * own.m, own.c - own.c.dot(u) * u + (kHingeFraction + 0.5 * fd) * len * u,
              fd * own.I};
  Mass proximal{(1 - fd) * own.m, Vector3d::Zero(), (1 - fd) * own.I};
  proximal.c = own.m > 0 ? Vector3d((own.m * own.c - distal.m * distal.c) / proximal.m)
                         : Vector3d(0.5 * hinge);
  if (i == n && spec.payload.mass > 0) distal = Combine(distal, PayloadMass(model, spec.payload));
  main.mass = proximal;
  L->defs.push_back(main);
  L->body_link[i] = static_cast<int>(L->defs.size()) - 1;
  LinkDef pseudo;
  pseudo.parent = L->body_link[i];
  pseudo.body = i;
  pseudo.X_parentbody_J.translation() = hinge;
  pseudo.X_body_J.translation() = hinge;
  pseudo.axis_J = e1;
  pseudo.mass.m = std::max(kMinMass, kPseudoMassFraction * own.m);
  pseudo.mass.c = hinge;
  pending->push_back({static_cast<int>(L->defs.size()), k_bend, hinge, e1, i});
  L->defs.push_back(pseudo);
  LinkDef dist;
  dist.parent = static_cast<int>(L->defs.size()) - 1;
  dist.body = i;
  dist.X_parentbody_J.translation() = hinge;
  dist.X_body_J.translation() = hinge;
  dist.axis_J = e2;
  // Raise the distal inertia so that the explicit spring is stable.
  const double dt = spec.simulation.dt;
  const double I_needed = k_bend * dt * dt / (kOmegaDtMax * kOmegaDtMax);
  double I_axis = 1e300;
  for (const Vector3d& e : {e1, e2}) {
    const Vector3d r = distal.c - hinge;
    I_axis = std::min(I_axis,
                      e.dot(distal.I * e) + distal.m * (r.squaredNorm() - std::pow(r.dot(e), 2)));
  }
  if (I_axis < I_needed) distal.I += (I_needed - I_axis) * Matrix3d::Identity();
  dist.mass = distal;
  pending->push_back({static_cast<int>(L->defs.size()), k_bend, hinge, e2, i});
  L->defs.push_back(dist);
}

/// Body i (1..n) on joint i - 1: its rotor if the joint has backlash, then the body as one
/// link or split for bending.
void AddBody(const kinematics::RobotModel& model, const BuildSpec& spec, int i, LinkLayout* L,
             std::vector<PendingSpring>* pending) {
  const int n = model.num_joints();
  const auto& joints = model.joints();
  const kinematics::Joint& jt = joints[i - 1];
  const bool prismatic = jt.type == JointType::kPrismatic;
  const JointBacklash& bl = spec.backlash[i - 1];
  const double k_bend = spec.bending_stiffness[i];
  if (prismatic && (bl.width > 0 || k_bend > 0)) {
    throw std::invalid_argument("joint '" + jt.name +
                                "': backlash and bending are for revolute joints only");
  }
  LinkDef main;
  main.parent = L->last_link[i - 1];
  main.body = i;
  main.type = prismatic ? LinkDef::Type::kPrismatic : LinkDef::Type::kRevolute;
  main.X_parentbody_J = jt.Origin();
  main.axis_J = jt.axis;
  main.shape = spec.body_shapes[i];
  if (bl.width > 0) {
    AddRotor(jt, bl, i, &main, L);
  } else {
    L->motor_link[i - 1] = static_cast<int>(L->defs.size());
  }
  // Beam: from the body origin to the next joint origin (or the tool).
  const Vector3d p_end = i < n ? Vector3d(joints[i].origin_xyz) : Vector3d(model.tool_xyz());
  if (k_bend > 0 && p_end.norm() >= kMinBeamLength) {
    AddBendingBody(model, spec, i, p_end, k_bend, main, L, pending);
  } else {
    main.mass = OwnMass(model, i);
    if (i == n && spec.payload.mass > 0)
      main.mass = Combine(main.mass, PayloadMass(model, spec.payload));
    L->defs.push_back(main);
    L->body_link[i] = static_cast<int>(L->defs.size()) - 1;
  }
  L->last_link[i] = static_cast<int>(L->defs.size()) - 1;
}

/// Spring damping for the inertia about the hinge axis of the segments beyond the hinge
/// within the body (the explicit damping is stable for it: c dt / I = 2 zeta omega dt).
SpringDef DampedSpring(const LinkLayout& L, const PendingSpring& p, double damping_ratio) {
  const LinkDef& d = L.defs[p.def];
  Mass beyond = d.mass;
  beyond.I = d.X_body_C.linear() * d.moments.asDiagonal() * d.X_body_C.linear().transpose();
  if (p.def + 1 < static_cast<int>(L.defs.size()) && L.defs[p.def + 1].body == p.body) {
    const LinkDef& dn = L.defs[p.def + 1];
    Mass m2 = dn.mass;
    m2.I = dn.X_body_C.linear() * dn.moments.asDiagonal() * dn.X_body_C.linear().transpose();
    beyond = Combine(beyond, m2);
  }
  const Vector3d r = beyond.c - p.hinge;
  const double I_axis =
      p.axis.dot(beyond.I * p.axis) + beyond.m * (r.squaredNorm() - std::pow(r.dot(p.axis), 2));
  return {p.def, p.k, 2.0 * damping_ratio * std::sqrt(p.k * I_axis)};
}

}  // namespace

Mass Combine(const Mass& a, const Mass& b) {
  Mass r;
  r.m = a.m + b.m;
  if (r.m <= 0) return r;
  r.c = (a.m * a.c + b.m * b.c) / r.m;
  r.I = a.I + Shift(a.m, a.c - r.c) + b.I + Shift(b.m, b.c - r.c);
  return r;
}

Isometry3d PrincipalFrame(const Mass& m, Vector3d* moments) {
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(0.5 * (m.I + m.I.transpose()));
  Matrix3d R = es.eigenvectors();
  if (R.determinant() < 0) R.col(2) = -R.col(2);
  *moments = es.eigenvalues().cwiseMax(kMinInertia);
  Isometry3d X = Isometry3d::Identity();
  X.linear() = R;
  X.translation() = m.c;
  return X;
}

LinkLayout PlanLinks(const kinematics::RobotModel& model, const BuildSpec& spec) {
  const int n = model.num_joints();
  LinkLayout L;
  L.last_link.assign(n + 1, -1);
  L.motor_link.assign(n, -1);
  L.free_link.assign(n, -1);
  L.body_link.assign(n + 1, -1);
  std::vector<PendingSpring> pending;
  for (int i = 1; i <= n; ++i) AddBody(model, spec, i, &L, &pending);
  for (LinkDef& d : L.defs) {
    d.mass.m = std::max(d.mass.m, kMinMass);
    d.X_body_C = PrincipalFrame(d.mass, &d.moments);
  }
  L.base_mass = OwnMass(model, 0);
  L.base_mass.m = std::max(L.base_mass.m, kMinMass);
  L.X_base_C0 = PrincipalFrame(L.base_mass, &L.base_moments);
  for (const PendingSpring& p : pending)
    L.springs.push_back(DampedSpring(L, p, spec.simulation.bending_damping_ratio));
  return L;
}

}  // namespace twincal::twin::internal
