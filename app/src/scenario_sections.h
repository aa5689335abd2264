// SPDX-License-Identifier: MIT
// The scenario reader's per-section binders (private to app/): each reads one top-level
// section of a scenario into its part of Scenario, recording problems in the context's
// Checker. Per-joint lists are noted for the check against the robot at the end.
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <string>
#include <vector>

#include "scenario.h"
#include "twincal/kinematics/robot_model.h"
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
using kinematics::Field;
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
  /// Conversions that need the robot (per-joint lists to named twin entries), run once it is
  /// loaded; each skips a list whose length is wrong (a joint_lists error).
  std::vector<std::function<void(const kinematics::RobotModel&)>> robot_steps;
  /// A distortion only the Bullet twin simulates was asked for (bending or backlash > 0).
  bool needs_bullet = false;

  /// f against base_dir, lexically normal.
  std::string Resolve(const std::string& f) const;
  void JointList(const YAML::Node& n, const std::string& path, size_t size) {
    joint_lists.push_back({path, c.Line(n), size});
  }
};

// scenario.cc
void BindTopLevel(const YAML::Node& root, SectionContext& ctx, Scenario* s);
void BindRobot(const YAML::Node& robot, SectionContext& ctx, Scenario* s);
/// Records part.IsValid's problem (twin options) at its field below `section` (read at `path`).
template <typename Part>
void CheckPart(const Part& part, const YAML::Node& section, const std::string& path, Checker& c) {
  std::string error;
  if (!part.IsValid(&error)) c.ErrorBelow(section, path, error);
}

// scenario_twin_sections.cc: what the twin simulates, and how, into the twin's options.
void BindDistortions(const YAML::Node& d, SectionContext& ctx, twin::TwinOptions* out);
void BindSensor(const YAML::Node& se, SectionContext& ctx, twin::SensorOptions* out);
/// environment.gravity goes to out->simulation.gravity.
void BindEnvironment(const YAML::Node& en, SectionContext& ctx, twin::TwinOptions* out);
void BindSimulation(const YAML::Node& si, SectionContext& ctx, twin::SimulationOptions* out);
// scenario_calibrator_section.cc
void BindCalibrator(const YAML::Node& ca, SectionContext& ctx, calib::CalibratorOptions* out);
// scenario_strategy_section.cc: the strategy and the test set.
void BindStrategy(const YAML::Node& st, SectionContext& ctx, calib::StrategyOptions* out,
                  int* batch_size);
void BindTestSet(const YAML::Node& ts, SectionContext& ctx, TestSetSpec* out);

}  // namespace twincal::app::scenario_internal
