// SPDX-License-Identifier: MIT
// Scenario files: a YAML description of one calibration experiment (the arm, its distortions,
// the sensor, the environment, the calibrator, the strategy, the budget and the hold-out test
// set), parsed and validated into a plain Scenario. Field reference: docs/scenarios.md.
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

namespace twincal::app {

/// Every problem found in a scenario, one "file:line: field: message" per entry.
class ScenarioError : public std::invalid_argument {
 public:
  explicit ScenarioError(std::vector<std::string> problems);
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::vector<std::string> problems_;
};

/// Geometric errors injected into the twin: drawn uniformly inside the DH bounds (the
/// paper's Table I, times `scale`), or given explicitly as DH deltas per joint.
struct GeometricDistortion {
  enum class Mode { kNone, kRandom, kValues };
  Mode mode = Mode::kNone;
  std::string bounds_file;  ///< absolute path (kRandom)
  double scale = 1.0;       ///< multiplies the bounds (kRandom)
  /// kValues: per joint [d (m), a (m), alpha (rad), theta (rad)] deltas, size n.
  std::vector<Eigen::Vector4d> values;
};

struct BendingDistortion {
  bool enabled = false;
  /// Bending stiffness of each link (N m/rad), size n; 0 leaves a link rigid.
  std::vector<double> stiffness;
  int segments = 1;  ///< spring joints per bending axis per link (1 or 2)
};

struct PayloadDistortion {
  double mass = 0.0;                                     ///< kg at the tool
  Eigen::Vector3d p_tool_com = Eigen::Vector3d::Zero();  ///< m, tool frame
};

struct DistortionSpec {
  GeometricDistortion geometric;
  std::vector<double> encoder_offsets;  ///< rad (or m) per joint, empty: none
  BendingDistortion bending;
  std::vector<double> backlash;  ///< total play per joint (rad), empty: none
  PayloadDistortion payload;
  /// True if anything beyond geometry and encoder offsets is asked for (needs the Bullet twin).
  bool NeedsDynamics() const;
};

struct SensorSpec {
  bool position_only = false;
  double sigma_position = 0.0;  ///< standard deviation per coordinate (m)
  double sigma_rotation = 0.0;  ///< standard deviation per rotation-vector component (rad)
  /// Pose of the robot base in the sensor frame (the tracker's registration).
  Eigen::Isometry3d X_meas_base = Eigen::Isometry3d::Identity();
  /// Pose of the tracked marker in the tool frame.
  Eigen::Isometry3d X_tool_marker = Eigen::Isometry3d::Identity();
};

/// An axis-aligned box in the robot base frame that no link may enter (m).
struct KeepOutBox {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

struct EnvironmentSpec {
  std::optional<double> ground_height;  ///< z of a ground plane in the base frame (m)
  double clearance = 0.0;               ///< minimum distance kept from obstacles (m)
  std::vector<KeepOutBox> keep_out;
  Eigen::Vector3d gravity = kinematics::DefaultGravityBase();  ///< m/s^2, base frame
};

/// How the Bullet twin settles each measurement (the twin's simulation options,
/// docs/twin_options.md); unset fields keep the twin's defaults.
struct SimulationSpec {
  /// Step cap per measurement (simulation.max_steps); 0: the twin's default. A pose that does
  /// not settle within it is not measured: the run records it and skips it.
  int max_steps = 0;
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

  DistortionSpec distortions;
  SensorSpec sensor;
  EnvironmentSpec environment;
  SimulationSpec simulation;
  calib::CalibratorOptions calibrator;
  calib::StrategyOptions strategy;
  TestSetSpec test_set;
  std::uint64_t seed = 1;  ///< master seed; every stream below is derived from it

  /// Seeds derived from `seed` (paired comparisons: same seed, same twin, pool and test set).
  std::uint64_t DistortionSeed() const;
  std::uint64_t SensorSeed() const;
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
