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
#include "run_options.h"
#include "sim_source.h"
#include "test_set.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/options_yaml.h"
#include "twincal/twin/twin.h"

namespace twincal::app {
namespace {

// The scenario's simulated arm as `twincal run` sets it up (the simulator, then the hold-out
// set measured on it, then `replay`'s configurations measured silently), measuring each
// configuration of `q_arg`: a stand-in for a real arm told to a session (twincal tell's
// JSON lines, the rotation as a matrix so that it survives bit for bit).
int MeasureScenario(const std::string& scenario_path, std::uint64_t seed, const std::string& replay,
                    const std::string& q_arg) {
  Scenario s = LoadScenario(scenario_path);
  RunOverrides o;
  o.seed = seed;
  ApplyOverrides(o, &s);
  const kinematics::RobotModel nominal = kinematics::LoadRobot(s.robot_file, s.load);
  std::unique_ptr<SimulatedSource> source = MakeSource(s, nominal);
  if (!s.external) BuildHoldOutSet(s, nominal, *source);
  if (!replay.empty()) {
    std::vector<Eigen::VectorXd> done;
    ReadConfigurations(replay, nominal, &done);
    source->Replay(done);
  }
  return ForEachConfiguration(q_arg, nominal, "--q", [&](const Eigen::VectorXd& q) {
    nlohmann::json j;
    j["q"] = std::vector<double>(q.data(), q.data() + q.size());
    calib::Measurement m;
    try {
      m = source->Measure(q);
    } catch (const calib::MeasurementFailed& e) {
      // What a driver tells a session for a pose the arm could not measure (twincal tell).
      j["failed"] = std::string(e.what()).substr(0, 500);
      std::cout << j.dump() << std::endl;
      return;
    }
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = m.X_meas_tool.linear();
    j["position"] = std::vector<double>(m.X_meas_tool.translation().data(),
                                        m.X_meas_tool.translation().data() + 3);
    j["rotation"] = std::vector<double>(R.data(), R.data() + 9);
    j["sigma_position"] = m.sigma_position;
    if (!m.position_only) j["sigma_rotation"] = m.sigma_rotation;
    std::cout << j.dump() << std::endl;
  });
}

}  // namespace

CommandRunner RegisterMeasure(CLI::App* app) {
  struct Options {
    RobotArgs robot;
    std::string q, twin, scenario, replay;
    std::uint64_t seed = 1;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "measure",
      "Measure with the Bullet digital twin: JSON lines with the measured pose (measurement "
      "frame, noisy) and the truth (noise-free settled X_base_tool)");
  AddRobotOptions(cmd, &opt->robot);
  cmd->get_option("--robot")->required(false);
  cmd->add_option("--twin", opt->twin, "Twin options YAML (docs/twin_options.md)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--seed", opt->seed, "Seed of drawn distortions and sensor noise (default 1)")
      ->check(IntegerIn(1, kMaxSeed));
  cmd->add_option("--q", opt->q,
                  "Joint values \"q1 q2 ...\" (rad or m), or - to read one configuration per "
                  "line from standard input")
      ->required();
  cmd->add_option("--scenario", opt->scenario,
                  "Measure the scenario's simulated arm exactly as twincal run does (its "
                  "simulator, distortions, sensor and seeds), printing twincal tell's JSON "
                  "lines; instead of --robot and --twin")
      ->check(CLI::ExistingFile)
      ->excludes("--robot")
      ->excludes("--twin");
  cmd->add_option("--replay", opt->replay,
                  "With --scenario: configurations already measured (one per line, or ask/"
                  "tell JSON lines), measured again silently first so that the arm continues "
                  "where it was")
      ->check(CLI::ExistingFile)
      ->needs("--scenario");
  return [opt, cmd]() {
    if (!opt->scenario.empty())
      return MeasureScenario(opt->scenario, cmd->count("--seed") ? opt->seed : 0, opt->replay,
                             opt->q);
    if (opt->robot.robot.empty())
      throw std::invalid_argument("measure: give --robot or --scenario");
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
      j["measured"] = PoseJson(m.X_meas_marker_measured, !m.position_only, &prev_meas);
      j["truth"] = PoseJson(m.X_base_tool_truth, true, &prev_truth);
      j["settle_steps"] = m.settle_steps;
      std::cout << j.dump() << std::endl;
    };
    return ForEachConfiguration(opt->q, model, "--q", emit);
  };
}

}  // namespace twincal::app
