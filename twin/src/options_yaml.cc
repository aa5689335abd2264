// SPDX-License-Identifier: MIT
// The twin options file, one field table per section on the project's YAML reader.
#include "twincal/twin/options_yaml.h"

#include <climits>
#include <filesystem>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/pose.h"

namespace twincal::twin {

using kinematics::BoolField;
using kinematics::CustomField;
using kinematics::EnumField;
using kinematics::Field;
using kinematics::IntegerField;
using kinematics::ListField;
using kinematics::NumberField;
using kinematics::PoseField;
using kinematics::RenamedField;
using kinematics::Required;
using kinematics::SectionField;
using kinematics::StringField;
using kinematics::Vector3Field;
using kinematics::VectorField;
using kinematics::YamlReader;

namespace {

// NaN and infinity are left to IsValid's messages; a finite 1e300 (a sensor sigma, a mass)
// would turn measurements into 1e299 or overflow, so every number is capped at 1e15 (a
// Young's modulus in Pa stays far below). docs/twin_options.md.
constexpr kinematics::NumberLimits kTwinNumbers{15, false};

Field IntField(const char* key, int* out, const char* expected) {
  return IntegerField(key, out, expected, INT_MIN, INT_MAX);
}

/// Applies the range checks of TwinOptions::IsValid, reporting the line of `root`'s
/// first-level key named in the error field.
void Validate(const TwinOptions& o, const YAML::Node& root, YamlReader& r) {
  std::string error;
  if (o.IsValid(&error)) return;
  const std::string top = error.substr(0, error.find_first_of(".[:"));
  const YAML::Node where = root[top] ? root[top] : root;
  const size_t colon = error.find(": ");
  r.Error(where, error.substr(0, colon), error.substr(colon + 2));
}

}  // namespace

std::vector<Field> GeometricFields(GeometricPerturbation* g, const std::string& base_dir) {
  using P = GeometricPerturbation::Parameters;
  return {
      EnumField<P>("parameters", {{"none", P::kNone}, {"origin", P::kOrigin}, {"dh", P::kDh}},
                   &g->parameters),
      VectorField("delta", &g->delta, "a parameter error (m or rad)"),
      VectorField("bounds", &g->bounds, "a half-width (m or rad)"),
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

TwinOptions LoadTwinOptionsString(const std::string& yaml, const std::string& source_name,
                                  const std::string& base_dir) {
  YamlReader r(source_name, kTwinNumbers);
  const YAML::Node root = r.Parse(yaml);
  TwinOptions o;
  if (!root.IsDefined() || root.IsNull()) return o;
  auto bind_list = [](auto fields_of) {
    return [fields_of](YamlReader& rd, const YAML::Node& e, const std::string& path, size_t,
                       auto* item) { rd.BindFields(e, path, fields_of(item)); };
  };
  r.BindFields(
      root, "",
      {SectionField("geometric", GeometricFields(&o.geometric, base_dir)),
       SectionField("encoder_offsets", EncoderOffsetFields(&o.encoder_offsets)),
       ListField<LinkBending>("bending", &o.bending, "links", bind_list(BendingFields)),
       ListField<JointBacklash>("backlash", &o.backlash, "joints", bind_list(BacklashFields)),
       SectionField("payload", PayloadFields(&o.payload)),
       SectionField("sensor", SensorFields(&o.sensor)),
       SectionField("environment", EnvironmentFields(&o.environment)),
       SectionField("simulation", SimulationFields(&o.simulation))});
  r.ThrowIfErrors();
  Validate(o, root, r);
  r.ThrowIfErrors();
  return o;
}

TwinOptions LoadTwinOptionsFile(const std::string& path) {
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  return LoadTwinOptionsString(YamlReader::ReadFile(path), path, base_dir);
}

}  // namespace twincal::twin
