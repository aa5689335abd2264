// SPDX-License-Identifier: MIT
// Scenario files: a YAML description of one calibration experiment (the arm, its distortions,
// the sensor, the environment, the calibrator, the strategy, the budget and the hold-out test
// set), parsed and validated into a plain Scenario. Field reference: docs/scenarios.md.
// Distortions, sensor, environment and simulation are the twin's own options
// (twin/twin_options.h), bound from the twin's field tables where the scenario's layout is
// the twin file's, and converted to them as they are read where it is not (per-joint lists).
//
// Validation collects every problem before failing: each one reads
//   "FILE:LINE: FIELD.PATH: expected ..., got ..."
// and unknown keys are errors with a near-miss suggestion ("did you mean 'budget'?").
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "twincal/calib/calibrator.h"
#include "twincal/calib/strategy.h"
#include "twincal/kinematics/gravity.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/kinematics/yaml_reader.h"
#include "twincal/twin/twin_options.h"

namespace twincal::app {

/// Every problem found in a scenario, one "file:line: field: message" per entry.
class ScenarioError : public std::invalid_argument {
 public:
  explicit ScenarioError(std::vector<std::string> problems);
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::vector<std::string> problems_;
};

/// The paper's line test set: `points` tool positions on a straight segment of `length`
/// along `direction` (base frame, x by default), centred on the nominal tool position at
/// `center_q`; each point's joints solved by damped least-squares IK on the nominal model,
/// continuing from the previous point, so that the tool's x varies linearly along it.
struct TestLineSpec {
  bool enabled = true;
  int points = 50;
  double length = 0.4;  ///< m
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
  std::vector<double> center_q;  ///< rad, size n; empty: the middle of each joint range
};

struct TestSetSpec {
  int random_size = 200;   ///< random configurations (Halton, seeded) inside the limits
  std::uint64_t seed = 0;  ///< 0: derived from the scenario seed
  TestLineSpec line;
};

struct Scenario {
  std::string path;  ///< the scenario file (absolute)
  std::string text;  ///< its exact contents (hashed by the journal)
  std::string name;
  std::string description;

  std::string robot_file;  ///< absolute path
  kinematics::LoadOptions load;
  /// "bullet" (the twin, twin/) or "kinematic" (FK of the distorted model, geometry only).
  std::string simulator = "bullet";
  /// `source: external`: the measurements come from outside (twincal session/ask/tell); the
  /// simulator only checks safety. No distortions, no simulated test set.
  bool external = false;

  /// What the simulator simulates: the sections distortions (geometric, encoder_offsets,
  /// bending, backlash, payload), sensor, environment (ground, keep_out; gravity goes to
  /// twin.simulation.gravity) and simulation, in the twin's options. The per-joint bending
  /// and backlash lists become twin.bending / twin.backlash entries named after the robot's
  /// links and joints when the robot is loaded (LoadScenario's check_robot).
  twin::TwinOptions twin;
  /// The robot was loaded while reading (check_robot): `twin` is complete. MakeSource refuses
  /// a scenario read without it.
  bool robot_checked = false;
  calib::CalibratorOptions calibrator;
  calib::StrategyOptions strategy;
  TestSetSpec test_set;
  std::uint64_t seed = 1;  ///< master seed; every stream below is derived from it

  /// Seeds derived from `seed` (paired comparisons: same seed, same twin, pool and test set).
  /// The simulator's seed: its drawn distortions and its sensor-noise stream (twin::Twin,
  /// twin::DrawActualGeometry, twin::SensorNoise), in either simulator.
  std::uint64_t DistortionSeed() const;
  std::uint64_t PoolSeed() const;
  std::uint64_t TestSetSeed() const;
  std::uint64_t StrategySeed() const;
  std::uint64_t HyperparameterSeed() const;
  /// Re-derives the seeds stored in calibrator and strategy after `seed` changed.
  void ApplySeeds();
};

/// Parses and validates a scenario file; relative paths in it are resolved against its
/// folder. `check_robot` also loads the robot to check per-joint list lengths.
/// Throws ScenarioError listing every problem.
Scenario LoadScenario(const std::string& path, bool check_robot = true);
/// Same from text; `source_name` names it in messages, `base_dir` resolves relative paths.
Scenario LoadScenarioString(const std::string& text, const std::string& source_name,
                            const std::string& base_dir, bool check_robot = true);

/// Levenshtein distance (for near-miss suggestions).
using kinematics::EditDistance;

/// Stable 64-bit FNV-1a hash, as 16 hex digits.
std::string HashHex(const std::string& text);

}  // namespace twincal::app
