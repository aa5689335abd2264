// SPDX-License-Identifier: MIT
#include "twincal/twin/options_yaml.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/pose.h"
#include "twincal/kinematics/yaml_diagnostics.h"

namespace twincal::twin {
namespace {

using kinematics::ModelError;

constexpr double kMaxMagnitude = 1e15;  // of any number in a twin options file

struct Reader {
  std::string source;
  std::string base_dir;

  [[noreturn]] void Throw(const YAML::Node& node, const std::string& field,
                          const std::string& message) const {
    const int line = node.IsDefined() ? node.Mark().line + 1 : 0;
    throw ModelError(source, line, field, message);
  }

  void CheckMap(const YAML::Node& node, const std::string& field,
                const std::set<std::string>& allowed) const {
    if (!node.IsMap()) Throw(node, field, "expected a mapping");
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (!allowed.count(key)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Throw(kv.first, field.empty() ? key : field + "." + key,
              "unknown key (allowed: " + list + ")");
      }
    }
  }

  double Double(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Throw(node, field, "expected a number");
    double v = 0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      Throw(node, field, "expected a number, got '" + node.Scalar() + "'");
    }
    // NaN and infinity are left to IsValid's messages; a finite 1e300 (a sensor sigma, a
    // mass) would turn measurements into 1e299 or overflow, so every number is capped (a
    // Young's modulus in Pa stays far below). docs/twin_options.md.
    if (std::isfinite(v) && std::abs(v) > kMaxMagnitude)
      Throw(node, field,
            "expected a number of magnitude at most 1e15, got '" + node.Scalar() + "'");
    return v;
  }

  int Int(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Throw(node, field, "expected an integer");
    try {
      return node.as<int>();
    } catch (const YAML::Exception&) {
      Throw(node, field, "expected an integer, got '" + node.Scalar() + "'");
    }
  }

  std::string String(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Throw(node, field, "expected a string");
    return node.Scalar();
  }

  Eigen::VectorXd Vector(const YAML::Node& node, const std::string& field, int size = -1) const {
    if (!node.IsSequence()) Throw(node, field, "expected a list of numbers");
    if (size >= 0 && static_cast<int>(node.size()) != size) {
      Throw(node, field,
            "expected " + std::to_string(size) + " numbers, got " + std::to_string(node.size()));
    }
    Eigen::VectorXd v(node.size());
    for (size_t i = 0; i < node.size(); ++i) {
      v[i] = Double(node[i], field + "[" + std::to_string(i) + "]");
    }
    return v;
  }

  Eigen::Vector3d Vector3(const YAML::Node& node, const std::string& field) const {
    return Vector(node, field, 3);
  }

  /// {xyz: [..], rpy: [..]} (both optional).
  Eigen::Isometry3d Pose(const YAML::Node& node, const std::string& field) const {
    CheckMap(node, field, {"xyz", "rpy"});
    Eigen::Vector3d xyz = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
    if (node["xyz"]) xyz = Vector3(node["xyz"], field + ".xyz");
    if (node["rpy"]) rpy = Vector3(node["rpy"], field + ".rpy");
    return kinematics::IsometryFromXyzRpy(xyz, rpy);
  }

  /// Applies the range checks of TwinOptions::IsValid, reporting the line of `root`'s
  /// first-level key named in the error field.
  void Validate(const TwinOptions& o, const YAML::Node& root) const {
    std::string error;
    if (o.IsValid(&error)) return;
    const std::string top = error.substr(0, error.find_first_of(".[:"));
    const YAML::Node where = root[top] ? root[top] : root;
    const size_t colon = error.find(": ");
    Throw(where, error.substr(0, colon), error.substr(colon + 2));
  }

  /// One of `names` (string to value); the error lists them ("expected a, b or c").
  template <typename E>
  E Enum(const YAML::Node& node, const std::string& field,
         const std::vector<std::pair<std::string, E>>& names) const {
    const std::string v = String(node, field);
    std::string list;
    for (size_t i = 0; i < names.size(); ++i) {
      if (names[i].first == v) return names[i].second;
      list += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i].first;
    }
    Throw(node, field, "expected " + list + ", got '" + v + "'");
  }

  void ParseGeometric(const YAML::Node& n, GeometricPerturbation* g) const {
    using P = GeometricPerturbation::Parameters;
    CheckMap(n, "geometric", {"parameters", "delta", "bounds", "bounds_file"});
    if (n["parameters"]) {
      g->parameters = Enum<P>(n["parameters"], "geometric.parameters",
                              {{"none", P::kNone}, {"origin", P::kOrigin}, {"dh", P::kDh}});
    }
    if (n["delta"]) g->delta = Vector(n["delta"], "geometric.delta");
    if (n["bounds"]) g->bounds = Vector(n["bounds"], "geometric.bounds");
    if (n["bounds_file"]) {
      std::filesystem::path f = String(n["bounds_file"], "geometric.bounds_file");
      if (f.is_relative() && !base_dir.empty()) f = std::filesystem::path(base_dir) / f;
      g->bounds_file = f.string();
    }
  }

  void ParseEncoderOffsets(const YAML::Node& n, EncoderOffsets* e) const {
    CheckMap(n, "encoder_offsets", {"values", "bound"});
    if (n["values"]) e->values = Vector(n["values"], "encoder_offsets.values");
    if (n["bound"]) e->bound = Double(n["bound"], "encoder_offsets.bound");
  }

  void ParseBending(const YAML::Node& n, std::vector<LinkBending>* out) const {
    if (!n.IsSequence()) Throw(n, "bending", "expected a list of links");
    for (size_t i = 0; i < n.size(); ++i) {
      const std::string f = "bending[" + std::to_string(i) + "]";
      const YAML::Node e = n[i];
      CheckMap(e, f, {"link", "stiffness", "youngs_modulus", "second_moment", "length"});
      LinkBending b;
      if (!e["link"]) Throw(e, f + ".link", "missing (a link name or \"*\")");
      b.link = String(e["link"], f + ".link");
      if (e["stiffness"]) b.stiffness = Double(e["stiffness"], f + ".stiffness");
      if (e["youngs_modulus"])
        b.youngs_modulus = Double(e["youngs_modulus"], f + ".youngs_modulus");
      if (e["second_moment"]) b.second_moment = Double(e["second_moment"], f + ".second_moment");
      if (e["length"]) b.length = Double(e["length"], f + ".length");
      out->push_back(b);
    }
  }

  void ParseBacklash(const YAML::Node& n, std::vector<JointBacklash>* out) const {
    if (!n.IsSequence()) Throw(n, "backlash", "expected a list of joints");
    for (size_t i = 0; i < n.size(); ++i) {
      const std::string f = "backlash[" + std::to_string(i) + "]";
      const YAML::Node e = n[i];
      CheckMap(e, f, {"joint", "width", "rotor_inertia", "damping"});
      JointBacklash b;
      if (!e["joint"]) Throw(e, f + ".joint", "missing (a joint name or \"*\")");
      b.joint = String(e["joint"], f + ".joint");
      if (!e["width"]) Throw(e, f + ".width", "missing (rad)");
      b.width = Double(e["width"], f + ".width");
      if (e["rotor_inertia"]) b.rotor_inertia = Double(e["rotor_inertia"], f + ".rotor_inertia");
      if (e["damping"]) b.damping = Double(e["damping"], f + ".damping");
      out->push_back(b);
    }
  }

  void ParsePayload(const YAML::Node& n, Payload* p) const {
    CheckMap(n, "payload", {"mass", "p_tool_mass"});
    if (n["mass"]) p->mass = Double(n["mass"], "payload.mass");
    if (n["p_tool_mass"]) p->p_tool_mass = Vector3(n["p_tool_mass"], "payload.p_tool_mass");
  }

  void ParseSensor(const YAML::Node& n, SensorOptions* s) const {
    using K = SensorOptions::Kind;
    CheckMap(n, "sensor",
             {"kind", "sigma_position", "sigma_orientation", "X_tracker_base", "X_tool_marker"});
    if (n["kind"])
      s->kind = Enum<K>(n["kind"], "sensor.kind", {{"pose", K::kPose}, {"position", K::kPosition}});
    if (n["sigma_position"])
      s->sigma_position = Double(n["sigma_position"], "sensor.sigma_position");
    if (n["sigma_orientation"])
      s->sigma_orientation = Double(n["sigma_orientation"], "sensor.sigma_orientation");
    if (n["X_tracker_base"]) s->X_tracker_base = Pose(n["X_tracker_base"], "sensor.X_tracker_base");
    if (n["X_tool_marker"]) s->X_tool_marker = Pose(n["X_tool_marker"], "sensor.X_tool_marker");
  }

  void ParseEnvironment(const YAML::Node& n, EnvironmentOptions* env) const {
    CheckMap(n, "environment", {"ground", "keep_out"});
    if (const YAML::Node g = n["ground"]) {
      CheckMap(g, "environment.ground", {"height"});
      env->ground = true;
      if (g["height"]) env->ground_height = Double(g["height"], "environment.ground.height");
    }
    const YAML::Node k = n["keep_out"];
    if (!k) return;
    if (!k.IsSequence()) Throw(k, "environment.keep_out", "expected a list of boxes");
    for (size_t i = 0; i < k.size(); ++i) {
      const std::string f = "environment.keep_out[" + std::to_string(i) + "]";
      const YAML::Node e = k[i];
      CheckMap(e, f, {"name", "xyz", "rpy", "size"});
      KeepOutBox b;
      b.name = e["name"] ? String(e["name"], f + ".name") : "box" + std::to_string(i);
      Eigen::Vector3d xyz = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
      if (e["xyz"]) xyz = Vector3(e["xyz"], f + ".xyz");
      if (e["rpy"]) rpy = Vector3(e["rpy"], f + ".rpy");
      b.X_base_box = kinematics::IsometryFromXyzRpy(xyz, rpy);
      if (!e["size"]) Throw(e, f + ".size", "missing (three extents in m)");
      b.size = Vector3(e["size"], f + ".size");
      env->keep_out.push_back(b);
    }
  }

  void ParseSimulation(const YAML::Node& n, SimulationOptions* s) const {
    using S = SimulationOptions::Settle;
    CheckMap(n, "simulation",
             {"settle", "dt", "gravity", "settle_threshold", "settle_threshold_rotation",
              "settle_steps", "max_steps", "solver_iterations", "motor_max_torque",
              "motor_position_gain", "motor_velocity_gain", "bending_damping_ratio"});
    if (n["settle"]) {
      s->settle = Enum<S>(n["settle"], "simulation.settle",
                          {{"static", S::kStatic}, {"dynamic", S::kDynamic}});
    }
    if (n["dt"]) s->dt = Double(n["dt"], "simulation.dt");
    if (n["gravity"]) s->gravity = Vector3(n["gravity"], "simulation.gravity");
    if (n["settle_threshold"])
      s->settle_threshold = Double(n["settle_threshold"], "simulation.settle_threshold");
    if (n["settle_threshold_rotation"]) {
      s->settle_threshold_rotation =
          Double(n["settle_threshold_rotation"], "simulation.settle_threshold_rotation");
    }
    if (n["settle_steps"]) s->settle_steps = Int(n["settle_steps"], "simulation.settle_steps");
    if (n["max_steps"]) s->max_steps = Int(n["max_steps"], "simulation.max_steps");
    if (n["solver_iterations"])
      s->solver_iterations = Int(n["solver_iterations"], "simulation.solver_iterations");
    if (n["motor_max_torque"])
      s->motor_max_torque = Double(n["motor_max_torque"], "simulation.motor_max_torque");
    if (n["motor_position_gain"])
      s->motor_position_gain = Double(n["motor_position_gain"], "simulation.motor_position_gain");
    if (n["motor_velocity_gain"])
      s->motor_velocity_gain = Double(n["motor_velocity_gain"], "simulation.motor_velocity_gain");
    if (n["bending_damping_ratio"]) {
      s->bending_damping_ratio =
          Double(n["bending_damping_ratio"], "simulation.bending_damping_ratio");
    }
  }

  TwinOptions Parse(const YAML::Node& root) const {
    TwinOptions o;
    if (!root.IsDefined() || root.IsNull()) return o;
    CheckMap(root, "",
             {"geometric", "encoder_offsets", "bending", "backlash", "payload", "sensor",
              "environment", "simulation"});
    if (const YAML::Node n = root["geometric"]) ParseGeometric(n, &o.geometric);
    if (const YAML::Node n = root["encoder_offsets"]) ParseEncoderOffsets(n, &o.encoder_offsets);
    if (const YAML::Node n = root["bending"]) ParseBending(n, &o.bending);
    if (const YAML::Node n = root["backlash"]) ParseBacklash(n, &o.backlash);
    if (const YAML::Node n = root["payload"]) ParsePayload(n, &o.payload);
    if (const YAML::Node n = root["sensor"]) ParseSensor(n, &o.sensor);
    if (const YAML::Node n = root["environment"]) ParseEnvironment(n, &o.environment);
    if (const YAML::Node n = root["simulation"]) ParseSimulation(n, &o.simulation);
    Validate(o, root);
    return o;
  }
};

}  // namespace

TwinOptions LoadTwinOptionsString(const std::string& yaml, const std::string& source_name,
                                  const std::string& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::ParserException& e) {
    throw ModelError(source_name, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ModelError(source_name, e.mark.line + 1, "", "YAML error: " + e.msg);
  }
  kinematics::CheckNoDuplicateKeys(root, source_name);
  return Reader{source_name, base_dir}.Parse(root);
}

TwinOptions LoadTwinOptionsFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ModelError(path, 0, "", "cannot open the twin options file");
  std::stringstream ss;
  ss << in.rdbuf();
  return LoadTwinOptionsString(ss.str(), path, std::filesystem::path(path).parent_path().string());
}

}  // namespace twincal::twin
