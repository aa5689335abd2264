// SPDX-License-Identifier: MIT
// The scenario reader's per-section binders (private to app/): each reads one top-level
// section of a scenario into its part of Scenario, recording problems in the context's
// Checker. Per-joint lists are noted for the check against the robot at the end.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "scenario.h"
#include "twincal/kinematics/yaml_reader.h"

namespace twincal::app::scenario_internal {

// The scenario is read by the project's one YAML reader (kinematics/yaml_reader.h).
using Checker = kinematics::YamlReader;
using kinematics::BoolField;
using kinematics::CustomField;
using kinematics::EnumField;
using kinematics::IntegerField;
using kinematics::kNonNegative;
using kinematics::kPositive;
using kinematics::NumberField;
using kinematics::PoseField;
using kinematics::RenamedField;
using kinematics::Vector3Field;

/// Whether a file named in the scenario exists; false (not an exception) for a name the
/// file system cannot even look up (a component past NAME_MAX, a loop of links).
bool Exists(const std::string& path);

inline std::string Describe(const YAML::Node& n) { return Checker::Describe(n); }

/// A per-joint list whose length is checked once the robot is known.
struct JointListCheck {
  std::string path;
  int line = 0;
  size_t size = 0;
};

struct SectionContext {
  Checker& c;
  std::string base_dir;  ///< relative file names are resolved against it
  std::vector<JointListCheck> joint_lists;

  /// f against base_dir, lexically normal.
  std::string Resolve(const std::string& f) const;
  void JointList(const YAML::Node& n, const std::string& path, size_t size) {
    joint_lists.push_back({path, c.Line(n), size});
  }
};

// scenario.cc
void BindTopLevel(const YAML::Node& root, SectionContext& ctx, Scenario* s);
void BindRobot(const YAML::Node& robot, SectionContext& ctx, Scenario* s);
// scenario_twin_sections.cc: what the twin simulates, and how.
void BindDistortions(const YAML::Node& d, SectionContext& ctx, DistortionSpec* out);
void BindSensor(const YAML::Node& se, SectionContext& ctx, SensorSpec* out);
void BindEnvironment(const YAML::Node& en, SectionContext& ctx, EnvironmentSpec* out);
void BindSimulation(const YAML::Node& si, SectionContext& ctx, SimulationSpec* out);
// scenario_calibrator_section.cc
void BindCalibrator(const YAML::Node& ca, SectionContext& ctx, calib::CalibratorOptions* out);
// scenario_strategy_section.cc: the strategy and the test set.
void BindStrategy(const YAML::Node& st, SectionContext& ctx, calib::StrategyOptions* out,
                  int* batch_size);
void BindTestSet(const YAML::Node& ts, SectionContext& ctx, TestSetSpec* out);

}  // namespace twincal::app::scenario_internal
