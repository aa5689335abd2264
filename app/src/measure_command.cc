// SPDX-License-Identifier: MIT
// twincal measure: the digital twin's measurement and truth at given joint values, as JSON.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.h"
#include "q_parse.h"
#include "robot_args.h"
#include "run_limits.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/options_yaml.h"
#include "twincal/twin/twin.h"

namespace twincal::app {

CommandRunner RegisterMeasure(CLI::App* app) {
  struct Options {
    RobotArgs robot;
    std::string q, twin;
    std::uint64_t seed = 1;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "measure",
      "Measure with the Bullet digital twin: JSON lines with the measured pose (tracker frame, "
      "noisy) and the truth (noise-free settled X_base_tool)");
  AddRobotOptions(cmd, &opt->robot);
  cmd->add_option("--twin", opt->twin, "Twin options YAML (docs/twin_options.md)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--seed", opt->seed, "Seed of drawn distortions and sensor noise (default 1)")
      ->check(IntegerIn(1, kMaxSeed));
  cmd->add_option("--q", opt->q,
                  "Joint values \"q1 q2 ...\" (rad or m), or - to read one configuration per "
                  "line from standard input")
      ->required();
  return [opt]() {
    const kinematics::RobotModel model = LoadRobotFromArgs(opt->robot, /*require_meshes=*/true);
    const twin::TwinOptions options =
        opt->twin.empty() ? twin::TwinOptions{} : twin::LoadTwinOptionsFile(opt->twin);
    // The twin checks its options against the robot (joint names, list sizes): name the file.
    std::optional<twin::Twin> built;
    try {
      built.emplace(model, options, opt->seed);
    } catch (const std::invalid_argument& e) {
      if (opt->twin.empty()) throw;
      throw std::invalid_argument(opt->twin + ": " + e.what());
    }
    twin::Twin& tw = *built;
    std::optional<Eigen::Vector4d> prev_meas, prev_truth;
    auto emit = [&](const Eigen::VectorXd& q) {
      const twin::Measurement m = tw.Measure(q);
      nlohmann::json j;
      j["q"] = std::vector<double>(q.data(), q.data() + q.size());
      j["measured"] = PoseJson(m.X_tracker_marker_measured, !m.position_only, &prev_meas);
      j["truth"] = PoseJson(m.X_base_tool_truth, true, &prev_truth);
      j["settle_steps"] = m.settle_steps;
      std::cout << j.dump() << std::endl;
    };
    return ForEachConfiguration(opt->q, model, "--q", emit);
  };
}

}  // namespace twincal::app
