// SPDX-License-Identifier: MIT
// Plain options of the digital twin: which distortions are on and how large they are, the
// sensor, the environment and the simulation settings: the one description of them, read
// from the twin options file and embedded by scenarios (app/src/scenario.h). Each part's
// range checks (IsValid) and YAML field table (options_yaml.h) are in twin_options.cc, so a
// new option is its member here and its line there. docs/twin_options.md documents the YAML
// form field by field.
//
// Frames: "base" is the robot's base link frame, which is also the simulation world frame
// (gravity and the ground plane are given in it); "tool" is the model's tool frame;
// "meas" is the measurement frame of the sensor; "marker" is the point/frame the sensor
// sees, rigidly attached to the tool.
#pragma once

#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

#include "twincal/kinematics/gravity.h"

namespace twincal::twin {

/// Geometric errors of the twin relative to the nominal model.
struct GeometricPerturbation {
  enum class Parameters {
    kNone,    ///< no geometric error
    kOrigin,  ///< RobotModel origin parameters: per joint [x y z roll pitch yaw offset], tool
    kDh,      ///< DH parameters per joint [d a alpha theta_offset]; needs a DH model
  };
  Parameters parameters = Parameters::kNone;
  /// Given additive errors (m, rad), size 7 n + 6 (kOrigin) or 4 n (kDh). When empty, errors
  /// are drawn uniformly in [-bounds, +bounds] with the twin's seed.
  Eigen::VectorXd delta;
  /// Half-widths of the uniform draw, same size as delta would have (m, rad).
  Eigen::VectorXd bounds;
  /// Multiplies the half-widths (`bounds` or those of `bounds_file`), >= 0.
  double scale = 1.0;
  /// kDh only, used when `bounds` is empty: a *.bounds.yaml file (urdf/README.md) with d, a,
  /// alpha half-widths per joint (theta_offset bound 0).
  std::string bounds_file;

  /// Robot-independent range checks: false and *error = "field: expected ..., got ..."
  /// (field relative to this struct) on the first problem.
  bool IsValid(std::string* error) const;
};

/// Encoder offsets: the actual joint angle is the command plus the offset (rad or m).
struct EncoderOffsets {
  /// Given offsets, size n; when empty and `bound` > 0 they are drawn in [-bound, bound].
  Eigen::VectorXd values;
  double bound = 0.0;  ///< rad or m

  bool IsValid(std::string* error) const;  ///< as GeometricPerturbation::IsValid
};

/// A compliant link: two rotational springs (one per bending axis, both perpendicular to the
/// link's beam) at a hinge one third along the beam, from the body's joint to the next joint
/// (or the tool). With stiffness k = 4 E I / (3 L) the tip deflection and tip slope under a
/// tip load equal the Euler-Bernoulli cantilever's (P L^3 / 3EI and P L^2 / 2EI).
struct LinkBending {
  std::string link;  ///< body (URDF link) name, or "*" for every body with a beam
  /// Spring stiffness at the hinge (N m/rad). When 0 it comes from the beam properties.
  double stiffness = 0.0;
  double youngs_modulus = 0.0;  ///< E (Pa)
  double second_moment = 0.0;   ///< I, area moment of inertia of the section (m^4)
  double length = 0.0;          ///< L (m) for the stiffness; 0: the link's beam length

  bool IsValid(std::string* error) const;  ///< as GeometricPerturbation::IsValid
};

/// Largest total play a joint may have (rad, exclusive): the twin's check, and the scenario's.
inline constexpr double kMaxBacklashWidth = 0.5;

/// Gear backlash of one joint: the link is free on a motor-side rotor within +-width/2.
struct JointBacklash {
  std::string joint;   ///< joint name, or "*" for every revolute joint
  double width = 0.0;  ///< total play b (rad), in [0, kMaxBacklashWidth)
  /// Reflected rotor inertia about the joint axis (kg m^2): rotor inertia times gear ratio^2.
  double rotor_inertia = 0.05;
  /// Viscous damping between rotor and link (N m s/rad).
  double damping = 0.5;

  bool IsValid(std::string* error) const;  ///< as GeometricPerturbation::IsValid
};

/// A point mass rigidly attached to the tool.
struct Payload {
  double mass = 0.0;                                     ///< kg
  Eigen::Vector3d p_tool_com = Eigen::Vector3d::Zero();  ///< m, tool frame

  bool IsValid(std::string* error) const;  ///< as GeometricPerturbation::IsValid
};

/// What the sensor reports: X_meas_marker = noise * X_meas_base X_base_tool X_tool_marker.
struct SensorOptions {
  enum class Kind { kPose, kPosition };
  Kind kind = Kind::kPose;
  double sigma_position = 0.0;  ///< m, per axis, Gaussian
  double sigma_rotation = 0.0;  ///< rad, per axis of the rotation vector, Gaussian
  /// Relative error of the sensor's length scale (dimensionless, |.| < 0.1): it reports
  /// (1 + scale_error) times the true position, about the measurement frame's origin (a laser
  /// tracker's uncompensated air refraction or temperature: 1e-5 is 10 ppm). Not a calibrated
  /// quantity: a bias the calibrator should be robust to.
  double scale_error = 0.0;
  /// Pose of the robot base in the measurement frame (unknown to the calibrator).
  Eigen::Isometry3d X_meas_base = Eigen::Isometry3d::Identity();
  /// Pose of the measured marker in the tool frame.
  Eigen::Isometry3d X_tool_marker = Eigen::Isometry3d::Identity();

  bool position_only() const { return kind == Kind::kPosition; }
  /// The report for the noise-free X_meas_marker (measurement frame) given standard normal
  /// draws n_position and n_rotation: position (1 + scale_error) p + sigma_position
  /// n_position; rotation
  /// Exp(sigma_rotation n_rotation) R, or identity for a position sensor.
  Eigen::Isometry3d Report(const Eigen::Isometry3d& X_meas_marker,
                           const Eigen::Vector3d& n_position,
                           const Eigen::Vector3d& n_rotation) const;
  bool IsValid(std::string* error) const;  ///< as GeometricPerturbation::IsValid
};

/// An obstacle the arm must not touch: a box of full extents `size` (m) at X_base_box.
struct KeepOutBox {
  std::string name;
  Eigen::Isometry3d X_base_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();

  bool IsValid(std::string* error) const;  ///< as GeometricPerturbation::IsValid
};

struct EnvironmentOptions {
  bool ground = false;         ///< a ground plane z = ground_height (base frame), normal +z
  double ground_height = 0.0;  ///< m
  std::vector<KeepOutBox> keep_out;

  bool IsValid(std::string* error) const;  ///< as GeometricPerturbation::IsValid
};

struct SimulationOptions {
  /// How Measure settles (docs/twin_options.md): kStatic, the quasi-static fixed point only;
  /// kDynamic, the quasi-static fixed point, then Bullet dynamics (PD joint motors, spring
  /// torques, free play held at its rest side) stepped until the settle criterion holds.
  enum class Settle { kStatic, kDynamic };
  Settle settle = Settle::kStatic;
  double dt = 1e-3;                                            ///< s, fixed step
  Eigen::Vector3d gravity = kinematics::DefaultGravityBase();  ///< m/s^2, base frame
  double settle_threshold = 1e-7;           ///< m per step of tool (marker origin) motion
  double settle_threshold_rotation = 1e-7;  ///< rad per step of tool rotation
  int settle_steps = 5;                     ///< consecutive steps below the thresholds
  int max_steps = 20000;  ///< step cap per Measure (static sweeps plus dynamic steps)
  /// PGS iteration cap per dynamic step (it stops early once converged)
  int solver_iterations = 1000;
  double motor_max_torque = 1000.0;  ///< N m (or N): the motor impulse cap is this times dt
  /// Bullet joint-motor gains (dimensionless, (0, 1]): the fraction of the position error and
  /// of the velocity error the motor constraint removes per step (kDynamic only).
  double motor_position_gain = 1.0;
  double motor_velocity_gain = 1.0;
  double bending_damping_ratio = 1.0;  ///< of the bending springs

  bool IsValid(std::string* error) const;  ///< as GeometricPerturbation::IsValid
};

struct TwinOptions {
  GeometricPerturbation geometric;
  EncoderOffsets encoder_offsets;
  std::vector<LinkBending> bending;
  std::vector<JointBacklash> backlash;
  Payload payload;
  SensorOptions sensor;
  EnvironmentOptions environment;
  SimulationOptions simulation;

  /// Checks ranges that do not depend on the robot (non-negative sigmas, dt > 0, ...): each
  /// part's IsValid in turn. Returns false and sets *error to "field: expected ..., got ..."
  /// on the first problem, the field a path from here ("simulation.dt", "backlash[1].width").
  bool IsValid(std::string* error) const;
};

/// Where an options part enters (a constructor, a function taking it): throws
/// std::invalid_argument(prefix + the part's IsValid message) when it is not valid, e.g.
/// CheckValid(spec.simulation, "SimulatedArm: simulation.").
template <typename Part>
void CheckValid(const Part& part, const std::string& prefix) {
  std::string error;
  if (!part.IsValid(&error)) throw std::invalid_argument(prefix + error);
}

}  // namespace twincal::twin
