// SPDX-License-Identifier: MIT
// Reading TwinOptions from YAML (format: docs/twin_options.md). Unknown keys are rejected.
#pragma once

#include <string>

#include "twincal/twin/twin_options.h"

namespace twincal::twin {

/// Parses options from a YAML file. Throws kinematics::ModelError "FILE:LINE: FIELD: what was
/// expected" on a syntax error, an unknown key, a wrong type or a value out of range.
/// A relative `geometric.bounds_file` is made relative to the file's folder.
TwinOptions LoadTwinOptionsFile(const std::string& path);

/// Parses options from YAML text; `source_name` names it in errors, `base_dir` resolves a
/// relative bounds_file (may be empty).
TwinOptions LoadTwinOptionsString(const std::string& yaml,
                                  const std::string& source_name = "<string>",
                                  const std::string& base_dir = "");

}  // namespace twincal::twin
