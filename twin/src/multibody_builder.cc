// SPDX-License-Identifier: MIT
#include "twincal/twin/multibody_builder.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "link_layout.h"
#include "twincal/twin/bullet_conversions.h"

namespace twincal::twin {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using internal::LinkDef;
using internal::LinkLayout;

constexpr double kZeroLoadTorque = 1e-9;  // N m, free play: below this the load is "zero"
constexpr int kMaxSideChanges = 2;        // per joint and Measure
// PGS stops before solver_iterations once the sum of squared impulse changes of an
// iteration is below this ((N s)^2): the iteration count is a cap, not a cost.
constexpr double kSolverResidual = 1e-26;

/// The Bullet multibody of the layout: fixed base, one revolute or prismatic link per def,
/// each link frame its principal COM frame.
std::unique_ptr<btMultiBody> CreateMultiBody(const LinkLayout& L) {
  const std::vector<LinkDef>& defs = L.defs;
  auto mb = std::make_unique<btMultiBody>(static_cast<int>(defs.size()), L.base_mass.m,
                                          ToBt(L.base_moments), true, false);
  mb->setBaseWorldTransform(ToBt(L.X_base_C0));
  for (size_t k = 0; k < defs.size(); ++k) {
    const LinkDef& d = defs[k];
    const Isometry3d X_bodyP_CP = d.parent < 0 ? L.X_base_C0 : defs[d.parent].X_body_C;
    const Isometry3d X_P_J = X_bodyP_CP.inverse() * d.X_parentbody_J;
    const Isometry3d X_J_C = d.X_body_J.inverse() * d.X_body_C;
    const Matrix3d R_PC0 = X_P_J.linear() * X_J_C.linear();
    const btQuaternion rot_parent_to_this = ToBtQuat(R_PC0.transpose());
    const Vector3d axis_C = X_J_C.linear().transpose() * d.axis_J;
    const Vector3d e = X_P_J.translation();
    const Vector3d dvec = X_J_C.linear().transpose() * X_J_C.translation();
    if (d.type == LinkDef::Type::kPrismatic) {
      mb->setupPrismatic(static_cast<int>(k), d.mass.m, ToBt(d.moments), d.parent,
                         rot_parent_to_this, ToBt(axis_C), ToBt(e), ToBt(dvec), true);
    } else {
      mb->setupRevolute(static_cast<int>(k), d.mass.m, ToBt(d.moments), d.parent,
                        rot_parent_to_this, ToBt(axis_C), ToBt(e), ToBt(dvec), true);
    }
  }
  mb->finalizeMultiDof();
  mb->setHasSelfCollision(false);
  mb->setCanSleep(false);
  return mb;
}

}  // namespace

struct SimulatedArm::World {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  std::unique_ptr<btMultiBody> mb;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  std::vector<btMultiBodyJointMotor*> motors;
  std::vector<btMultiBodyJointMotor*> free_motors;  // per free joint, holds the rest side
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;
  std::vector<btScalar> tau_ff;
  double dt = 1e-3;
  double kp = 1.0;  // motor position gain

  ~World() {
    for (auto& c : constraints) world.removeMultiBodyConstraint(c.get());
    for (auto& c : colliders) world.removeCollisionObject(c.get());
    if (mb) world.removeMultiBody(mb.get());
  }
};

SimulatedArm::SimulatedArm(const kinematics::RobotModel& model, const BuildSpec& spec)
    : w_(std::make_unique<World>()) {
  const int n = model.num_joints();
  if (static_cast<int>(spec.bending_stiffness.size()) != n + 1 ||
      static_cast<int>(spec.backlash.size()) != n ||
      static_cast<int>(spec.body_shapes.size()) != n + 1) {
    throw std::invalid_argument("SimulatedArm: spec sizes do not match a model with " +
                                std::to_string(n) + " joints");
  }
  for (int j = 0; j < n; ++j)
    CheckValid(spec.backlash[j], "SimulatedArm: backlash[" + std::to_string(j) + "].");
  CheckValid(spec.payload, "SimulatedArm: payload.");
  CheckValid(spec.simulation, "SimulatedArm: simulation.");
  const SimulationOptions& sim = spec.simulation;
  w_->dt = sim.dt;
  w_->kp = sim.motor_position_gain;

  const LinkLayout layout = internal::PlanLinks(model, spec);
  const std::vector<LinkDef>& defs = layout.defs;
  motor_link_ = layout.motor_link;
  free_link_ = layout.free_link;
  body_link_ = layout.body_link;
  for (int j = 0; j < n; ++j) {
    if (free_link_[j] < 0) continue;
    FreeJoint f;
    f.link = free_link_[j];
    f.half_width = 0.5 * spec.backlash[j].width;
    f.damping = spec.backlash[j].damping;
    free_joints_.push_back(f);
  }
  for (const internal::SpringDef& sp : layout.springs) springs_.push_back({sp.def, sp.k, sp.c});

  std::unique_ptr<btMultiBody> mb = CreateMultiBody(layout);
  w_->world.addMultiBody(mb.get());
  w_->world.setGravity(ToBt(sim.gravity));
  btContactSolverInfo& info = w_->world.getSolverInfo();
  info.m_solverMode |= SOLVER_USE_ARTICULATED_WARMSTARTING;
  info.m_articulatedWarmstartingFactor = 1.0;
  info.m_numIterations = sim.solver_iterations;
  info.m_leastSquaresResidualThreshold = kSolverResidual;

  // Colliders on every link (and the base), filtered out of all pairs: the dynamics has no
  // contacts; safety checks use their own collision world.
  auto make_collider = [&](int link, btCollisionShape* body_shape, const Isometry3d& X_body_C) {
    auto col = std::make_unique<btMultiBodyLinkCollider>(mb.get(), link);
    btCollisionShape* shape;
    if (body_shape != nullptr) {
      auto compound = std::make_unique<btCompoundShape>();
      compound->addChildShape(ToBt(Isometry3d(X_body_C.inverse())), body_shape);
      shape = compound.get();
      w_->shapes.push_back(std::move(compound));
    } else {
      auto sphere = std::make_unique<btSphereShape>(0.01);
      shape = sphere.get();
      w_->shapes.push_back(std::move(sphere));
    }
    col->setCollisionShape(shape);
    w_->world.addCollisionObject(col.get(), 2, 0);
    if (link < 0) {
      mb->setBaseCollider(col.get());
    } else {
      mb->getLink(link).m_collider = col.get();
    }
    w_->colliders.push_back(std::move(col));
  };
  make_collider(-1, spec.body_shapes[0], layout.X_base_C0);
  for (size_t k = 0; k < defs.size(); ++k) {
    const bool owns_geometry = body_link_[defs[k].body] == static_cast<int>(k);
    make_collider(static_cast<int>(k), owns_geometry ? defs[k].shape : nullptr, defs[k].X_body_C);
  }

  // Motors and backlash limits.
  const double max_impulse = sim.motor_max_torque * sim.dt;
  auto add_motor = [&](int link, double position_gain, double velocity_gain,
                       std::vector<btMultiBodyJointMotor*>* motors) {
    auto motor = std::make_unique<btMultiBodyJointMotor>(mb.get(), link, 0.0, max_impulse);
    motor->setErp(1.0);
    motor->setPositionTarget(0.0, position_gain);
    motor->setVelocityTarget(0.0, velocity_gain);
    motors->push_back(motor.get());
    w_->world.addMultiBodyConstraint(motor.get());
    w_->constraints.push_back(std::move(motor));
  };
  for (int j = 0; j < n; ++j)
    add_motor(motor_link_[j], sim.motor_position_gain, sim.motor_velocity_gain, &w_->motors);
  for (const FreeJoint& f : free_joints_) add_motor(f.link, 1.0, 1.0, &w_->free_motors);

  tool_link_ = layout.last_link[n];
  if (tool_link_ < 0) {
    X_C_tool_ = layout.X_base_C0.inverse() * model.X_last_tool();
  } else {
    X_C_tool_ = defs[tool_link_].X_body_C.inverse() * model.X_last_tool();
  }
  X_C_body_.resize(n + 1);
  X_C_body_[0] = layout.X_base_C0.inverse();
  for (int i = 1; i <= n; ++i) X_C_body_[i] = defs[body_link_[i]].X_body_C.inverse();
  mb_ = mb.get();
  w_->mb = std::move(mb);
  UpdateKinematics();
}

SimulatedArm::~SimulatedArm() = default;

int SimulatedArm::num_bullet_links() const { return mb_->getNumLinks(); }

void SimulatedArm::UpdateKinematics() { mb_->forwardKinematics(w_->scratch_q, w_->scratch_m); }

void SimulatedArm::Command(const Eigen::VectorXd& q_joint) {
  for (int j = 0; j < num_joints(); ++j) {
    if (free_link_[j] >= 0) {
      // The rotor drags the link: after a move the link trails on the far side of the play.
      FreeJoint& f = *std::find_if(free_joints_.begin(), free_joints_.end(),
                                   [&](const FreeJoint& x) { return x.link == free_link_[j]; });
      const double q_old = mb_->getJointPos(motor_link_[j]);
      if (q_joint[j] > q_old) f.approach = -1;
      if (q_joint[j] < q_old) f.approach = 1;
      f.flips = 0;
    }
    w_->motors[j]->setPositionTarget(q_joint[j], w_->kp);
    mb_->setJointPos(motor_link_[j], q_joint[j]);
  }
  for (int k = 0; k < mb_->getNumLinks(); ++k) mb_->setJointVel(k, 0.0);
  UpdateKinematics();
  mb_->updateCollisionObjectWorldTransforms(w_->scratch_q, w_->scratch_m);
}

void SimulatedArm::Step() {
  // One quasi-static relaxation sweep (Jacobi) towards the static equilibrium under gravity:
  // the motor joints are held at their targets; every passive joint takes the angle at which
  // it carries the gravity torque of everything beyond it at the current configuration:
  //   spring: k theta = tau;
  //   free play: the link rests against the side tau pushes it to (+-b/2 with the sign of
  //   tau); for |tau| <= kZeroLoadTorque, the trailing side of the joint's last move
  //   (Command). A joint may change side at most kMaxSideChanges times per Measure (a load
  //   that vanishes within the play), then it stays.
  // The fixed point is the equilibrium the damped dynamics would reach; each sweep contracts
  // the error by the ratio of the geometric (gravity) stiffness to the spring stiffness.
  UpdateKinematics();
  const int nl = mb_->getNumLinks();
  const btVector3 g = w_->world.getGravity();
  btScalar mass_beyond = 0;
  btVector3 moment_beyond(0, 0, 0);
  std::vector<btScalar>& tau = w_->tau_ff;
  tau.assign(nl, 0);
  for (int k = nl - 1; k >= 0; --k) {
    const btMultibodyLink& link = mb_->getLink(k);
    const btTransform& X = link.m_cachedWorldTransform;
    mass_beyond += link.m_mass;
    moment_beyond += link.m_mass * X.getOrigin();
    const btVector3 axis = X.getBasis() * link.getAxisTop(0);
    if (link.m_jointType == btMultibodyLink::ePrismatic) {
      tau[k] = (X.getBasis() * link.getAxisBottom(0)).dot(mass_beyond * g);
    } else {
      const btVector3 pivot = X.getOrigin() - X.getBasis() * link.m_dVector;
      tau[k] = axis.dot((moment_beyond - mass_beyond * pivot).cross(g));
    }
  }
  for (const Spring& s : springs_) mb_->setJointPos(s.link, tau[s.link] / s.k);
  for (FreeJoint& f : free_joints_) {
    const double t = tau[f.link];
    const int want = std::abs(t) <= kZeroLoadTorque ? f.approach : (t > 0 ? 1 : -1);
    if (want != f.side && f.flips < kMaxSideChanges) {
      f.side = want;
      ++f.flips;
    }
    mb_->setJointPos(f.link, f.side * f.half_width);
  }
  UpdateKinematics();
}

void SimulatedArm::BeginDynamic() {
  for (int k = 0; k < mb_->getNumLinks(); ++k) mb_->setJointVel(k, 0.0);
  for (size_t i = 0; i < free_joints_.size(); ++i) {
    w_->free_motors[i]->setPositionTarget(free_joints_[i].side * free_joints_[i].half_width, 1.0);
  }
  UpdateKinematics();
  mb_->updateCollisionObjectWorldTransforms(w_->scratch_q, w_->scratch_m);
}

void SimulatedArm::DynamicStep() {
  // Explicit spring-damper torques of the current state (cleared by Bullet after the step).
  for (const Spring& sp : springs_) {
    mb_->addJointTorque(sp.link,
                        -sp.k * mb_->getJointPos(sp.link) - sp.c * mb_->getJointVel(sp.link));
  }
  for (const FreeJoint& f : free_joints_) {
    mb_->addJointTorque(f.link, -f.damping * mb_->getJointVel(f.link));
  }
  w_->world.stepSimulation(w_->dt, 0, w_->dt);
}

Eigen::Isometry3d SimulatedArm::ToolPose() {
  UpdateKinematics();
  const btTransform X_world_C = tool_link_ < 0 ? mb_->getBaseWorldTransform()
                                               : mb_->getLink(tool_link_).m_cachedWorldTransform;
  return ToEigen(X_world_C) * X_C_tool_;
}

std::vector<Eigen::Isometry3d> SimulatedArm::BodyPoses() {
  UpdateKinematics();
  std::vector<Eigen::Isometry3d> X(body_link_.size());
  X[0] = ToEigen(mb_->getBaseWorldTransform()) * X_C_body_[0];
  for (size_t i = 1; i < body_link_.size(); ++i) {
    X[i] = ToEigen(mb_->getLink(body_link_[i]).m_cachedWorldTransform) * X_C_body_[i];
  }
  return X;
}

double SimulatedArm::BacklashAngle(int joint) const {
  const int l = free_link_.at(joint);
  return l < 0 ? 0.0 : mb_->getJointPos(l);
}

Eigen::VectorXd SimulatedArm::SpringAngles() const {
  Eigen::VectorXd a(springs_.size());
  for (size_t i = 0; i < springs_.size(); ++i) a[i] = mb_->getJointPos(springs_[i].link);
  return a;
}

}  // namespace twincal::twin
