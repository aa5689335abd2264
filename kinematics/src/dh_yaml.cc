// SPDX-License-Identifier: MIT
// The DH YAML robot format (documented in robot_io.h and docs/robot_formats.md).
#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/kinematics/yaml_diagnostics.h"

namespace twincal::kinematics {
namespace {

class DhParser {
 public:
  DhParser(std::string source, LoadOptions options)
      : source_(std::move(source)), options_(std::move(options)) {}

  RobotModel Parse(const std::string& text) {
    const YAML::Node root = LoadYamlMapping(text, source_);
    CheckKeys(
        root, "",
        {"name", "convention", "base_link", "tool_link", "base", "tool", "geometry", "joints"});
    const std::string name = String(root, "name", "", true);
    if (root["convention"]) {
      const std::string c = String(root, "convention", "", true);
      if (c != "standard_dh") {
        throw Error(
            root["convention"], "convention",
            "expected \"standard_dh\" (T = Rz(theta) Tz(d) Tx(a) Rx(alpha)), got \"" + c + "\"");
      }
    }
    DhTable table;
    std::string base_link = root["base_link"] ? String(root, "base_link", "", true) : "base";
    if (root["tool_link"]) table.tool_link = String(root, "tool_link", "", true);
    if (root["base"]) table.X_base_frame0 = Transform(root["base"], "base");
    if (root["tool"]) table.X_framen_tool = Transform(root["tool"], "tool");
    const YAML::Node joints = root["joints"];
    if (!joints) throw ModelError(source_, 1, "joints", "missing required field");
    if (!joints.IsSequence() || joints.size() == 0) {
      throw Error(joints, "joints", "expected a non-empty list of joints");
    }
    std::vector<Body> bodies(joints.size() + 1);
    bodies[0].name = base_link;
    std::set<std::string> names;
    for (size_t i = 0; i < joints.size(); ++i) {
      const YAML::Node j = joints[i];
      const std::string path = "joints[" + std::to_string(i) + "]";
      if (!j.IsMap()) throw Error(j, path, "expected a mapping with the joint's DH row");
      CheckKeys(j, path + ".",
                {"name", "type", "d", "a", "alpha", "theta", "lower", "upper", "velocity", "effort",
                 "link", "mass", "com", "inertia", "radius"});
      DhRow r;
      r.name = String(j, "name", path + ".", true);
      if (!names.insert(r.name).second) {
        throw Error(j["name"], path + ".name", "joint name \"" + r.name + "\" used twice");
      }
      const std::string type = j["type"] ? String(j, "type", path + ".", true) : "revolute";
      if (type == "revolute") {
        r.type = JointType::kRevolute;
      } else if (type == "prismatic") {
        r.type = JointType::kPrismatic;
      } else if (type == "continuous") {
        r.type = JointType::kContinuous;
      } else {
        throw Error(j["type"], path + ".type",
                    "expected revolute, prismatic or continuous, got \"" + type + "\"");
      }
      r.d = Number(j, "d", path + ".", true, "a length in m");
      r.a = Number(j, "a", path + ".", true, "a length in m");
      r.alpha = Number(j, "alpha", path + ".", true, "an angle in rad");
      r.theta_offset = j["theta"] ? Number(j, "theta", path + ".", true, "an angle in rad") : 0.0;
      const bool limited = r.type != JointType::kContinuous;
      const char* unit = r.type == JointType::kPrismatic ? "a position in m" : "an angle in rad";
      if (limited) {
        r.lower = Number(j, "lower", path + ".", true, unit);
        r.upper = Number(j, "upper", path + ".", true, unit);
        if (r.lower > r.upper) {
          std::ostringstream os;
          os << "expected lower <= upper, got lower = " << r.lower << ", upper = " << r.upper;
          throw Error(j["upper"], path + ".upper", os.str());
        }
      }
      if (j["velocity"]) r.velocity_limit = NonNegative(j, "velocity", path + ".");
      if (j["effort"]) r.effort_limit = NonNegative(j, "effort", path + ".");
      Body& body = bodies[i + 1];
      body.name = j["link"] ? String(j, "link", path + ".", true) : r.name + "_link";
      if (j["mass"]) body.inertial.mass = NonNegative(j, "mass", path + ".");
      if (j["com"]) body.inertial.p_body_com = Vector3(j["com"], path + ".com");
      if (j["inertia"]) {
        const YAML::Node in = j["inertia"];
        if (!in.IsSequence() || in.size() != 6) {
          throw Error(in, path + ".inertia", "expected [ixx, iyy, izz, ixy, ixz, iyz] in kg m^2");
        }
        double v[6];
        for (int k = 0; k < 6; ++k) v[k] = Scalar(in[k], path + ".inertia", "a number in kg m^2");
        Eigen::Matrix3d I;
        I << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
        const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
        if (!(ev.minCoeff() > 0.0)) {
          throw Error(in, path + ".inertia", "expected a positive-definite inertia tensor");
        }
        body.inertial.I_com_body = I;
      }
      if (j["radius"]) {
        const double radius = NonNegative(j, "radius", path + ".");
        AddLinkCollider(r, radius, &body);
      }
      table.rows.push_back(r);
    }
    if (root["geometry"]) CopyGeometry(root["geometry"], &bodies);
    return RobotModel::FromDh(name, std::move(table), std::move(bodies));
  }

 private:
  ModelError Error(const YAML::Node& node, const std::string& path, const std::string& msg) const {
    return YamlError(source_, node, path, msg);
  }

  void CheckKeys(const YAML::Node& map, const std::string& prefix,
                 const std::set<std::string>& allowed) const {
    CheckYamlKeys(source_, map, prefix, allowed);
  }

  std::string String(const YAML::Node& map, const char* key, const std::string& prefix,
                     bool required) const {
    const YAML::Node n = map[key];
    if (!n) {
      if (!required) return {};
      throw ModelError(source_, map.Mark().line + 1, prefix + key, "missing required field");
    }
    if (!n.IsScalar() || n.Scalar().empty()) {
      throw Error(n, prefix + key, "expected a non-empty string");
    }
    return n.Scalar();
  }

  double Scalar(const YAML::Node& n, const std::string& path, const std::string& expected) const {
    if (n.IsScalar()) {
      const std::string& s = n.Scalar();
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      // At most 1e9 in magnitude (docs/robots.md): a length of 1e300 m squares to infinity.
      if (end != s.c_str() && *end == '\0' && std::isfinite(v) && std::abs(v) <= 1e9) return v;
    }
    throw Error(n, path,
                "expected " + expected + " (finite, magnitude at most 1e9), got \"" +
                    (n.IsScalar() ? n.Scalar() : "?") + "\"");
  }

  double Number(const YAML::Node& map, const char* key, const std::string& prefix, bool required,
                const std::string& expected) const {
    const YAML::Node n = map[key];
    if (!n) {
      if (!required) return 0.0;
      throw ModelError(source_, map.Mark().line + 1, prefix + key,
                       "missing required field (" + expected + ")");
    }
    return Scalar(n, prefix + key, expected);
  }

  double NonNegative(const YAML::Node& map, const char* key, const std::string& prefix) const {
    const double v = Number(map, key, prefix, true, "a non-negative number");
    if (v < 0) {
      std::ostringstream os;
      os << "expected a non-negative number, got " << v;
      throw Error(map[key], prefix + key, os.str());
    }
    return v;
  }

  Eigen::Vector3d Vector3(const YAML::Node& n, const std::string& path) const {
    if (!n.IsSequence() || n.size() != 3) throw Error(n, path, "expected a list of 3 numbers");
    return {Scalar(n[0], path, "a number"), Scalar(n[1], path, "a number"),
            Scalar(n[2], path, "a number")};
  }

  Eigen::Isometry3d Transform(const YAML::Node& n, const std::string& path) const {
    if (!n.IsMap()) throw Error(n, path, "expected {xyz: [x, y, z], rpy: [r, p, y]}");
    CheckKeys(n, path + ".", {"xyz", "rpy"});
    const Eigen::Vector3d xyz =
        n["xyz"] ? Vector3(n["xyz"], path + ".xyz") : Eigen::Vector3d::Zero();
    const Eigen::Vector3d rpy =
        n["rpy"] ? Vector3(n["rpy"], path + ".rpy") : Eigen::Vector3d::Zero();
    return IsometryFromXyzRpy(xyz, rpy);
  }

  // A cylinder of the given radius from the body origin to the next DH frame's origin (in
  // the body frame: (a, 0, d) for revolute rows, Rz(theta)(a, 0, d) for prismatic ones).
  static void AddLinkCollider(const DhRow& r, double radius, Body* body) {
    Eigen::Vector3d p(r.a, 0.0, r.d);
    if (r.type == JointType::kPrismatic) {
      p = Eigen::AngleAxisd(r.theta_offset, Eigen::Vector3d::UnitZ()) * p;
    }
    Geometry g;
    g.link = body->name;
    const double length = p.norm();
    if (length < 1e-9) {
      g.type = GeometryType::kSphere;
      g.size = {radius, 0.0, 0.0};
    } else {
      g.type = GeometryType::kCylinder;
      g.size = {radius, length, 0.0};
      g.X_body_geometry.linear() =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), p / length)
              .toRotationMatrix();
      g.X_body_geometry.translation() = p / 2.0;
    }
    body->collisions.push_back(g);
    body->visuals.push_back(g);
  }

  // `geometry: FILE.urdf`: the collision and visual shapes of an equivalent URDF (bodies of
  // the same names, whose frames are the DH body frames) replace the radius cylinders.
  void CopyGeometry(const YAML::Node& node, std::vector<Body>* bodies) const {
    if (!node.IsScalar() || node.Scalar().empty()) {
      throw Error(node, "geometry", "expected the path of a URDF file");
    }
    std::filesystem::path path(node.Scalar());
    if (path.is_relative()) path = std::filesystem::path(source_).parent_path() / path;
    LoadOptions o = options_;
    o.base_link = (*bodies)[0].name;
    o.tool_link.clear();
    RobotModel urdf = [&] {
      try {
        return LoadUrdfFile(path.string(), o);
      } catch (const ModelError& e) {
        throw Error(node, "geometry", e.what());
      }
    }();
    if (urdf.bodies().size() != bodies->size()) {
      throw Error(node, "geometry",
                  "expected a URDF with " + std::to_string(bodies->size() - 1) +
                      " movable joints, got " + std::to_string(urdf.num_joints()));
    }
    for (size_t i = 0; i < bodies->size(); ++i) {
      if (urdf.bodies()[i].name != (*bodies)[i].name) {
        throw Error(node, "geometry",
                    "body " + std::to_string(i) + " is named '" + urdf.bodies()[i].name +
                        "' in the URDF and '" + (*bodies)[i].name + "' here");
      }
      (*bodies)[i].collisions = urdf.bodies()[i].collisions;
      (*bodies)[i].visuals = urdf.bodies()[i].visuals;
    }
  }

  std::string source_;
  LoadOptions options_;
};

}  // namespace

RobotModel LoadDhYamlString(const std::string& yaml, const LoadOptions& options,
                            const std::string& source_name) {
  RobotModel model = DhParser(source_name, options).Parse(yaml);
  // A DH table fixes its chain: a base or tool link asked for (--base, --tool, robot.base_link,
  // robot.tool_link) must be the table's own, not silently ignored.
  if (!options.base_link.empty() && options.base_link != model.base_link()) {
    throw ModelError(source_name, 1, "base link '" + options.base_link + "'",
                     "no such link in the DH robot (its base link is '" + model.base_link() +
                         "'; a DH table fixes the chain)");
  }
  if (!options.tool_link.empty() && options.tool_link != model.tool_link()) {
    throw ModelError(source_name, 1, "tool link '" + options.tool_link + "'",
                     "no such link in the DH robot (its tool link is '" + model.tool_link() +
                         "'; a DH table fixes the chain)");
  }
  return model;
}

RobotModel LoadDhYamlFile(const std::string& path, const LoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError(path, 0, "", "cannot open the file for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  return LoadDhYamlString(ss.str(), options, path);
}

}  // namespace twincal::kinematics
