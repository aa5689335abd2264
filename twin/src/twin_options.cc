// SPDX-License-Identifier: MIT
// Robot-independent range checks of the twin's options, one IsValid per part; TwinOptions
// runs them in turn and prefixes the field with the part's path.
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

bool FiniteAtLeastZero(double v) { return v >= 0 && std::isfinite(v); }
bool FinitePositive(double v) { return v > 0 && std::isfinite(v); }

// A pose of 1e308 or NaN composes into NaN measurements (the translation stays within 1e4 m
// of the base, as the URDF origins do).
bool PoseInRange(const Eigen::Isometry3d& X) {
  return X.matrix().allFinite() && X.translation().cwiseAbs().maxCoeff() <= 1e4;
}

// part.IsValid, its field prefixed with `path` on failure.
template <typename Part>
bool PartIsValid(const Part& part, const std::string& path, std::string* error) {
  std::string sub;
  if (part.IsValid(&sub)) return true;
  if (error != nullptr) *error = path + sub;
  return false;
}

template <typename Part>
bool AllAreValid(const std::vector<Part>& parts, const std::string& name, std::string* error) {
  for (size_t i = 0; i < parts.size(); ++i)
    if (!PartIsValid(parts[i], name + "[" + std::to_string(i) + "].", error)) return false;
  return true;
}

}  // namespace

bool GeometricPerturbation::IsValid(std::string* error) const {
  if (!delta.allFinite()) return Fail(error, "delta", "finite values", NAN);
  if (!bounds.allFinite() || (bounds.array() < 0).any())
    return Fail(error, "bounds", "finite values >= 0", bounds.size() ? bounds.minCoeff() : 0.0);
  if (parameters != Parameters::kNone && parameters != Parameters::kOrigin &&
      parameters != Parameters::kDh)
    return Fail(error, "parameters", "none, origin or dh", static_cast<int>(parameters));
  return true;
}

bool EncoderOffsets::IsValid(std::string* error) const {
  if (!values.allFinite()) return Fail(error, "values", "finite values", NAN);
  if (!FiniteAtLeastZero(bound)) return Fail(error, "bound", "a finite value >= 0 (rad)", bound);
  return true;
}

bool LinkBending::IsValid(std::string* error) const {
  if (link.empty()) return Fail(error, "link", "a link name or \"*\"", 0);
  if (!FiniteAtLeastZero(stiffness))
    return Fail(error, "stiffness", "a finite value >= 0 (N m/rad)", stiffness);
  if (stiffness == 0) {
    if (!FinitePositive(youngs_modulus)) {
      return Fail(error, "youngs_modulus", "a value > 0 (Pa) when stiffness is not given",
                  youngs_modulus);
    }
    if (!FinitePositive(second_moment)) {
      return Fail(error, "second_moment", "a value > 0 (m^4) when stiffness is not given",
                  second_moment);
    }
  }
  if (!FiniteAtLeastZero(length)) return Fail(error, "length", "a finite value >= 0 (m)", length);
  return true;
}

bool JointBacklash::IsValid(std::string* error) const {
  if (joint.empty()) return Fail(error, "joint", "a joint name or \"*\"", 0);
  if (!(width >= 0) || !(width < kMaxBacklashWidth))
    return Fail(error, "width", "a value in [0, 0.5) rad", width);
  if (!FinitePositive(rotor_inertia))
    return Fail(error, "rotor_inertia", "a value > 0 (kg m^2)", rotor_inertia);
  if (!FiniteAtLeastZero(damping))
    return Fail(error, "damping", "a finite value >= 0 (N m s/rad)", damping);
  return true;
}

bool Payload::IsValid(std::string* error) const {
  if (!FiniteAtLeastZero(mass)) return Fail(error, "mass", "a finite value >= 0 (kg)", mass);
  if (!p_tool_com.allFinite()) return Fail(error, "p_tool_com", "finite values (m)", NAN);
  return true;
}

bool SensorOptions::IsValid(std::string* error) const {
  if (!FiniteAtLeastZero(sigma_position))
    return Fail(error, "sigma_position", "a finite value >= 0 (m)", sigma_position);
  if (!FiniteAtLeastZero(sigma_rotation))
    return Fail(error, "sigma_rotation", "a finite value >= 0 (rad)", sigma_rotation);
  if (!PoseInRange(X_meas_base))
    return Fail(error, "X_meas_base", "a finite pose within 1e4 m", NAN);
  if (!PoseInRange(X_tool_marker))
    return Fail(error, "X_tool_marker", "a finite pose within 1e4 m", NAN);
  if (kind != Kind::kPose && kind != Kind::kPosition)
    return Fail(error, "kind", "pose or position", static_cast<int>(kind));
  return true;
}

bool KeepOutBox::IsValid(std::string* error) const {
  if (!PoseInRange(X_base_box)) return Fail(error, "xyz", "a finite pose within 1e4 m", NAN);
  if (!size.allFinite() || (size.array() <= 0).any())
    return Fail(error, "size", "three values > 0 (m)", size.minCoeff());
  return true;
}

bool EnvironmentOptions::IsValid(std::string* error) const {
  if (!std::isfinite(ground_height))
    return Fail(error, "ground.height", "a finite value (m)", ground_height);
  return AllAreValid(keep_out, "keep_out", error);
}

bool SimulationOptions::IsValid(std::string* error) const {
  if (!(dt > 0) || !(dt <= 0.1)) return Fail(error, "dt", "a value in (0, 0.1] s", dt);
  if (!gravity.allFinite()) return Fail(error, "gravity", "finite values", NAN);
  if (!(settle_threshold > 0))
    return Fail(error, "settle_threshold", "a value > 0 (m per step)", settle_threshold);
  if (!(settle_threshold_rotation > 0)) {
    return Fail(error, "settle_threshold_rotation", "a value > 0 (rad per step)",
                settle_threshold_rotation);
  }
  if (settle_steps < 1) return Fail(error, "settle_steps", "an integer >= 1", settle_steps);
  // Caps on the work of one Measure (a never-settling arm runs to max_steps): 50 and 10
  // times the defaults.
  constexpr int kMaxSteps = 1000000, kMaxSolverIterations = 10000;
  if (max_steps < settle_steps || max_steps > kMaxSteps)
    return Fail(error, "max_steps", "an integer in [settle_steps, 1000000]", max_steps);
  if (solver_iterations < 1 || solver_iterations > kMaxSolverIterations)
    return Fail(error, "solver_iterations", "an integer in [1, 10000]", solver_iterations);
  if (!(motor_max_torque > 0))
    return Fail(error, "motor_max_torque", "a value > 0 (N m)", motor_max_torque);
  if (!(motor_position_gain > 0) || !(motor_position_gain <= 1))
    return Fail(error, "motor_position_gain", "a value in (0, 1]", motor_position_gain);
  if (!(motor_velocity_gain > 0) || !(motor_velocity_gain <= 1))
    return Fail(error, "motor_velocity_gain", "a value in (0, 1]", motor_velocity_gain);
  if (settle != Settle::kStatic && settle != Settle::kDynamic)
    return Fail(error, "settle", "static or dynamic", static_cast<int>(settle));
  if (!FinitePositive(bending_damping_ratio))
    return Fail(error, "bending_damping_ratio", "a value > 0", bending_damping_ratio);
  return true;
}

bool TwinOptions::IsValid(std::string* error) const {
  return PartIsValid(geometric, "geometric.", error) &&
         PartIsValid(encoder_offsets, "encoder_offsets.", error) &&
         AllAreValid(bending, "bending", error) && AllAreValid(backlash, "backlash", error) &&
         PartIsValid(payload, "payload.", error) && PartIsValid(sensor, "sensor.", error) &&
         PartIsValid(environment, "environment.", error) &&
         PartIsValid(simulation, "simulation.", error);
}

}  // namespace twincal::twin
