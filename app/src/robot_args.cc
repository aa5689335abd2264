// SPDX-License-Identifier: MIT
#include "robot_args.h"

#include "q_parse.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::app {

void AddRobotOptions(CLI::App* cmd, RobotArgs* args) {
  cmd->add_option("--robot", args->robot, "Robot file: URDF (.urdf) or DH YAML (.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--base", args->base, "Base link (default: the URDF root)");
  cmd->add_option("--tool", args->tool, "Tool link (default: the single leaf)");
  cmd->add_option("--package-path", args->package_path,
                  "Colon-separated folders searched for package:// URIs");
}

kinematics::RobotModel LoadRobotFromArgs(const RobotArgs& args, bool require_meshes) {
  kinematics::LoadOptions lo;
  lo.base_link = args.base;
  lo.tool_link = args.tool;
  lo.package_path = SplitPath(args.package_path);
  lo.require_meshes = require_meshes;
  return kinematics::LoadRobot(args.robot, lo);
}

nlohmann::json PoseJson(const Eigen::Isometry3d& X, bool with_rotation,
                        std::optional<Eigen::Vector4d>* previous) {
  const auto pv = kinematics::ToPoseVector(X, previous->has_value() ? &**previous : nullptr);
  nlohmann::json j;
  j["position"] = {pv.position.x(), pv.position.y(), pv.position.z()};
  if (with_rotation) {
    j["quaternion_wxyz"] = {pv.quaternion_wxyz[0], pv.quaternion_wxyz[1], pv.quaternion_wxyz[2],
                            pv.quaternion_wxyz[3]};
    *previous = pv.quaternion_wxyz;
  }
  return j;
}

}  // namespace twincal::app
