// SPDX-License-Identifier: MIT
// Nonlinear least-squares calibration (Ceres) of the geometry with nuisance frames (the
// measurement station X_meas_base and the tool marker p_tool_marker), physical terms and
// optional priors. The residual is measurement_residual.h's; the cost of one measurement is
// measurement_cost.h's.
//
// Physical terms (optional, physical_model.h): joint compliance q_eff_i = q_i + c_i tau_i(q)
// (tau_i the static gravity torque about joint i, N m or N, of the nominal model plus payload
// at the commanded q; c_i in rad/(N m) or m/N), link bending about two axes at a hinge one
// third along each link, an unknown payload (mass and first moment) and backlash (half-width
// beta_i on the side of the gravity torque, or of the last move for an unloaded joint). The
// prediction becomes X_meas_base * PhysicalToolPose(...). The measurements are taken to be in
// the order the arm visited them (the last-move side). The corrected URDF cannot carry these
// terms: they are returned separately.
//
// Priors (maximum a posteriori, optional): with PriorOptions::enabled, each estimated entry
// x_k of [geometry, X_meas_base, p_tool_marker, physics] gets a Gaussian prior N(mu_k,
// sigma_k^2): the cost gains 0.5 sum_k ((x_k - mu_k) / sigma_k)^2, the fit runs from one
// measurement on, and unidentifiable directions stay at the prior mean instead of being held
// by rank analysis. mu is the nominal geometry, the initial frame and marker, zero physical
// terms (payload: physics_prior_mean). The posterior covariance is the Gauss-Newton
// (J^T W J + Sigma_0^-1)^-1 at the solution over the estimated entries (zero rows and
// columns for the fixed ones). The payload's mass is bounded below by 0 (kg).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "twincal/calib/calibration_summary.h"
#include "twincal/calib/geometric_parameters.h"
#include "twincal/calib/identifiability.h"
#include "twincal/calib/measurement.h"
#include "twincal/calib/parameter_bounds.h"
#include "twincal/calib/physical_model.h"
#include "twincal/kinematics/gravity.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

struct NonlinearCalibrationOptions {
  ParameterSet parameter_set = ParameterSet::kAuto;
  /// Geometric entries to estimate (size NumGeometricParameters); empty: all.
  std::vector<bool> mask;
  /// If false, the encoder offset entries (EncoderOffsetEntries) are held fixed.
  bool estimate_encoder_offsets = true;
  /// Geometric bounds around the nominal; empty: unbounded.
  ParameterBounds bounds;

  /// Pose of the robot base in the measurement frame (6 parameters: translation m, rotation
  /// vector rad), estimated from X_meas_base_initial when estimate_X_meas_base.
  bool estimate_X_meas_base = false;
  Eigen::Isometry3d X_meas_base_initial = Eigen::Isometry3d::Identity();
  /// Position of the tracked marker in the tool frame (3 parameters, m).
  bool estimate_p_tool_marker = false;
  Eigen::Vector3d p_tool_marker_initial = Eigen::Vector3d::Zero();
  /// Per-joint compliance c (n parameters; file comment), from compliance_initial (empty:
  /// zeros). The same as physics.joint_compliance. gravity_base: gravity acceleration in the
  /// base frame (m/s^2).
  bool estimate_compliance = false;
  Eigen::VectorXd compliance_initial;
  Eigen::Vector3d gravity_base = kinematics::DefaultGravityBase();
  /// Physical terms to estimate (physical_model.h) and their starting values phi (size
  /// 4 n + 4, PhysicalLayout; empty: zeros, then compliance_initial).
  PhysicalTerms physics;
  Eigen::VectorXd physics_initial;
  /// The geometry the gravity loads and the bending beams are computed on (empty: the
  /// nominal). The loads are held fixed during a solve; IdentifyParametric passes the
  /// previous estimate's geometry and solves again until it stops moving (a fixed point), so
  /// that link-length errors of centimetres do not bias the sag or flip a backlash side.
  std::optional<kinematics::RobotModel> load_model;
  /// Starting geometry (size NumGeometricParameters; empty: the nominal's). With priors the
  /// prior stays centred on the nominal: a warm start moves only the initial point.
  Eigen::VectorXd geometry_initial;

  struct PriorOptions {
    bool enabled = false;
    /// Standard deviations per block; an empty vector takes the defaults below, a +inf entry
    /// leaves that entry without prior. Geometry (size P): from `bounds` where finite (a
    /// uniform +-b has sigma b / sqrt(3)), else length_m, angle_rad, encoder_offset_rad.
    Eigen::VectorXd geometry_sigma;
    double length_m = 1e-3;
    double angle_rad = 2e-3;
    double encoder_offset_rad = 5e-3;
    double X_meas_base_position_m = 10.0;    ///< X_meas_base translation: nearly uninformative
    double X_meas_base_rotation_rad = 3.14;  ///< X_meas_base rotation vector
    double marker_m = 0.1;                   ///< p_tool_marker
    double compliance = 1e-4;                ///< rad/(N m), joint and bending
    double payload_mass_kg = 2.0;
    double payload_moment_kgm = 0.2;  ///< first moment m p (kg m)
    double backlash_rad = 1e-3;       ///< half-width
    /// Geometric bounds that set geometry sigmas only (not hard bounds); empty: `bounds`.
    ParameterBounds bounds;
  };
  PriorOptions priors;
  /// Prior mean of phi (size 4 n + 4; empty: zeros), e.g. a known nominal payload.
  Eigen::VectorXd physics_prior_mean;
  /// With the payload estimated: its centre of mass lies within this distance (m) of the tool
  /// frame's origin, |m p_tool_com| <= payload_radius_m m (kg m), held by a stiff squared
  /// hinge that is zero inside the bound (+inf, the default: no bound). The mass is bounded
  /// below by 0 either way. Box bounds cannot state this coupling; the posterior covariance
  /// does not include the hinge.
  double payload_radius_m = std::numeric_limits<double>::infinity();

  /// > 0: Huber loss with this scale on each measurement's whitened residual norm.
  double huber_delta = 0;

  enum class LinearSolver { kAuto, kDenseQr, kSparseNormalCholesky };
  /// kAuto: SPARSE_NORMAL_CHOLESKY (SuiteSparse) when residuals x parameters exceeds
  /// sparse_threshold, DENSE_QR otherwise.
  LinearSolver linear_solver = LinearSolver::kAuto;
  double sparse_threshold = 2e5;

  int max_iterations = 100;
  double function_tolerance = 1e-15;
  double gradient_tolerance = 1e-15;
  double parameter_tolerance = 1e-15;
  /// Hold the parameters found unidentifiable at the initial point fixed.
  bool hold_unidentifiable_fixed = true;
  IdentifiabilityOptions identifiability;

  bool IsValid(std::string* error) const;
};

struct NonlinearCalibrationResult {
  kinematics::RobotModel model;  ///< calibrated geometry (encoder offsets included)
  ParameterSet parameter_set = ParameterSet::kDh;
  std::vector<std::string> parameter_names;  ///< geometric
  Eigen::VectorXd nominal_parameters;
  Eigen::VectorXd parameters;
  Eigen::Isometry3d X_meas_base = Eigen::Isometry3d::Identity();
  Eigen::Vector3d p_tool_marker = Eigen::Vector3d::Zero();
  Eigen::VectorXd compliance;  ///< size n (zeros unless estimated): physics.head(n)
  Eigen::VectorXd physics;     ///< phi, size 4 n + 4 (PhysicalLayout)
  Eigen::Vector3d gravity_base = kinematics::DefaultGravityBase();
  /// The nominal model: which joints carry no static load is judged on it.
  kinematics::RobotModel nominal;
  /// The loads and beams come from load_model (NonlinearCalibrationOptions::load_model).
  kinematics::RobotModel load_model;
  BeamGeometry beams;
  CalibrationSummary summary;
  /// The whole parameter vector [geometry (P), X_meas_base (6), p_tool_marker (3), physics
  /// (4 n + 4)] with names, posterior covariance (zero where not estimated; filled when
  /// priors are on, else the Gauss-Newton inverse of J^T W J on the estimated entries) and
  /// standard deviations.
  std::vector<std::string> all_names;
  Eigen::VectorXd all_values;
  Eigen::MatrixXd covariance;
  Eigen::VectorXd stddev;
  /// The prior's standard deviation of every entry of all_values (+inf: no prior; all of
  /// them without NonlinearCalibrationOptions::priors), in all_values' units.
  Eigen::VectorXd prior_stddev;

  /// Predicted measured pose at commanded q reached from q_previous (nullptr: approached from
  /// below): X_meas_base * PhysicalToolPose, translation moved to the marker (m, measurement
  /// frame).
  Eigen::Isometry3d PredictMeasurement(const Eigen::VectorXd& q,
                                       const Eigen::VectorXd* q_previous = nullptr) const;
  /// d PredictMeasurement / d all_values at every column of Q (n x M, each approached from
  /// below), stacked: rows [3 j, 3 j + 3) the marker position (m) of configuration j, and
  /// when !position_only rows 3 M + 3 j.. its rotation vector (rad, the identification
  /// Jacobian of the left rotation error). (3 M or 6 M) x all_values.size(), exact for the
  /// model with the loads held (the geometry columns are the bent chain's). Empty when
  /// all_values is. With expected_side, each loaded joint's free-play side is its expectation
  /// under the torque spread the payload's covariance leaves (TorqueStddev, PoseLoads::tau_sd):
  /// the Jacobian of the mean prediction over that uncertainty, which selection uses
  /// (parametric_posterior.h), instead of the MAP prediction's.
  Eigen::MatrixXd PredictionJacobians(const Eigen::MatrixXd& Q, bool position_only,
                                      bool expected_side = false) const;
};

NonlinearCalibrationResult CalibrateNonlinear(const kinematics::RobotModel& nominal,
                                              const std::vector<Measurement>& measurements,
                                              const NonlinearCalibrationOptions& options = {});

/// The identifiability analysis a calibration with these options would run (at the initial
/// point, on the identification Jacobian: rotation rows at zero rotation error, so it does not
/// depend on the measured values), without solving. Indices refer to the concatenated vector
/// [geometry (P), X_meas_base (6: x y z rx ry rz), p_tool_marker (3), physics (4 n + 4)].
IdentifiabilityReport AnalyzeCalibrationIdentifiability(
    const kinematics::RobotModel& nominal, const std::vector<Measurement>& measurements,
    const NonlinearCalibrationOptions& options);

}  // namespace twincal::calib
