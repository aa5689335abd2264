// SPDX-License-Identifier: MIT
#include "twincal/kinematics/dh_bounds.h"

#include <limits>
#include <map>
#include <set>
#include <stdexcept>

#include "twincal/kinematics/yaml_reader.h"

namespace twincal::kinematics {
namespace {

// units: {d: m, a: m, alpha: rad, theta: rad}, each optional but exactly these when given.
Field UnitsField() {
  return CustomField("units", [](YamlReader& r, const YAML::Node& units, const std::string& path) {
    std::vector<Field> fields;
    for (const auto& key_unit : std::vector<std::pair<const char*, std::string>>{
             {"d", "m"}, {"a", "m"}, {"alpha", "rad"}, {"theta", "rad"}}) {
      const std::string unit = key_unit.second;
      fields.push_back(
          CustomField(key_unit.first, [unit](YamlReader& rd, const YAML::Node& v, const std::string& p) {
            if (!v.IsScalar() || v.Scalar() != unit)
              rd.Error(v, p, "expected \"" + unit + "\" (SI units only), got " + rd.Describe(v));
          }));
    }
    r.BindFields(units, path, fields);
  });
}

// joints[k]: one joint's half-widths into `b` (4 per joint, in the model's row order).
void BindJoint(YamlReader& r, const YAML::Node& j, const std::string& path, const RobotModel& model,
               std::set<std::string>* seen, Eigen::VectorXd* b) {
  const auto& rows = model.dh()->rows;
  std::string name;
  double v[4] = {-1, -1, -1, std::numeric_limits<double>::infinity()};
  const char* kM = "a non-negative bound in m";
  const char* kRad = "a non-negative bound in rad";
  if (!r.BindFields(j, path,
                    {Required(StringField("name", &name, "a joint name"), ""),
                     Required(NumberField("d", &v[0], kM, kNonNegative), kM),
                     Required(NumberField("a", &v[1], kM, kNonNegative), kM),
                     Required(NumberField("alpha", &v[2], kRad, kNonNegative), kRad),
                     NumberField("theta", &v[3], kRad, kNonNegative)}) ||
      !j["name"])
    return;
  int index = -1;
  std::string list;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].name == name) index = static_cast<int>(i);
    list += (list.empty() ? "" : ", ") + rows[i].name;
  }
  if (index < 0) {
    r.Error(
        j["name"], path + ".name",
        "robot \"" + model.name() + "\" has no joint \"" + name + "\"; expected one of: " + list);
    return;
  }
  if (!seen->insert(name).second)
    r.Error(j["name"], path + ".name", "joint \"" + name + "\" given twice");
  for (int f = 0; f < RobotModel::kDhParamsPerJoint; ++f)
    (*b)[RobotModel::kDhParamsPerJoint * index + f] = v[f];
}

// joints: one entry per joint of the model, any order.
void BindJoints(YamlReader& r, const YAML::Node& js, const std::string& path,
                const RobotModel& model, Eigen::VectorXd* b) {
  if (!js.IsSequence()) {
    r.Error(js, path, "expected a list of joints, got " + r.Describe(js));
    return;
  }
  std::set<std::string> seen;
  for (size_t k = 0; k < js.size(); ++k)
    BindJoint(r, js[k], YamlReader::Index(path, k), model, &seen, b);
  for (const auto& row : model.dh()->rows) {
    if (!seen.count(row.name))
      r.Error(js, path,
              "no bounds for joint \"" + row.name + "\" of robot \"" + model.name() + "\"");
  }
}

}  // namespace

Eigen::VectorXd LoadDhHalfWidthsString(const std::string& yaml, const RobotModel& model,
                                       const std::string& source_name) {
  if (!model.dh()) {
    throw std::invalid_argument("LoadDhBounds: robot '" + model.name() +
                                "' has no DH table (load it from its DH YAML file)");
  }
  YamlReader r(source_name);
  const YAML::Node root = r.Parse(yaml);
  Eigen::VectorXd b = Eigen::VectorXd::Constant(RobotModel::kDhParamsPerJoint * model.num_joints(),
                                                std::numeric_limits<double>::infinity());
  std::string source;
  r.BindFields(
      root, "",
      {CustomField("robot",
                   [&](YamlReader& rd, const YAML::Node& v, const std::string& path) {
                     if (!v.IsScalar() || v.Scalar() != model.name())
                       rd.Error(v, path,
                                "expected the robot \"" + model.name() +
                                    "\" being calibrated, got " + rd.Describe(v));
                   }),
       StringField("source", &source, "free text"), UnitsField(),
       Required(CustomField("joints",
                            [&](YamlReader& rd, const YAML::Node& js, const std::string& path) {
                              BindJoints(rd, js, path, model, &b);
                            }),
                "")});
  r.ThrowIfErrors();
  return b;
}

Eigen::VectorXd LoadDhHalfWidths(const std::string& path, const RobotModel& model) {
  return LoadDhHalfWidthsString(YamlReader::ReadFile(path), model, path);
}

}  // namespace twincal::kinematics
