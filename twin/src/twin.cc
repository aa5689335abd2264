// SPDX-License-Identifier: MIT
#include "twincal/twin/twin.h"

#include <cmath>
#include <sstream>

#include "twincal/kinematics/pose.h"
#include "twincal/twin/collision_shapes.h"
#include "twincal/twin/multibody_builder.h"
#include "twincal/twin/perturbation.h"

namespace twincal::twin {
namespace {

BuildSpec MakeSpec(const kinematics::RobotModel& model, const TwinOptions& o,
                   const std::vector<btCollisionShape*>& shapes) {
  const int n = model.num_joints();
  BuildSpec spec;
  spec.bending_stiffness.assign(n + 1, 0.0);
  spec.backlash.assign(n, JointBacklash{});
  for (int j = 0; j < n; ++j) {
    spec.backlash[j].joint = model.joints()[j].name;
    spec.backlash[j].width = 0;
  }
  spec.payload = o.payload;
  spec.simulation = o.simulation;
  spec.body_shapes = shapes;
  const auto& bodies = model.bodies();
  const auto& joints = model.joints();
  for (size_t e = 0; e < o.bending.size(); ++e) {
    const LinkBending& b = o.bending[e];
    bool found = false;
    for (int i = 1; i <= n; ++i) {
      if (b.link != "*" && b.link != bodies[i].name) continue;
      found = true;
      const Eigen::Vector3d p_end = i < n ? joints[i].origin_xyz : model.tool_xyz();
      const double L = b.length > 0 ? b.length : p_end.norm();
      double k = b.stiffness;
      if (k == 0 && L > 0) k = 4.0 * b.youngs_modulus * b.second_moment / (3.0 * L);
      spec.bending_stiffness[i] = k;
    }
    if (!found) {
      throw std::invalid_argument("bending[" + std::to_string(e) + "].link: no moving link '" +
                                  b.link + "' in robot '" + model.name() + "'");
    }
  }
  for (size_t e = 0; e < o.backlash.size(); ++e) {
    const JointBacklash& b = o.backlash[e];
    bool found = false;
    for (int j = 0; j < n; ++j) {
      if (b.joint != "*" && b.joint != joints[j].name) continue;
      if (b.joint == "*" && joints[j].type == kinematics::JointType::kPrismatic) continue;
      found = true;
      spec.backlash[j] = b;
    }
    if (!found) {
      throw std::invalid_argument("backlash[" + std::to_string(e) + "].joint: no joint '" +
                                  b.joint + "' in robot '" + model.name() + "'");
    }
  }
  return spec;
}

}  // namespace

Twin::Twin(const kinematics::RobotModel& nominal, const TwinOptions& options, std::uint64_t seed)
    : nominal_(nominal), options_(options), noise_(seed) {
  CheckValid(options, "");
  ActualGeometry a =
      DrawActualGeometry(nominal_, options.geometric, options.encoder_offsets, seed);
  actual_ = std::move(a.model);
  geometric_delta_ = std::move(a.geometric_delta);
  encoder_offsets_ = std::move(a.encoder_offsets);
  const int n = nominal_.num_joints();
  joint_offsets_.resize(n);
  for (int j = 0; j < n; ++j) joint_offsets_[j] = actual_.joints()[j].offset;
  shapes_ = std::make_unique<BodyShapes>(actual_);
  arm_ = std::make_unique<SimulatedArm>(actual_, MakeSpec(actual_, options_, shapes_->per_body()));
  safety_ = std::make_unique<SafetyChecker>(actual_, shapes_->per_body(), options.environment);
}

Twin::~Twin() = default;

Measurement Twin::Measure(const Eigen::VectorXd& q_cmd) {
  const int n = nominal_.num_joints();
  if (q_cmd.size() != n) {
    throw std::invalid_argument("Measure: expected " + std::to_string(n) + " joint values, got " +
                                std::to_string(q_cmd.size()));
  }
  const std::string limits = nominal_.CheckLimits(q_cmd);
  if (!limits.empty()) throw std::invalid_argument("Measure refused: " + limits);
  const SimulationOptions& sim = options_.simulation;
  arm_->Command(q_cmd + joint_offsets_ + encoder_offsets_);
  Eigen::Isometry3d X_prev = arm_->ToolPose();
  int below = 0, steps = 0;
  double dp = 0, dr = 0;
  while (below < sim.settle_steps) {
    if (steps >= sim.max_steps) {
      std::ostringstream os;
      os << "the arm did not settle within " << sim.max_steps << " steps of " << sim.dt
         << " s (last tool motion " << dp << " m and " << dr << " rad per step, thresholds "
         << sim.settle_threshold << " m, " << sim.settle_threshold_rotation << " rad)";
      throw TwinError(os.str());
    }
    arm_->Step();
    ++steps;
    const Eigen::Isometry3d X = arm_->ToolPose();
    dp = (X.translation() - X_prev.translation()).norm();
    dr = kinematics::RotationLog(X.linear() * X_prev.linear().transpose()).norm();
    if (!std::isfinite(dp) || !std::isfinite(dr)) {
      throw TwinError("the simulation diverged (non-finite tool pose) after " +
                      std::to_string(steps) + " steps");
    }
    below = (dp < sim.settle_threshold && dr < sim.settle_threshold_rotation) ? below + 1 : 0;
    X_prev = X;
  }
  const int static_steps = steps;
  if (sim.settle == SimulationOptions::Settle::kDynamic) {
    // Cross-check by Bullet dynamics from the quasi-static equilibrium: PD motors, spring
    // torques, free play held at its rest side; the same settle criterion, the same cap.
    arm_->BeginDynamic();
    below = 0;
    while (below < sim.settle_steps) {
      if (steps >= sim.max_steps) {
        std::ostringstream os;
        os << "the arm did not settle within " << sim.max_steps << " steps of " << sim.dt
           << " s (dynamic settle: " << steps - static_steps << " dynamic steps after "
           << static_steps << " quasi-static sweeps; last tool motion " << dp << " m and " << dr
           << " rad per step, thresholds " << sim.settle_threshold << " m, "
           << sim.settle_threshold_rotation << " rad)";
        throw TwinError(os.str());
      }
      arm_->DynamicStep();
      ++steps;
      const Eigen::Isometry3d X = arm_->ToolPose();
      dp = (X.translation() - X_prev.translation()).norm();
      dr = kinematics::RotationLog(X.linear() * X_prev.linear().transpose()).norm();
      if (!std::isfinite(dp) || !std::isfinite(dr)) {
        throw TwinError("the dynamic settle diverged (non-finite tool pose) after " +
                        std::to_string(steps - static_steps) + " dynamic steps");
      }
      below = (dp < sim.settle_threshold && dr < sim.settle_threshold_rotation) ? below + 1 : 0;
      X_prev = X;
    }
  }
  Measurement m;
  m.q_cmd = q_cmd;
  m.settle_steps = steps;
  m.dynamic_steps = steps - static_steps;
  m.X_base_tool_truth = X_prev;
  const SensorOptions& s = options_.sensor;
  m.X_meas_marker_truth = s.X_meas_base * X_prev * s.X_tool_marker;
  m.position_only = s.position_only();
  m.X_meas_marker_measured = noise_.Report(s, m.X_meas_marker_truth);
  return m;
}

SafetyResult Twin::IsSafe(const Eigen::VectorXd& q_cmd) const {
  if (q_cmd.size() != nominal_.num_joints()) {
    throw std::invalid_argument("IsSafe: expected " + std::to_string(nominal_.num_joints()) +
                                " joint values, got " + std::to_string(q_cmd.size()));
  }
  const std::string limits = nominal_.CheckLimits(q_cmd);
  if (!limits.empty()) return {false, limits};
  return safety_->Check(q_cmd + encoder_offsets_);
}

Eigen::Isometry3d Twin::RigidToolPose(const Eigen::VectorXd& q_cmd) const {
  return actual_.ToolPose(q_cmd + encoder_offsets_);
}

double Twin::BacklashAngle(int joint) const { return arm_->BacklashAngle(joint); }

std::vector<Eigen::Isometry3d> Twin::SettledBodyPoses() { return arm_->BodyPoses(); }

int Twin::num_bullet_links() const { return arm_->num_bullet_links(); }

}  // namespace twincal::twin
