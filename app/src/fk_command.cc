// SPDX-License-Identifier: MIT
// twincal fk: the nominal tool pose of a robot file at given joint values, as JSON.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "q_parse.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::app {

CommandRunner RegisterFk(CLI::App* app) {
  struct Options {
    std::string robot, base, tool, q, package_path;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "fk", "Print the nominal tool pose (position m, quaternion w x y z) as JSON");
  cmd->add_option("--robot", opt->robot, "Robot file: URDF (.urdf) or DH YAML (.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--base", opt->base, "Base link (default: the URDF root)");
  cmd->add_option("--tool", opt->tool, "Tool link (default: the single leaf)");
  cmd->add_option("--package-path", opt->package_path,
                  "Colon-separated folders searched for package:// URIs");
  cmd->add_option("--q", opt->q,
                  "Joint values \"q1 q2 ...\" (rad or m), or - to read one configuration per "
                  "line from standard input")
      ->required();
  return [opt]() {
    kinematics::LoadOptions lo;
    lo.base_link = opt->base;
    lo.tool_link = opt->tool;
    lo.package_path = SplitPath(opt->package_path);
    const kinematics::RobotModel model = kinematics::LoadRobot(opt->robot, lo);
    Eigen::Vector4d previous;
    bool have_previous = false;
    auto emit = [&](const Eigen::VectorXd& q) {
      const auto pv = kinematics::ToPoseVector(model.ToolPose(q),
                                               have_previous ? &previous : nullptr);
      previous = pv.quaternion_wxyz;
      have_previous = true;
      nlohmann::json j;
      j["q"] = std::vector<double>(q.data(), q.data() + q.size());
      j["position"] = {pv.position.x(), pv.position.y(), pv.position.z()};
      j["quaternion_wxyz"] = {pv.quaternion_wxyz[0], pv.quaternion_wxyz[1],
                              pv.quaternion_wxyz[2], pv.quaternion_wxyz[3]};
      std::cout << j.dump() << "\n";
    };
    return ForEachConfiguration(opt->q, model, "--q", emit);
  };
}

}  // namespace twincal::app
