// SPDX-License-Identifier: MIT
// Errors for YAML input (robot, bounds and model files): file:line: field path: message.
#pragma once

#include <yaml-cpp/yaml.h>

#include <set>
#include <string>

#include "twincal/kinematics/error.h"

namespace twincal::kinematics {

/// Parses YAML text that must be a mapping at the top level, with no key given twice in any
/// mapping. Throws ModelError "SOURCE:LINE: malformed YAML: ...", "SOURCE:1: expected a
/// mapping at the top level" or CheckNoDuplicateKeys's error.
YAML::Node LoadYamlMapping(const std::string& text, const std::string& source);

/// Throws ModelError "SOURCE:LINE: a.b: duplicate key (first given at line N)" for the first
/// key repeated inside one mapping anywhere under `root` (yaml-cpp keeps both and lookups
/// silently see the first).
void CheckNoDuplicateKeys(const YAML::Node& root, const std::string& source);

/// A ModelError at `node`'s line (1-based) in `source`, about the field `path`.
ModelError YamlError(const std::string& source, const YAML::Node& node, const std::string& path,
                     const std::string& message);

/// Throws YamlError("PREFIXkey: unknown field; expected one of: ...") for the first key of
/// the mapping `map` that is not in `allowed`.
void CheckYamlKeys(const std::string& source, const YAML::Node& map, const std::string& prefix,
                   const std::set<std::string>& allowed);

}  // namespace twincal::kinematics
