// SPDX-License-Identifier: MIT
#include "twincal/kinematics/yaml_diagnostics.h"

namespace twincal::kinematics {

YAML::Node LoadYamlMapping(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ModelError(source, e.mark.line + 1, "", "malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ModelError(source, 1, "", "expected a mapping at the top level");
  return root;
}

ModelError YamlError(const std::string& source, const YAML::Node& node, const std::string& path,
                     const std::string& message) {
  return ModelError(source, node.Mark().line + 1, path, message);
}

void CheckYamlKeys(const std::string& source, const YAML::Node& map, const std::string& prefix,
                   const std::set<std::string>& allowed) {
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (allowed.count(key)) continue;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw YamlError(source, kv.first, prefix + key, "unknown field; expected one of: " + list);
  }
}

}  // namespace twincal::kinematics
