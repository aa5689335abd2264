// SPDX-License-Identifier: MIT
// The DH YAML robot format (documented in robot_io.h and docs/robot_formats.md), on the
// project's YAML reader: every problem of the file is reported at once.
#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/kinematics/yaml_reader.h"

namespace twincal::kinematics {
namespace {

// A name: a non-empty string.
Field NameField(const char* key, std::string* out) {
  return CustomField(key, [out](YamlReader& r, const YAML::Node& v, const std::string& path) {
    if (!v.IsScalar() || v.Scalar().empty()) {
      r.Error(v, path, "expected a non-empty string, got " + r.Describe(v));
      return;
    }
    *out = v.Scalar();
  });
}

class DhParser {
 public:
  DhParser(std::string source, LoadOptions options)
      : r_(source), source_(std::move(source)), options_(std::move(options)) {}

  RobotModel Parse(const std::string& text) {
    const YAML::Node root = r_.Parse(text);
    if (!root.IsMap()) {
      r_.Error(1, "", "expected a mapping at the top level, got " + r_.Describe(root));
      r_.ThrowIfErrors();
    }
    std::string name, convention = "standard_dh", base_link = "base";
    DhTable table;
    r_.BindFields(root, "",
                  {Required(NameField("name", &name), ""), NameField("convention", &convention),
                   NameField("base_link", &base_link), NameField("tool_link", &table.tool_link),
                   PoseField("base", &table.X_base_frame0), PoseField("tool", &table.X_framen_tool),
                   ReadElsewhere("geometry"), Required(ReadElsewhere("joints"), "")});
    if (root["convention"] && convention != "standard_dh") {
      r_.Error(root["convention"], "convention",
               "expected \"standard_dh\" (T = Rz(theta) Tz(d) Tx(a) Rx(alpha)), got \"" +
                   convention + "\"");
    }
    const YAML::Node joints = root["joints"];
    if (joints && (!joints.IsSequence() || joints.size() == 0))
      r_.Error(joints, "joints", "expected a non-empty list of joints, got " + r_.Describe(joints));
    std::vector<Body> bodies(1);
    bodies[0].name = base_link;
    std::set<std::string> names;
    // A missing key is an invalid node, on which IsSequence() throws: test it first.
    for (size_t i = 0; joints && joints.IsSequence() && i < joints.size(); ++i) {
      DhRow row;
      bodies.emplace_back();
      BindJoint(joints[i], YamlReader::Index("joints", i), &row, &bodies.back(), &names);
      table.rows.push_back(row);
    }
    r_.ThrowIfErrors();
    if (root["geometry"]) CopyGeometry(root["geometry"], &bodies);
    return RobotModel::FromDh(name, std::move(table), std::move(bodies));
  }

 private:
  ModelError Error(const YAML::Node& node, const std::string& path, const std::string& msg) const {
    return ModelError(source_, YamlReader::Line(node), path, msg);
  }

  // joints[i]: the DH row and its body.
  void BindJoint(const YAML::Node& j, const std::string& path, DhRow* r, Body* body,
                 std::set<std::string>* names) {
    JointType type = JointType::kRevolute;
    std::string link;
    double radius = -1;
    Eigen::VectorXd inertia;
    const char* kLength = "a length in m";
    const char* kAngle = "an angle in rad";
    // lower and upper: a position in m for a prismatic joint; read after the type.
    const bool is_map = r_.BindFields(
        j, path,
        {Required(NameField("name", &r->name), ""),
         EnumField<JointType>("type",
                              {{"revolute", JointType::kRevolute},
                               {"prismatic", JointType::kPrismatic},
                               {"continuous", JointType::kContinuous}},
                              &type),
         Required(NumberField("d", &r->d, kLength), kLength),
         Required(NumberField("a", &r->a, kLength), kLength),
         Required(NumberField("alpha", &r->alpha, kAngle), kAngle),
         NumberField("theta", &r->theta_offset, kAngle), ReadElsewhere("lower"),
         ReadElsewhere("upper"),
         NumberField("velocity", &r->velocity_limit, "a non-negative number", kNonNegative),
         NumberField("effort", &r->effort_limit, "a non-negative number", kNonNegative),
         NameField("link", &link),
         NumberField("mass", &body->inertial.mass, "a non-negative number", kNonNegative),
         Vector3Field("com", &body->inertial.p_body_com, "a position in m"),
         VectorField("inertia", &inertia, "a moment of inertia in kg m^2", 6),
         NumberField("radius", &radius, "a non-negative number", kNonNegative)});
    if (!is_map) return;
    r->type = type;
    if (!r->name.empty() && !names->insert(r->name).second)
      r_.Error(j["name"], path + ".name", "joint name \"" + r->name + "\" used twice");
    if (type != JointType::kContinuous) BindLimits(j, path, r);
    body->name = link.empty() ? r->name + "_link" : link;
    if (inertia.size() == 6) {
      Eigen::Matrix3d I;
      I << inertia[0], inertia[3], inertia[4], inertia[3], inertia[1], inertia[5], inertia[4],
          inertia[5], inertia[2];
      const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
      if (ev.minCoeff() > 0.0)
        body->inertial.I_com_body = I;
      else
        r_.Error(j["inertia"], path + ".inertia", "expected a positive-definite inertia tensor");
    }
    if (radius >= 0) AddLinkCollider(*r, radius, body);
  }

  // lower <= upper, both required for a revolute or prismatic joint.
  void BindLimits(const YAML::Node& j, const std::string& path, DhRow* r) {
    const char* unit = r->type == JointType::kPrismatic ? "a position in m" : "an angle in rad";
    double lower = 0, upper = 0;
    const size_t before = r_.num_problems();
    r_.BindField(j, path, Required(NumberField("lower", &lower, unit), unit));
    r_.BindField(j, path, Required(NumberField("upper", &upper, unit), unit));
    if (r_.num_problems() != before) return;
    r->lower = lower;
    r->upper = upper;
    if (lower > upper) {
      std::ostringstream os;
      os << "expected lower <= upper, got lower = " << lower << ", upper = " << upper;
      r_.Error(j["upper"], path + ".upper", os.str());
    }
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

  YamlReader r_;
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
  return LoadDhYamlString(YamlReader::ReadFile(path), options, path);
}

}  // namespace twincal::kinematics
