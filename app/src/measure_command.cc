// SPDX-License-Identifier: MIT
// twincal measure: the digital twin's measurement and truth at given joint values, as JSON.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "q_parse.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/options_yaml.h"
#include "twincal/twin/twin.h"

namespace twincal::app {
namespace {

nlohmann::json PoseJson(const Eigen::Isometry3d& X, bool with_rotation, Eigen::Vector4d* prev,
                        bool* have_prev) {
  const auto pv = kinematics::ToPoseVector(X, *have_prev ? prev : nullptr);
  nlohmann::json j;
  j["position"] = {pv.position.x(), pv.position.y(), pv.position.z()};
  if (with_rotation) {
    j["quaternion_wxyz"] = {pv.quaternion_wxyz[0], pv.quaternion_wxyz[1], pv.quaternion_wxyz[2],
                            pv.quaternion_wxyz[3]};
    *prev = pv.quaternion_wxyz;
    *have_prev = true;
  }
  return j;
}

}  // namespace

CommandRunner RegisterMeasure(CLI::App* app) {
  struct Options {
    std::string robot, base, tool, q, package_path, twin;
    std::uint64_t seed = 1;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "measure",
      "Measure with the Bullet digital twin: JSON lines with the measured pose (tracker frame, "
      "noisy) and the truth (noise-free settled X_base_tool)");
  cmd->add_option("--robot", opt->robot, "Robot file: URDF (.urdf) or DH YAML (.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--base", opt->base, "Base link (default: the URDF root)");
  cmd->add_option("--tool", opt->tool, "Tool link (default: the single leaf)");
  cmd->add_option("--package-path", opt->package_path,
                  "Colon-separated folders searched for package:// URIs");
  cmd->add_option("--twin", opt->twin, "Twin options YAML (docs/twin_options.md)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--seed", opt->seed, "Seed of drawn distortions and sensor noise (default 1)");
  cmd->add_option("--q", opt->q,
                  "Joint values \"q1 q2 ...\" (rad or m), or - to read one configuration per "
                  "line from standard input")
      ->required();
  return [opt]() {
    kinematics::LoadOptions lo;
    lo.base_link = opt->base;
    lo.tool_link = opt->tool;
    lo.package_path = SplitPath(opt->package_path);
    lo.require_meshes = true;
    const kinematics::RobotModel model = kinematics::LoadRobot(opt->robot, lo);
    const twin::TwinOptions options =
        opt->twin.empty() ? twin::TwinOptions{} : twin::LoadTwinOptionsFile(opt->twin);
    twin::Twin tw(model, options, opt->seed);
    Eigen::Vector4d prev_meas, prev_truth;
    bool have_meas = false, have_truth = false;
    auto emit = [&](const Eigen::VectorXd& q) {
      const twin::Measurement m = tw.Measure(q);
      nlohmann::json j;
      j["q"] = std::vector<double>(q.data(), q.data() + q.size());
      j["measured"] =
          PoseJson(m.X_tracker_marker_measured, !m.position_only, &prev_meas, &have_meas);
      j["truth"] = PoseJson(m.X_base_tool_truth, true, &prev_truth, &have_truth);
      j["settle_steps"] = m.settle_steps;
      std::cout << j.dump() << std::endl;
    };
    return ForEachConfiguration(opt->q, model, "--q", emit);
  };
}

}  // namespace twincal::app
