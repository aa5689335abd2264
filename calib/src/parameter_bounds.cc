// SPDX-License-Identifier: MIT
#include "twincal/calib/parameter_bounds.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/yaml_diagnostics.h"

namespace twincal::calib {

using kinematics::ModelError;
using kinematics::RobotModel;

ParameterBounds ParameterBounds::Unbounded(int size) {
  const double inf = std::numeric_limits<double>::infinity();
  return {Eigen::VectorXd::Constant(size, -inf), Eigen::VectorXd::Constant(size, inf)};
}

ParameterBounds ParameterBounds::Symmetric(const Eigen::VectorXd& bound) { return {-bound, bound}; }

bool ParameterBounds::IsValid(std::string* error) const {
  std::ostringstream os;
  if (lower_delta.size() != upper_delta.size()) {
    os << "lower_delta has " << lower_delta.size() << " entries, upper_delta "
       << upper_delta.size();
  } else {
    for (Eigen::Index i = 0; i < lower_delta.size(); ++i) {
      if (std::isnan(lower_delta[i]) || std::isnan(upper_delta[i]) || lower_delta[i] > 0 ||
          upper_delta[i] < 0) {
        os << "entry " << i << ": expected lower_delta <= 0 <= upper_delta, got [" << lower_delta[i]
           << ", " << upper_delta[i] << "]";
        break;
      }
    }
  }
  if (os.str().empty()) return true;
  if (error) *error = os.str();
  return false;
}

namespace {

class BoundsParser {
 public:
  BoundsParser(std::string source, const RobotModel& model)
      : source_(std::move(source)), model_(model) {}

  ParameterBounds Parse(const std::string& text) {
    const YAML::Node root = kinematics::LoadYamlMapping(text, source_);
    CheckKeys(root, "", {"robot", "source", "units", "joints"});
    if (root["robot"]) {
      const YAML::Node r = root["robot"];
      if (!r.IsScalar() || r.Scalar() != model_.name()) {
        throw Error(r, "robot",
                    "expected the robot \"" + model_.name() + "\" being calibrated, got \"" +
                        (r.IsScalar() ? r.Scalar() : "?") + "\"");
      }
    }
    if (root["units"]) CheckUnits(root["units"]);
    const YAML::Node joints = root["joints"];
    if (!joints) throw ModelError(source_, 1, "joints", "missing required field");
    if (!joints.IsSequence()) throw Error(joints, "joints", "expected a list of joints");

    std::map<std::string, int> index;
    const auto& rows = model_.dh()->rows;
    for (size_t i = 0; i < rows.size(); ++i) index[rows[i].name] = static_cast<int>(i);

    ParameterBounds bounds =
        ParameterBounds::Unbounded(RobotModel::kDhParamsPerJoint * model_.num_joints());
    std::set<std::string> seen;
    for (size_t k = 0; k < joints.size(); ++k) {
      const YAML::Node j = joints[k];
      const std::string path = "joints[" + std::to_string(k) + "]";
      if (!j.IsMap()) throw Error(j, path, "expected {name: J, d: M, a: M, alpha: RAD}");
      CheckKeys(j, path + ".", {"name", "d", "a", "alpha", "theta"});
      if (!j["name"]) throw Error(j, path + ".name", "missing required field");
      const std::string name = j["name"].IsScalar() ? j["name"].Scalar() : "";
      const auto it = index.find(name);
      if (it == index.end()) {
        std::string list;
        for (const auto& r : rows) list += (list.empty() ? "" : ", ") + r.name;
        throw Error(j["name"], path + ".name",
                    "robot \"" + model_.name() + "\" has no joint \"" + name +
                        "\"; expected one of: " + list);
      }
      if (!seen.insert(name).second) {
        throw Error(j["name"], path + ".name", "joint \"" + name + "\" given twice");
      }
      const int base = RobotModel::kDhParamsPerJoint * it->second;
      static const char* kFields[] = {"d", "a", "alpha", "theta"};
      static const char* kUnits[] = {"m", "m", "rad", "rad"};
      for (int f = 0; f < 4; ++f) {
        const YAML::Node v = j[kFields[f]];
        if (!v) {
          if (f == 3) continue;  // theta: unbounded
          throw Error(
              j, path + "." + kFields[f],
              std::string("missing required field (a non-negative bound in ") + kUnits[f] + ")");
        }
        const double b = NonNegative(v, path + "." + kFields[f], kUnits[f]);
        bounds.lower_delta[base + f] = -b;
        bounds.upper_delta[base + f] = b;
      }
    }
    for (const auto& r : rows) {
      if (!seen.count(r.name)) {
        throw Error(joints, "joints",
                    "no bounds for joint \"" + r.name + "\" of robot \"" + model_.name() + "\"");
      }
    }
    return bounds;
  }

 private:
  ModelError Error(const YAML::Node& node, const std::string& path, const std::string& msg) const {
    return kinematics::YamlError(source_, node, path, msg);
  }

  void CheckKeys(const YAML::Node& map, const std::string& prefix,
                 const std::set<std::string>& allowed) const {
    kinematics::CheckYamlKeys(source_, map, prefix, allowed);
  }

  void CheckUnits(const YAML::Node& units) const {
    if (!units.IsMap()) throw Error(units, "units", "expected {d: m, a: m, alpha: rad}");
    CheckKeys(units, "units.", {"d", "a", "alpha", "theta"});
    const std::map<std::string, std::string> expected = {
        {"d", "m"}, {"a", "m"}, {"alpha", "rad"}, {"theta", "rad"}};
    for (const auto& kv : units) {
      const std::string key = kv.first.as<std::string>();
      const std::string got = kv.second.IsScalar() ? kv.second.Scalar() : "?";
      if (got != expected.at(key)) {
        throw Error(kv.second, "units." + key,
                    "expected \"" + expected.at(key) + "\" (SI units only), got \"" + got + "\"");
      }
    }
  }

  double NonNegative(const YAML::Node& n, const std::string& path, const char* unit) const {
    const std::string s = n.IsScalar() ? n.Scalar() : "?";
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    // At most 1e9 as every scenario number (docs/scenarios.md): 1e300 squares to infinity.
    if (!n.IsScalar() || end == s.c_str() || *end != '\0' || !std::isfinite(v) || v < 0 ||
        v > 1e9) {
      throw Error(n, path,
                  std::string("expected a non-negative bound in ") + unit + " of at most 1e9, got \"" +
                      s + "\"");
    }
    return v;
  }

  std::string source_;
  const RobotModel& model_;
};

}  // namespace

ParameterBounds LoadDhBoundsString(const std::string& yaml, const RobotModel& model,
                                   const std::string& source_name) {
  if (!model.dh()) {
    throw std::invalid_argument("LoadDhBounds: robot '" + model.name() +
                                "' has no DH table (load it from its DH YAML file)");
  }
  return BoundsParser(source_name, model).Parse(yaml);
}

ParameterBounds LoadDhBounds(const std::string& path, const RobotModel& model) {
  std::ifstream in(path);
  if (!in) throw ModelError(path, 0, "", "cannot open the bounds file");
  std::stringstream ss;
  ss << in.rdbuf();
  return LoadDhBoundsString(ss.str(), model, path);
}

}  // namespace twincal::calib
