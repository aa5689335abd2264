// SPDX-License-Identifier: MIT
// twincal fk: the nominal tool pose of a robot file at given joint values, as JSON.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "q_parse.h"
#include "robot_args.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::app {

CommandRunner RegisterFk(CLI::App* app) {
  struct Options {
    RobotArgs robot;
    std::string q;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "fk", "Print the nominal tool pose (position m, quaternion w x y z) as JSON");
  AddRobotOptions(cmd, &opt->robot);
  cmd->add_option("--q", opt->q,
                  "Joint values \"q1 q2 ...\" (rad or m), or - to read one configuration per "
                  "line from standard input")
      ->required();
  return [opt]() {
    const kinematics::RobotModel model = LoadRobotFromArgs(opt->robot, /*require_meshes=*/false);
    std::optional<Eigen::Vector4d> previous;
    auto emit = [&](const Eigen::VectorXd& q) {
      nlohmann::json j = PoseJson(model.ToolPose(q), true, &previous);
      j["q"] = std::vector<double>(q.data(), q.data() + q.size());
      std::cout << j.dump() << "\n";
    };
    return ForEachConfiguration(opt->q, model, "--q", emit);
  };
}

}  // namespace twincal::app
