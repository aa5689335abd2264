// SPDX-License-Identifier: MIT
// The digital twin: a Bullet multibody of the arm with its distortions and a sensor. It is the
// ground truth the calibrator is scored against; the calibrator sees only Measurement's
// measured part.
//
// Measure(q_cmd): the actual joint angles are q_cmd + joint offset + encoder offset; the
// motor-side joints take them, the passive joints (springs, free play) relax quasi-statically
// to the equilibrium under gravity (docs/twin_options.md), and the
// settled tool pose is read from Bullet's link world transforms (not from the kinematics
// module's FK). With simulation.settle dynamic, Bullet dynamics (PD joint motors, spring
// torques) is then stepped from that equilibrium until the tool is still (a cross-check). Settling
// starts from the previous equilibrium; backlash near zero load takes the trailing side of each
// joint's last move, so it depends on the command history; the same options, seed and command
// sequence give bit-identical results in any process.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "twincal/kinematics/robot_model.h"
#include "twincal/twin/perturbation.h"
#include "twincal/twin/safety_checker.h"
#include "twincal/twin/twin_options.h"

namespace twincal::twin {

class SimulatedArm;
class BodyShapes;

/// A numerical outcome that leaves no valid measurement (the arm did not settle).
class TwinError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Measurement {
  Eigen::VectorXd q_cmd;  ///< commanded joint values (rad or m), size n
  /// What the sensor reports, in the measurement frame, with noise (SensorOptions::Report):
  /// X_meas_marker = noise * X_meas_base * X_base_tool * X_tool_marker.
  /// When position_only, only the translation is measured and the rotation is identity.
  Eigen::Isometry3d X_meas_marker_measured = Eigen::Isometry3d::Identity();
  bool position_only = false;
  /// Truth, for scoring only: the noise-free settled pose of the tool in the base frame.
  Eigen::Isometry3d X_base_tool_truth = Eigen::Isometry3d::Identity();
  /// Truth of what the sensor sees (noise-free X_meas_marker).
  Eigen::Isometry3d X_meas_marker_truth = Eigen::Isometry3d::Identity();
  int settle_steps = 0;   ///< simulation steps taken to settle (sweeps plus dynamic steps)
  int dynamic_steps = 0;  ///< of which Bullet dynamic steps (simulation.settle dynamic)
};

class Twin {
 public:
  /// \param[in] nominal the nominal model; its collision geometry must have resolved mesh
  ///   paths (LoadOptions::require_meshes).
  /// \param[in] options distortions, sensor, environment, simulation (validated here).
  /// \param[in] seed seeds the drawn distortions and the sensor noise.
  /// Throws std::invalid_argument (bad option value, naming the field) or
  /// kinematics::ModelError (geometry that cannot be loaded, naming the mesh).
  Twin(const kinematics::RobotModel& nominal, const TwinOptions& options, std::uint64_t seed);
  ~Twin();
  Twin(const Twin&) = delete;
  Twin& operator=(const Twin&) = delete;

  /// Commands q_cmd (size n, rad or m), settles and measures. Throws std::invalid_argument
  /// naming the joint for a command outside the joint limits (or of the wrong size) and
  /// TwinError when the arm does not settle within simulation.max_steps.
  Measurement Measure(const Eigen::VectorXd& q_cmd);

  /// Whether q_cmd is free of self-collision (non-adjacent bodies) and of contact with the
  /// environment, for the twin's actual geometry (geometric errors and encoder offsets; no
  /// sag). reason names the bodies or obstacle.
  SafetyResult IsSafe(const Eigen::VectorXd& q_cmd) const;

  const kinematics::RobotModel& nominal_model() const { return nominal_; }
  /// Truth: the nominal model with the geometric errors applied.
  const kinematics::RobotModel& actual_model() const { return actual_; }
  /// Truth: encoder offsets (size n) and the geometric delta applied (empty for none).
  const Eigen::VectorXd& encoder_offsets() const { return encoder_offsets_; }
  const Eigen::VectorXd& geometric_delta() const { return geometric_delta_; }
  const TwinOptions& options() const { return options_; }

  /// Truth: rigid-body tool pose of the actual geometry (no bending, backlash, payload sag)
  /// at q_cmd: actual_model().ToolPose(q_cmd + encoder_offsets()) (ActualGeometry::ToolPose).
  Eigen::Isometry3d RigidToolPose(const Eigen::VectorXd& q_cmd) const;
  /// Truth: settled free-play angle of joint i after the last Measure (rad).
  double BacklashAngle(int joint) const;
  /// Truth: settled X_base_body of every body (size n + 1) after the last Measure.
  std::vector<Eigen::Isometry3d> SettledBodyPoses();
  /// Bullet links of the multibody (joints, rotors and bending segments).
  int num_bullet_links() const;

 private:
  kinematics::RobotModel nominal_;
  TwinOptions options_;
  kinematics::RobotModel actual_;
  Eigen::VectorXd encoder_offsets_;
  Eigen::VectorXd geometric_delta_;
  Eigen::VectorXd joint_offsets_;  // joint.offset of the actual model (added by the twin)
  SensorNoise noise_;
  std::unique_ptr<BodyShapes> shapes_;
  std::unique_ptr<SimulatedArm> arm_;
  std::unique_ptr<SafetyChecker> safety_;
};

}  // namespace twincal::twin
