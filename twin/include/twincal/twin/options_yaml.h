// SPDX-License-Identifier: MIT
// Reading TwinOptions from YAML (format: docs/twin_options.md). Unknown keys are rejected.
#pragma once

#include <string>
#include <vector>

#include "twincal/kinematics/yaml_reader.h"
#include "twincal/twin/twin_options.h"

namespace twincal::twin {

/// Parses options from a YAML file. Throws kinematics::YamlErrors (a ModelError) listing every
/// "FILE:LINE: FIELD: what was expected" for a syntax error, unknown keys, wrong types or
/// values out of range.
/// A relative `geometric.bounds_file` is made relative to the file's folder.
TwinOptions LoadTwinOptionsFile(const std::string& path);

/// Parses options from YAML text; `source_name` names it in errors, `base_dir` resolves a
/// relative bounds_file (may be empty).
TwinOptions LoadTwinOptionsString(const std::string& yaml,
                                  const std::string& source_name = "<string>",
                                  const std::string& base_dir = "");

// The field tables of the file's sections (kinematics::YamlReader::BindFields), bound into
// the given part; scenarios (app/) bind them too. Defined in twin_options.cc next to each
// part's IsValid: a new option is its struct member and one line in its table.
/// `base_dir` resolves a relative bounds_file (may be empty).
std::vector<kinematics::Field> GeometricFields(GeometricPerturbation* g,
                                               const std::string& base_dir);
std::vector<kinematics::Field> EncoderOffsetFields(EncoderOffsets* e);
std::vector<kinematics::Field> BendingFields(LinkBending* b);     ///< one bending[i] entry
std::vector<kinematics::Field> BacklashFields(JointBacklash* b);  ///< one backlash[i] entry
std::vector<kinematics::Field> PayloadFields(Payload* p);
std::vector<kinematics::Field> SensorFields(SensorOptions* s);
std::vector<kinematics::Field> EnvironmentFields(EnvironmentOptions* env);
std::vector<kinematics::Field> SimulationFields(SimulationOptions* s);

}  // namespace twincal::twin
