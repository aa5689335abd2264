// SPDX-License-Identifier: MIT
// The parametric step of the hybrid and parametric calibrators: identify the geometric
// parameters (and, when asked, the physical terms of physical_model.h) from the
// measurements so far.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "twincal/calib/measurement.h"
#include "twincal/calib/parametric_calibration.h"
#include "twincal/kinematics/gravity.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// What the calibrator's parametric step estimates besides the geometry.
struct ParametricStepOptions {
  /// kNonlinear: Ceres nonlinear least squares (CalibrateNonlinear). kLinearized: the
  /// Kalibrot-style iterated linearized least squares (CalibrateLinearized, pseudo-inverse
  /// form), which takes the measurement frame and marker as known (identity, zero).
  enum class Method { kNonlinear, kLinearized };
  Method method = Method::kNonlinear;
  bool estimate_encoder_offsets = true;
  bool estimate_X_meas_base = false;    ///< the tracker's pose, unknown to the calibrator
  bool estimate_p_tool_marker = false;  ///< the marker's offset on the tool
  double huber_delta = 0.0;             ///< Huber loss scale (whitened units); 0: squared loss
  /// Physical terms (kNonlinear only): joint compliance, link bending, payload, backlash.
  PhysicalTerms physics;
  /// Solves again with the loads on the geometry just found, at most this many times, until
  /// no geometric parameter moves by more than 1e-5 (m or rad) between passes (>= 0).
  int max_load_passes = 2;
  /// With physical terms (kNonlinear): after the warm-started fit, solve once more from its
  /// geometry with the physical terms at their prior mean and keep the lower MAP cost, so
  /// that a distant basin an early fit fell into is not carried to every later refresh.
  bool restart_physics = true;
  /// Maximum a posteriori (kNonlinear): Gaussian priors on every estimated entry, so that the
  /// step runs from the first measurement. Off (the default): least squares with rank
  /// analysis, skipped while there are fewer residuals than twice the unknowns. Off by
  /// default because on the 2R arm (calibrator_test, 30 GP-UCB measurements, seeds 1-2) the
  /// MAP step warm-started from measurement 1 ended at 7.9 and 2.0 mm hybrid, against 1e-6 m
  /// for the least-squares step; scenarios/wam7_real.yaml turns it on.
  bool use_priors = false;
  NonlinearCalibrationOptions::PriorOptions priors;
  Eigen::VectorXd physics_prior_mean;  ///< size 4 n + 4 or empty (zeros)
  /// A known payload (kg; m, tool frame): the payload's prior mean and starting point, and
  /// part of the loads when the payload is not estimated.
  double payload_guess_mass = 0.0;
  Eigen::Vector3d payload_guess_p_tool_com = Eigen::Vector3d::Zero();
  /// The estimated payload's centre of mass lies within this distance of the tool frame's
  /// origin (m; NonlinearCalibrationOptions::payload_radius_m; +inf: no bound).
  double payload_radius_m = std::numeric_limits<double>::infinity();
  /// A urdf/*.bounds.yaml file for the geometry priors (sigma b / sqrt(3)); read by the
  /// Calibrator into priors.bounds.
  std::string prior_bounds_file;
  Eigen::Vector3d gravity_base = kinematics::DefaultGravityBase();  ///< m/s^2, base frame
  /// The sensor's frame is levelled (its z axis up, as a laser tracker's level sensor sets
  /// it): gravity is g_meas = -|gravity_base| z_meas, and each solve takes it into the base
  /// frame through the measurement frame it starts from, g_base = R_meas_base^T g_meas (the
  /// load passes through the one it finds). The loads then follow where the fit puts the
  /// base: an arm whose first axis is not vertical (a base that is not level, or joint-origin
  /// errors that the measurement frame absorbs kinematically) gets the gravity its links
  /// feel. A tilt below 2e-4 rad is taken as none (gravity_base as given), so that on a
  /// level base the fit's noise does not load a vertical axis. Off: gravity_base is taken in
  /// the base frame as given.
  bool sensor_level = false;

  /// max_load_passes >= 0, huber_delta >= 0, payload_radius_m > 0, a payload guess of finite
  /// mass >= 0 and finite centre within the radius, finite gravity, prior sigmas > 0; else
  /// false with *why.
  bool IsValid(std::string* why) const;
};

/// The parametric step's estimate: geometry, measurement frame, marker, physical terms and
/// (with priors) their posterior covariance (NonlinearCalibrationResult::PredictMeasurement
/// predicts the measured pose).
using ParametricEstimate = NonlinearCalibrationResult;

/// The prior mean of the physical parameters: physics_prior_mean, else zeros with the payload
/// guess.
Eigen::VectorXd PhysicsPriorMean(const kinematics::RobotModel& nominal,
                                 const ParametricStepOptions& options);

/// The estimate of no measurement: the nominal geometry, identity frame, zero terms.
ParametricEstimate NominalEstimate(const kinematics::RobotModel& nominal,
                                   const ParametricStepOptions& options);

/// Identification on `measurements` (in the order they were taken), started from `previous`
/// (the last identification in a loop), so that each refresh continues from the last
/// solution as data come in: restarting every refresh from the nominal fell into distant
/// local minima (on the lander hybrid at budget 60, seeds 1..10, median hold-out error 1.2 to
/// 1.6 mm with worst seeds of 12 to 14 mm, against 0.008 to 0.98 mm warm-started;
/// docs/reproduction.md). With priors their means stay the nominal: only the starting point
/// moves. Returns `previous` unchanged when the solver fails, or (without priors) when the
/// measurements are too few (fewer residuals than twice the unknowns); *ok (if given) tells
/// which. The linearized method restarts from `nominal` every time, as Kalibrot does. A
/// nonlinear warm start that fails, or ends above 5 times the fit RMS the sensor noise alone
/// would leave (at least 10 um), is tried again from the nominal; the better fit is kept.
/// *failure (if given) is emptied, then, when `previous` comes back because every solve
/// failed, set to the last failed solve's summary ("termination: message"); a skip for too
/// few measurements leaves it empty.
ParametricEstimate IdentifyParametric(const kinematics::RobotModel& nominal,
                                      const ParametricEstimate& previous,
                                      const std::vector<Measurement>& measurements,
                                      const ParametricStepOptions& options, bool* ok = nullptr,
                                      std::string* failure = nullptr);

/// The estimate's geometry with the measurement frame folded into the first joint's origin
/// and the marker into the tool transform: its ToolPose predicts X_meas_tool of the rigid
/// part (no physical terms). For export and for what needs a RobotModel.
kinematics::RobotModel FoldedModel(const ParametricEstimate& estimate);

}  // namespace twincal::calib
