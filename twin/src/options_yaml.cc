// SPDX-License-Identifier: MIT
// The twin options file on the project's YAML reader: the sections bound from the field
// tables of twin_options.cc, then TwinOptions::IsValid.
#include "twincal/twin/options_yaml.h"

#include <filesystem>

#include "twincal/kinematics/error.h"

namespace twincal::twin {

using kinematics::ListField;
using kinematics::SectionField;
using kinematics::YamlReader;

namespace {

// NaN and infinity are left to IsValid's messages; a finite 1e300 (a sensor sigma, a mass)
// would turn measurements into 1e299 or overflow, so every number is capped at 1e15 (a
// Young's modulus in Pa stays far below). docs/twin_options.md.
constexpr kinematics::NumberLimits kTwinNumbers{15, false};

/// Applies the range checks of TwinOptions::IsValid, reporting the line of the field named.
void Validate(const TwinOptions& o, const YAML::Node& root, YamlReader& r) {
  std::string error;
  if (!o.IsValid(&error)) r.ErrorBelow(root, "", error);
}

}  // namespace

TwinOptions LoadTwinOptionsString(const std::string& yaml, const std::string& source_name,
                                  const std::string& base_dir) {
  YamlReader r(source_name, kTwinNumbers);
  const YAML::Node root = r.Parse(yaml);
  TwinOptions o;
  if (!root.IsDefined() || root.IsNull()) return o;
  auto bind_list = [](auto fields_of) {
    return [fields_of](YamlReader& rd, const YAML::Node& e, const std::string& path, size_t,
                       auto* item) { rd.BindFields(e, path, fields_of(item)); };
  };
  r.BindFields(
      root, "",
      {SectionField("geometric", GeometricFields(&o.geometric, base_dir)),
       SectionField("encoder_offsets", EncoderOffsetFields(&o.encoder_offsets)),
       ListField<LinkBending>("bending", &o.bending, "links", bind_list(BendingFields)),
       ListField<JointBacklash>("backlash", &o.backlash, "joints", bind_list(BacklashFields)),
       SectionField("payload", PayloadFields(&o.payload)),
       SectionField("sensor", SensorFields(&o.sensor)),
       SectionField("environment", EnvironmentFields(&o.environment)),
       SectionField("simulation", SimulationFields(&o.simulation))});
  r.ThrowIfErrors();
  Validate(o, root, r);
  r.ThrowIfErrors();
  return o;
}

TwinOptions LoadTwinOptionsFile(const std::string& path) {
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  return LoadTwinOptionsString(YamlReader::ReadFile(path), path, base_dir);
}

}  // namespace twincal::twin
