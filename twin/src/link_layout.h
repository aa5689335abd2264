// SPDX-License-Identifier: MIT
// Internal to twin/: how SimulatedArm lays the model's bodies out as Bullet links, as plain
// geometry and mass (no Bullet). Each body is one link on its joint; a joint with backlash
// gets a rotor link first (the motor drives the rotor, the body is free on it within the
// play); a bending body is split at a hinge one third along its beam into a proximal link, a
// massless-ish pseudo link and a distal link, joined by two spring joints about the axes
// perpendicular to the beam.
//
// Frames: "body" is the model body's frame, "J" a joint frame, "C" a link's principal COM
// frame (Bullet's link frame). Units: m, kg, kg m^2, N m/rad.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "twincal/kinematics/robot_model.h"
#include "twincal/twin/multibody_builder.h"

class btCollisionShape;

namespace twincal::twin::internal {

inline constexpr double kMinMass = 1e-3;  // kg, floor for a Bullet link

struct Mass {
  double m = 0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();  // body frame
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();  // about c, body axes
};

/// The mass of a and b together (COM and inertia about it, in their common frame).
Mass Combine(const Mass& a, const Mass& b);

/// Principal COM frame X_body_C and principal moments (floored at 1e-4 kg m^2) of a mass.
Eigen::Isometry3d PrincipalFrame(const Mass& m, Eigen::Vector3d* moments);

/// One Bullet link to create.
struct LinkDef {
  int parent = -1;  // Bullet link index, -1 base
  int body = 0;     // model body whose frame the poses below are given in
  enum class Type { kRevolute, kPrismatic } type = Type::kRevolute;
  Eigen::Isometry3d X_parentbody_J = Eigen::Isometry3d::Identity();  // joint frame, parent's body
  Eigen::Isometry3d X_body_J = Eigen::Isometry3d::Identity();        // joint frame, this body
  Eigen::Vector3d axis_J = Eigen::Vector3d::UnitZ();
  Mass mass;                                                   // mass.m floored at kMinMass
  btCollisionShape* shape = nullptr;                           // in body frame, not owned
  Eigen::Isometry3d X_body_C = Eigen::Isometry3d::Identity();  // principal COM frame
  Eigen::Vector3d moments = Eigen::Vector3d::Zero();           // principal moments
};

/// A bending spring on the joint of link `def`: stiffness k, damping c (N m s/rad).
struct SpringDef {
  int def;
  double k, c;
};

struct LinkLayout {
  std::vector<LinkDef> defs;
  std::vector<int> last_link;   // per body (n + 1): its last Bullet link (-1: the base)
  std::vector<int> body_link;   // per body: the Bullet link carrying its frame (-1: the base)
  std::vector<int> motor_link;  // per joint: the link the motor drives
  std::vector<int> free_link;   // per joint: the free-play link, -1 without backlash
  std::vector<SpringDef> springs;
  Mass base_mass;  // mass.m floored at kMinMass
  Eigen::Vector3d base_moments = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_base_C0 = Eigen::Isometry3d::Identity();
};

/// The links of `model` (its joint origins are the twin's actual geometry) with the spec's
/// backlash, bending stiffness, payload and body shapes; spring damping from
/// spec.simulation (bending_damping_ratio, and dt for the distal inertia that keeps the
/// explicit spring stable). The spec's sizes must already be checked. Throws
/// std::invalid_argument for backlash or bending on a prismatic joint.
LinkLayout PlanLinks(const kinematics::RobotModel& model, const BuildSpec& spec);

}  // namespace twincal::twin::internal
