// SPDX-License-Identifier: MIT
// Command-line pieces shared by the commands that take a robot file and print poses.
#pragma once

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "twincal/kinematics/robot_model.h"

namespace twincal::app {

/// --robot FILE [--base LINK] [--tool LINK] [--package-path DIRS].
struct RobotArgs {
  std::string robot, base, tool, package_path;
};

void AddRobotOptions(CLI::App* cmd, RobotArgs* args);

/// Loads the robot the options name; `require_meshes` for the twin. Throws ModelError.
kinematics::RobotModel LoadRobotFromArgs(const RobotArgs& args, bool require_meshes);

/// {"position": [x, y, z] (m), "quaternion_wxyz": [...]} with the quaternion's sign kept
/// continuous with *previous (updated) along a sequence; no quaternion when !with_rotation.
nlohmann::json PoseJson(const Eigen::Isometry3d& X, bool with_rotation,
                        std::optional<Eigen::Vector4d>* previous);

}  // namespace twincal::app
