// SPDX-License-Identifier: MIT
// Scenario files: loading, the top-level keys and the robot section, the checks across
// sections and against the robot. The other sections are bound by scenario_*_section.cc.
#include "scenario.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "run_limits.h"
#include "scenario_sections.h"
#include "twincal/calib/strategy.h"
#include "twincal/kinematics/dh_bounds.h"
#include "twincal/kinematics/error.h"
#include "twincal/kinematics/seed_mixing.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;
using scenario_internal::Checker;
using scenario_internal::Describe;
using scenario_internal::Exists;
using scenario_internal::SectionContext;

std::string JoinProblems(const std::vector<std::string>& problems) {
  std::string s;
  for (const auto& p : problems) s += (s.empty() ? "" : "\n") + p;
  return s;
}

}  // namespace

ScenarioError::ScenarioError(std::vector<std::string> problems)
    : std::invalid_argument(JoinProblems(problems)), problems_(std::move(problems)) {}

std::uint64_t Scenario::DistortionSeed() const { return kinematics::MixSeed(seed ^ 0x1001); }
std::uint64_t Scenario::PoolSeed() const { return kinematics::MixSeed(seed ^ 0x3003); }
std::uint64_t Scenario::TestSetSeed() const {
  return test_set.seed != 0 ? test_set.seed : kinematics::MixSeed(seed ^ 0x4004);
}
std::uint64_t Scenario::StrategySeed() const { return kinematics::MixSeed(seed ^ 0x5005); }
std::uint64_t Scenario::HyperparameterSeed() const { return kinematics::MixSeed(seed ^ 0x6006); }

void Scenario::ApplySeeds() {
  calibrator.pool.seed = PoolSeed();
  calibrator.residual.fit.seed = HyperparameterSeed();
  strategy.seed = StrategySeed();
}

bool scenario_internal::Exists(const std::string& path) {
  std::error_code ec;
  return fs::exists(path, ec) && !ec;
}

std::string HashHex(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

Scenario LoadScenario(const std::string& path, bool check_robot) {
  std::ifstream in(path);
  if (!in) throw ScenarioError({path + ": cannot read the scenario file"});
  std::stringstream ss;
  ss << in.rdbuf();
  const fs::path p = fs::absolute(path);
  Scenario s =
      LoadScenarioString(ss.str(), p.filename().string(), p.parent_path().string(), check_robot);
  s.path = p.string();
  return s;
}

namespace {

// The top-level keys that are not sections: name, description, seed, budget, simulator,
// source.
void BindTopLevelKeys(YAML::Node root, Checker& c, Scenario* s) {
  if (root["name"]) {
    if (auto v = c.String(root["name"], "name")) s->name = *v;
  } else {
    c.Error(1, "name", "required (a short name for the scenario)");
  }
  c.BindString(root, "", "description", &s->description);
  c.BindInteger(root, "", "seed", &s->seed, "a positive integer", 1);
  if (root["budget"]) {
    c.BindInteger(root, "", "budget", &s->calibrator.budget, "a positive number of measurements", 1,
                  kMaxBudget);
  } else {
    c.Error(1, "budget", "required (the number of measurements)");
  }
  c.BindEnum<std::string>(root, "", "simulator", {{"bullet", "bullet"}, {"kinematic", "kinematic"}},
                          &s->simulator);
  c.BindEnum<bool>(root, "", "source", {{"simulator", false}, {"external", true}}, &s->external);
}

void BindRobotSection(YAML::Node root, SectionContext& ctx, Scenario* s) {
  Checker& c = ctx.c;
  const YAML::Node robot = root["robot"];
  if (!robot) {
    c.Error(1, "robot", "required (robot.file: a URDF or DH YAML file)");
    return;
  }
  if (!c.CheckMap(robot, "robot",
                  {"file", "base_link", "tool_link", "package_path", "require_meshes"}))
    return;
  if (!robot["file"]) {
    c.Error(robot, "robot.file", "required (a URDF or DH YAML file)");
  } else if (auto v = c.String(robot["file"], "robot.file", "a file name")) {
    s->robot_file = ctx.Resolve(*v);
    if (!Exists(s->robot_file))
      c.Error(robot["file"], "robot.file", "no such file: " + s->robot_file);
  }
  c.BindString(robot, "robot", "base_link", &s->load.base_link);
  c.BindString(robot, "robot", "tool_link", &s->load.tool_link);
  if (const YAML::Node pp = robot["package_path"]) {
    if (pp.IsScalar()) {
      s->load.package_path.push_back(ctx.Resolve(pp.Scalar()));
    } else if (pp.IsSequence()) {
      for (size_t i = 0; i < pp.size(); ++i) {
        if (auto v = c.String(pp[i], c.Index("robot.package_path", i), "a folder"))
          s->load.package_path.push_back(ctx.Resolve(*v));
      }
    } else {
      c.Error(pp, "robot.package_path",
              "expected a folder or a list of folders, got " + Describe(pp));
    }
  }
  c.BindBool(robot, "robot", "require_meshes", &s->load.require_meshes);
}

// Checks that involve more than one section.
void CheckAcrossSections(YAML::Node root, const SectionContext& ctx, const Scenario& s) {
  Checker& c = ctx.c;
  if (s.external) {
    // Measurements come from a real arm (twincal ask/tell): nothing to distort, no truth.
    if (root["distortions"])
      c.Error(root["distortions"], "distortions",
              "source: external takes its measurements from outside (twincal tell); remove the "
              "distortions");
    if (root["test_set"])
      c.Error(root["test_set"], "test_set",
              "source: external has no truth to score a test set against; give measured check "
              "poses with `twincal session start --check FILE` instead");
  } else if (s.test_set.random_size == 0 && !s.test_set.line.enabled)
    c.Error(root["test_set"] ? c.Line(root["test_set"]) : 1, "test_set",
            "expected at least one test pose (size > 0 or a line)");

  // ---- cross-field checks
  if (s.simulator == "kinematic" && (ctx.needs_bullet || s.twin.payload.mass > 0))
    c.Error(root["simulator"], "simulator",
            "bending, backlash and payload need simulator: bullet (the kinematic simulator "
            "applies geometric errors and encoder offsets only)");
  if (s.simulator == "kinematic" && root["simulation"])
    c.Error(root["simulation"], "simulation",
            "how the twin settles needs simulator: bullet (the kinematic simulator does not "
            "settle)");
  if (s.twin.sensor.position_only() &&
      s.calibrator.residual.outputs != calib::ResidualOutputs::kPosition)
    c.Error(root["calibrator"].IsMap() && root["calibrator"]["outputs"]
                ? root["calibrator"]["outputs"]
                : root["sensor"],
            "calibrator.outputs", "a position-only sensor needs outputs: position");
  if (s.calibrator.batch_size > 1 && !calib::StrategySupportsBatches(s.strategy.name))
    c.Error(root["strategy"]["batch_size"], "strategy.batch_size",
            "batch_size > 1 needs strategy " +
                calib::StrategiesWith(&calib::Strategy::supports_batches) + ", got " +
                s.strategy.name);

  if (s.calibrator.pool.refine.enabled && !calib::StrategyHasAcquisition(s.strategy.name))
    c.Error(root["calibrator"]["pool"]["refine"], "calibrator.pool.refine",
            "refining the pool around the best candidates needs a strategy with an acquisition "
            "(" +
                calib::StrategiesWith(&calib::Strategy::has_acquisition) + "), got " +
                s.strategy.name + " (remove the refine block or set it to false)");
}

// Per-joint list lengths, the DH distortions and the line centre against the loaded robot;
// then the conversions that need it (ctx.robot_steps).
void CheckAgainstRobot(YAML::Node root, const SectionContext& ctx, Scenario* s) {
  Checker& c = ctx.c;
  if (s->robot_file.empty() || !Exists(s->robot_file)) return;
  try {
    const kinematics::RobotModel model = kinematics::LoadRobot(s->robot_file, s->load);
    const size_t n = static_cast<size_t>(model.num_joints());
    for (const auto& jl : ctx.joint_lists) {
      if (jl.size != n)
        c.Error(jl.line, jl.path,
                "expected " + std::to_string(n) + " values (one per joint of " + model.name() +
                    "), got " + std::to_string(jl.size));
    }
    const twin::GeometricPerturbation& g = s->twin.geometric;
    const YAML::Node gn = root["distortions"]["geometric"];
    if (g.parameters == twin::GeometricPerturbation::Parameters::kDh && !model.dh()) {
      const char* key = gn["bounds"] ? "bounds" : "values";
      c.Error(gn[key], std::string("distortions.geometric.") + key,
              std::string("DH ") + key + " need a robot with a DH table (a .dh.yaml robot file)");
    } else if (!g.bounds_file.empty() && Exists(g.bounds_file)) {
      try {
        kinematics::LoadDhHalfWidths(g.bounds_file, model);
      } catch (const std::exception& e) {
        c.Error(gn["bounds"], "distortions.geometric.bounds", e.what());
      }
    }
    if (s->test_set.line.center_q.size() == n) {
      const Eigen::VectorXd q =
          Eigen::Map<const Eigen::VectorXd>(s->test_set.line.center_q.data(), n);
      const std::string why = model.CheckLimits(q);
      if (!why.empty())
        c.Error(root["test_set"]["line"]["center_q"], "test_set.line.center_q", why);
    }
    for (const auto& step : ctx.robot_steps) step(model);
    s->robot_checked = true;
  } catch (const kinematics::ModelError& e) {
    c.Error(root["robot"]["file"], "robot.file", std::string("cannot load the robot: ") + e.what());
  }
}

}  // namespace

std::string scenario_internal::SectionContext::Resolve(const std::string& f) const {
  fs::path fp(f);
  if (fp.is_relative() && !base_dir.empty()) fp = fs::path(base_dir) / fp;
  return fp.lexically_normal().string();
}

Scenario LoadScenarioString(const std::string& text, const std::string& source_name,
                            const std::string& base_dir, bool check_robot) {
  Checker c(source_name);
  Scenario s;
  s.text = text;
  s.path = source_name;
  YAML::Node root;
  try {
    root = c.Parse(text);
  } catch (const kinematics::YamlErrors& e) {
    throw ScenarioError(e.problems());
  }
  if (!c.CheckMap(
          root, "",
          {"name", "description", "robot", "simulator", "source", "distortions", "sensor",
           "environment", "simulation", "calibrator", "strategy", "budget", "test_set", "seed"}))
    throw ScenarioError(c.Sorted());
  SectionContext ctx{c, base_dir, {}, {}, false};
  BindTopLevelKeys(root, c, &s);
  BindRobotSection(root, ctx, &s);
  using namespace scenario_internal;
  if (const YAML::Node d = root["distortions"]) BindDistortions(d, ctx, &s.twin);
  if (const YAML::Node se = root["sensor"]) BindSensor(se, ctx, &s.twin.sensor);
  if (const YAML::Node en = root["environment"]) BindEnvironment(en, ctx, &s.twin);
  if (const YAML::Node si = root["simulation"]) BindSimulation(si, ctx, &s.twin.simulation);
  if (const YAML::Node ca = root["calibrator"]) BindCalibrator(ca, ctx, &s.calibrator);
  if (const YAML::Node st = root["strategy"])
    BindStrategy(st, ctx, &s.strategy, &s.calibrator.batch_size);
  if (const YAML::Node ts = root["test_set"]) BindTestSet(ts, ctx, &s.test_set);
  CheckAcrossSections(root, ctx, s);
  if (check_robot) CheckAgainstRobot(root, ctx, &s);

  if (!c.empty()) throw ScenarioError(c.Sorted());
  s.calibrator.parametric.gravity_base = s.twin.simulation.gravity;
  s.ApplySeeds();
  return s;
}

}  // namespace twincal::app
