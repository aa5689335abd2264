// SPDX-License-Identifier: MIT
// Each part of the twin's options: its robot-independent range checks (IsValid; TwinOptions
// runs them in turn and prefixes the field with the part's path) and its YAML field table
// (options_yaml.h), read by the twin options file and by scenarios alike.
#include "twincal/twin/twin_options.h"

#include <climits>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "twincal/kinematics/pose.h"
#include "twincal/twin/options_yaml.h"

namespace twincal::twin {

using kinematics::CustomField;
using kinematics::EnumField;
using kinematics::Field;
using kinematics::IntegerField;
using kinematics::ListField;
using kinematics::NumberField;
using kinematics::PoseField;
using kinematics::RenamedField;
using kinematics::Required;
using kinematics::StringField;
using kinematics::Vector3Field;
using kinematics::VectorField;
using kinematics::YamlReader;

namespace {

Field IntField(const char* key, int* out, const char* expected) {
  return IntegerField(key, out, expected, INT_MIN, INT_MAX);
}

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
  if (!FiniteAtLeastZero(scale)) return Fail(error, "scale", "a finite factor >= 0", scale);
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
  if (!(std::abs(scale_error) < 0.1))
    return Fail(error, "scale_error", "a relative error in (-0.1, 0.1)", scale_error);
  if (!PoseInRange(X_meas_base))
    return Fail(error, "X_meas_base", "a finite pose within 1e4 m", NAN);
  if (!PoseInRange(X_tool_marker))
    return Fail(error, "X_tool_marker", "a finite pose within 1e4 m", NAN);
  if (kind != Kind::kPose && kind != Kind::kPosition)
    return Fail(error, "kind", "pose or position", static_cast<int>(kind));
  return true;
}

Eigen::Isometry3d SensorOptions::Report(const Eigen::Isometry3d& X_meas_marker,
                                        const Eigen::Vector3d& n_position,
                                        const Eigen::Vector3d& n_rotation) const {
  Eigen::Isometry3d X = X_meas_marker;
  X.translation() = (1.0 + scale_error) * X.translation() + sigma_position * n_position;
  if (position_only()) {
    X.linear().setIdentity();
  } else {
    X.linear() = kinematics::RotationExp(sigma_rotation * n_rotation) * X.linear();
  }
  return X;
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

// ---- the YAML field tables (options_yaml.h)

std::vector<Field> GeometricFields(GeometricPerturbation* g, const std::string& base_dir) {
  using P = GeometricPerturbation::Parameters;
  return {
      EnumField<P>("parameters", {{"none", P::kNone}, {"origin", P::kOrigin}, {"dh", P::kDh}},
                   &g->parameters),
      VectorField("delta", &g->delta, "a parameter error (m or rad)"),
      VectorField("bounds", &g->bounds, "a half-width (m or rad)"),
      NumberField("scale", &g->scale, "a factor"),
      CustomField("bounds_file",
                  [=](YamlReader& r, const YAML::Node& v, const std::string& path) {
                    const auto name = r.String(v, path, "a file name");
                    if (!name) return;
                    std::filesystem::path f = *name;
                    if (f.is_relative() && !base_dir.empty())
                      f = std::filesystem::path(base_dir) / f;
                    g->bounds_file = f.string();
                  }),
  };
}

std::vector<Field> EncoderOffsetFields(EncoderOffsets* e) {
  return {VectorField("values", &e->values, "an offset in rad or m"),
          NumberField("bound", &e->bound, "a half-width in rad or m")};
}

std::vector<Field> BendingFields(LinkBending* b) {
  return {Required(StringField("link", &b->link, "a link name"), "a link name or \"*\""),
          NumberField("stiffness", &b->stiffness, "a stiffness in N m/rad"),
          NumberField("youngs_modulus", &b->youngs_modulus, "a Young's modulus in Pa"),
          NumberField("second_moment", &b->second_moment, "a second moment of area in m^4"),
          NumberField("length", &b->length, "a length in m")};
}

std::vector<Field> BacklashFields(JointBacklash* b) {
  return {Required(StringField("joint", &b->joint, "a joint name"), "a joint name or \"*\""),
          Required(NumberField("width", &b->width, "a width in rad"), "rad"),
          NumberField("rotor_inertia", &b->rotor_inertia, "an inertia in kg m^2"),
          NumberField("damping", &b->damping, "a damping in N m s/rad")};
}

std::vector<Field> PayloadFields(Payload* p) {
  return {NumberField("mass", &p->mass, "a mass in kg"),
          RenamedField("p_tool_mass",
                       Vector3Field("p_tool_com", &p->p_tool_com, "a position in m (tool frame)")),
          Vector3Field("p_tool_com", &p->p_tool_com, "a position in m (tool frame)")};
}

std::vector<Field> SensorFields(SensorOptions* s) {
  using K = SensorOptions::Kind;
  return {EnumField<K>("kind", {{"pose", K::kPose}, {"position", K::kPosition}}, &s->kind),
          NumberField("sigma_position", &s->sigma_position, "a standard deviation in m"),
          RenamedField("sigma_orientation", NumberField("sigma_rotation", &s->sigma_rotation,
                                                        "a standard deviation in rad")),
          NumberField("sigma_rotation", &s->sigma_rotation, "a standard deviation in rad"),
          NumberField("scale_error", &s->scale_error, "a relative length error"),
          RenamedField("X_tracker_base", PoseField("X_meas_base", &s->X_meas_base)),
          PoseField("X_meas_base", &s->X_meas_base),
          PoseField("X_tool_marker", &s->X_tool_marker)};
}

std::vector<Field> EnvironmentFields(EnvironmentOptions* env) {
  auto bind_box = [](YamlReader& r, const YAML::Node& e, const std::string& path, size_t i,
                     KeepOutBox* b) {
    b->name = "box" + std::to_string(i);
    Eigen::Vector3d xyz = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
    r.BindFields(
        e, path,
        {StringField("name", &b->name), Vector3Field("xyz", &xyz, "a position in m"),
         Vector3Field("rpy", &rpy, "an angle in rad"),
         Required(Vector3Field("size", &b->size, "an extent in m"), "three extents in m")});
    b->X_base_box = kinematics::IsometryFromXyzRpy(xyz, rpy);
  };
  return {
      CustomField("ground",
                  [env](YamlReader& r, const YAML::Node& g, const std::string& path) {
                    env->ground = r.BindFields(
                        g, path, {NumberField("height", &env->ground_height, "a height in m")});
                  }),
      ListField<KeepOutBox>("keep_out", &env->keep_out, "boxes", bind_box),
  };
}

std::vector<Field> SimulationFields(SimulationOptions* s) {
  using S = SimulationOptions::Settle;
  return {
      EnumField<S>("settle", {{"static", S::kStatic}, {"dynamic", S::kDynamic}}, &s->settle),
      NumberField("dt", &s->dt, "a time step in s"),
      Vector3Field("gravity", &s->gravity, "an acceleration in m/s^2 (base frame)"),
      NumberField("settle_threshold", &s->settle_threshold, "a motion in m per step"),
      NumberField("settle_threshold_rotation", &s->settle_threshold_rotation,
                  "a rotation in rad per step"),
      IntField("settle_steps", &s->settle_steps, "an integer"),
      IntField("max_steps", &s->max_steps, "an integer"),
      IntField("solver_iterations", &s->solver_iterations, "an integer"),
      NumberField("motor_max_torque", &s->motor_max_torque, "a torque in N m"),
      NumberField("motor_position_gain", &s->motor_position_gain, "a gain"),
      NumberField("motor_velocity_gain", &s->motor_velocity_gain, "a gain"),
      NumberField("bending_damping_ratio", &s->bending_damping_ratio, "a damping ratio"),
  };
}

}  // namespace twincal::twin
