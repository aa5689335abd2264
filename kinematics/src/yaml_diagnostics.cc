// SPDX-License-Identifier: MIT
#include "twincal/kinematics/yaml_diagnostics.h"

#include <map>
#include <utility>
#include <vector>

namespace twincal::kinematics {

YAML::Node LoadYamlMapping(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ModelError(source, e.mark.line + 1, "", "malformed YAML: " + e.msg);
  } catch (const YAML::Exception& e) {  // e.g. nesting too deep
    throw ModelError(source, e.mark.line + 1, "", "malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ModelError(source, 1, "", "expected a mapping at the top level");
  CheckNoDuplicateKeys(root, source);
  return root;
}

void CheckNoDuplicateKeys(const YAML::Node& root, const std::string& source) {
  // Iterative (an explicit stack): no recursion on the file's nesting.
  std::vector<std::pair<YAML::Node, std::string>> stack = {{root, ""}};
  while (!stack.empty()) {
    const auto [node, path] = stack.back();
    stack.pop_back();
    if (node.IsMap()) {
      std::map<std::string, int> seen;  // key -> line of its first occurrence
      for (const auto& kv : node) {
        const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string("?");
        const std::string field = path.empty() ? key : path + "." + key;
        const int line = kv.first.Mark().line + 1;
        const auto [it, added] = seen.emplace(key, line);
        if (!added && kv.first.IsScalar()) {
          throw ModelError(source, line, field,
                           "duplicate key (first given at line " + std::to_string(it->second) +
                               "); give each key once");
        }
        stack.emplace_back(kv.second, field);
      }
    } else if (node.IsSequence()) {
      for (std::size_t i = 0; i < node.size(); ++i)
        stack.emplace_back(node[i], path + "[" + std::to_string(i) + "]");
    }
  }
}

ModelError YamlError(const std::string& source, const YAML::Node& node, const std::string& path,
                     const std::string& message) {
  return ModelError(source, node.Mark().line + 1, path, message);
}

void CheckYamlKeys(const std::string& source, const YAML::Node& map, const std::string& prefix,
                   const std::set<std::string>& allowed) {
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) {  // found by fuzz_dh_yaml: a mapping or list used as a key
      throw YamlError(source, kv.first, prefix, "expected a plain key (a name), got a mapping or list");
    }
    const std::string key = kv.first.Scalar();
    if (allowed.count(key)) continue;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw YamlError(source, kv.first, prefix + key, "unknown field; expected one of: " + list);
  }
}

}  // namespace twincal::kinematics
