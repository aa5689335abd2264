// SPDX-License-Identifier: MIT
#include "twincal/twin/twin_options.h"

#include <cmath>
#include <sstream>

namespace twincal::twin {
namespace {

bool Fail(std::string* error, const std::string& field, const std::string& expected, double got) {
  if (error != nullptr) {
    std::ostringstream os;
    os << field << ": expected " << expected << ", got " << got;
    *error = os.str();
  }
  return false;
}

bool FiniteVector(const Eigen::VectorXd& v) { return v.allFinite(); }

}  // namespace

bool TwinOptions::IsValid(std::string* error) const {
  if (!FiniteVector(geometric.delta)) return Fail(error, "geometric.delta", "finite values", NAN);
  if (!FiniteVector(geometric.bounds) || (geometric.bounds.array() < 0).any()) {
    return Fail(error, "geometric.bounds", "finite values >= 0",
                geometric.bounds.size() ? geometric.bounds.minCoeff() : 0.0);
  }
  if (!FiniteVector(encoder_offsets.values)) {
    return Fail(error, "encoder_offsets.values", "finite values", NAN);
  }
  if (!(encoder_offsets.bound >= 0) || !std::isfinite(encoder_offsets.bound)) {
    return Fail(error, "encoder_offsets.bound", "a finite value >= 0 (rad)", encoder_offsets.bound);
  }
  for (size_t i = 0; i < bending.size(); ++i) {
    const LinkBending& b = bending[i];
    const std::string f = "bending[" + std::to_string(i) + "]";
    if (b.link.empty()) return Fail(error, f + ".link", "a link name or \"*\"", 0);
    if (!(b.stiffness >= 0) || !std::isfinite(b.stiffness)) {
      return Fail(error, f + ".stiffness", "a finite value >= 0 (N m/rad)", b.stiffness);
    }
    if (b.stiffness == 0) {
      if (!(b.youngs_modulus > 0) || !std::isfinite(b.youngs_modulus)) {
        return Fail(error, f + ".youngs_modulus", "a value > 0 (Pa) when stiffness is not given",
                    b.youngs_modulus);
      }
      if (!(b.second_moment > 0) || !std::isfinite(b.second_moment)) {
        return Fail(error, f + ".second_moment", "a value > 0 (m^4) when stiffness is not given",
                    b.second_moment);
      }
    }
    if (!(b.length >= 0) || !std::isfinite(b.length)) {
      return Fail(error, f + ".length", "a finite value >= 0 (m)", b.length);
    }
  }
  for (size_t i = 0; i < backlash.size(); ++i) {
    const JointBacklash& b = backlash[i];
    const std::string f = "backlash[" + std::to_string(i) + "]";
    if (b.joint.empty()) return Fail(error, f + ".joint", "a joint name or \"*\"", 0);
    if (!(b.width >= 0) || !(b.width < kMaxBacklashWidth)) {
      return Fail(error, f + ".width", "a value in [0, 0.5) rad", b.width);
    }
    if (!(b.rotor_inertia > 0) || !std::isfinite(b.rotor_inertia)) {
      return Fail(error, f + ".rotor_inertia", "a value > 0 (kg m^2)", b.rotor_inertia);
    }
    if (!(b.damping >= 0) || !std::isfinite(b.damping)) {
      return Fail(error, f + ".damping", "a finite value >= 0 (N m s/rad)", b.damping);
    }
  }
  if (!(payload.mass >= 0) || !std::isfinite(payload.mass)) {
    return Fail(error, "payload.mass", "a finite value >= 0 (kg)", payload.mass);
  }
  if (!payload.p_tool_mass.allFinite()) {
    return Fail(error, "payload.p_tool_mass", "finite values (m)", NAN);
  }
  if (!(sensor.sigma_position >= 0) || !std::isfinite(sensor.sigma_position)) {
    return Fail(error, "sensor.sigma_position", "a finite value >= 0 (m)", sensor.sigma_position);
  }
  if (!(sensor.sigma_orientation >= 0) || !std::isfinite(sensor.sigma_orientation)) {
    return Fail(error, "sensor.sigma_orientation", "a finite value >= 0 (rad)",
                sensor.sigma_orientation);
  }
  // A pose of 1e308 or NaN composes into NaN measurements (the translation stays within
  // 1e4 m of the base, as the URDF origins do).
  for (const auto& [X, field] : {std::pair{&sensor.X_tracker_base, "sensor.X_tracker_base"},
                                 std::pair{&sensor.X_tool_marker, "sensor.X_tool_marker"}}) {
    if (!X->matrix().allFinite() || X->translation().cwiseAbs().maxCoeff() > 1e4)
      return Fail(error, field, "a finite pose within 1e4 m", NAN);
  }
  for (size_t i = 0; i < environment.keep_out.size(); ++i) {
    const Eigen::Isometry3d& X = environment.keep_out[i].X_base_box;
    if (!X.matrix().allFinite() || X.translation().cwiseAbs().maxCoeff() > 1e4) {
      return Fail(error, "environment.keep_out[" + std::to_string(i) + "].xyz",
                  "a finite pose within 1e4 m", NAN);
    }
  }
  if (!std::isfinite(environment.ground_height)) {
    return Fail(error, "environment.ground.height", "a finite value (m)",
                environment.ground_height);
  }
  for (size_t i = 0; i < environment.keep_out.size(); ++i) {
    const Eigen::Vector3d& s = environment.keep_out[i].size;
    if (!s.allFinite() || (s.array() <= 0).any()) {
      return Fail(error, "environment.keep_out[" + std::to_string(i) + "].size",
                  "three values > 0 (m)", s.minCoeff());
    }
  }
  const SimulationOptions& s = simulation;
  if (!(s.dt > 0) || !(s.dt <= 0.1))
    return Fail(error, "simulation.dt", "a value in (0, 0.1] s", s.dt);
  if (!s.gravity.allFinite()) return Fail(error, "simulation.gravity", "finite values", NAN);
  if (!(s.settle_threshold > 0)) {
    return Fail(error, "simulation.settle_threshold", "a value > 0 (m per step)",
                s.settle_threshold);
  }
  if (!(s.settle_threshold_rotation > 0)) {
    return Fail(error, "simulation.settle_threshold_rotation", "a value > 0 (rad per step)",
                s.settle_threshold_rotation);
  }
  if (s.settle_steps < 1)
    return Fail(error, "simulation.settle_steps", "an integer >= 1", s.settle_steps);
  // Caps on the work of one Measure (a never-settling arm runs to max_steps): 50 and 10
  // times the defaults.
  constexpr int kMaxSteps = 1000000, kMaxSolverIterations = 10000;
  if (s.max_steps < s.settle_steps || s.max_steps > kMaxSteps) {
    return Fail(error, "simulation.max_steps", "an integer in [settle_steps, 1000000]",
                s.max_steps);
  }
  if (s.solver_iterations < 1 || s.solver_iterations > kMaxSolverIterations) {
    return Fail(error, "simulation.solver_iterations", "an integer in [1, 10000]",
                s.solver_iterations);
  }
  if (!(s.motor_max_torque > 0)) {
    return Fail(error, "simulation.motor_max_torque", "a value > 0 (N m)", s.motor_max_torque);
  }
  if (!(s.motor_position_gain > 0) || !(s.motor_position_gain <= 1)) {
    return Fail(error, "simulation.motor_position_gain", "a value in (0, 1]",
                s.motor_position_gain);
  }
  if (!(s.motor_velocity_gain > 0) || !(s.motor_velocity_gain <= 1)) {
    return Fail(error, "simulation.motor_velocity_gain", "a value in (0, 1]",
                s.motor_velocity_gain);
  }
  if (s.settle != SimulationOptions::Settle::kStatic &&
      s.settle != SimulationOptions::Settle::kDynamic) {
    return Fail(error, "simulation.settle", "static or dynamic", static_cast<int>(s.settle));
  }
  if (!(s.bending_damping_ratio > 0) || !std::isfinite(s.bending_damping_ratio)) {
    return Fail(error, "simulation.bending_damping_ratio", "a value > 0", s.bending_damping_ratio);
  }
  return true;
}

}  // namespace twincal::twin
