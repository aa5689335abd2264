// SPDX-License-Identifier: MIT
// Parametric kinematic calibration: the paper's linearized calibration (Lin-QP, iterated as
// Kalibrot does), nonlinear least squares with nuisance frames (Ceres), and export of the
// calibrated model as a corrected URDF.
//
// Residual of one measurement (both calibrators; sigma = 0 means weight 1):
//   position:  r_p = (p_meas_marker_predicted - p_meas_marker_measured) / sigma_position   (3)
//   rotation:  r_w = Log(R_meas_tool_predicted R_meas_tool_measured^T) / sigma_rotation   (3,
//              full-pose measurements only)
// with the prediction in the measurement frame
//   X_meas_tool_predicted = X_meas_base * X_base_tool(q_eff; geometric parameters),
//   p_meas_marker_predicted = X_meas_tool_predicted * p_tool_marker,
// and the cost 0.5 * sum of squared residuals (Ceres' convention). The tracked point of a
// full-pose measurement is the marker, its orientation the tool frame's.
//
// Physical terms (nonlinear calibrator, optional, physical_model.h): joint compliance
// q_eff_i = q_i + c_i tau_i(q) (tau_i the static gravity torque about joint i, N m or N, of
// the nominal model plus payload at the commanded q; c_i in rad/(N m) or m/N), link bending
// about two axes at a hinge one third along each link, an unknown payload (mass and first
// moment) and backlash (half-width beta_i on the side of the gravity torque, or of the last
// move for an unloaded joint). The prediction becomes X_meas_base * PhysicalToolPose(...).
// The measurements are taken to be in the order the arm visited them (the last-move side).
// The corrected URDF cannot carry these terms: they are returned separately.
//
// Priors (maximum a posteriori, optional): with PriorOptions::enabled, each estimated entry
// x_k of [geometry, X_meas_base, p_tool_marker, physics] gets a Gaussian prior N(mu_k,
// sigma_k^2): the cost gains 0.5 sum_k ((x_k - mu_k) / sigma_k)^2, the fit runs from one
// measurement on, and unidentifiable directions stay at the prior mean instead of being held
// by rank analysis. mu is the nominal geometry, the initial frame and marker, zero physical
// terms (payload: physics_prior_mean). The posterior covariance is the Gauss-Newton
// (J^T W J + Sigma_0^-1)^-1 at the solution over the estimated entries (zero rows and
// columns for the fixed ones).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "twincal/calib/geometric_parameters.h"
#include "twincal/calib/identifiability.h"
#include "twincal/calib/measurement.h"
#include "twincal/calib/parameter_bounds.h"
#include "twincal/calib/physical_model.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

enum class TerminationType {
  kConvergence,    ///< a tolerance was met
  kNoConvergence,  ///< the iteration limit was reached first
  kFailure,        ///< the solver failed (message says why); the result is the initial model
};
const char* ToString(TerminationType type);

/// What a calibration did, in the manner of ceres::Solver::Summary.
struct CalibrationSummary {
  TerminationType termination_type = TerminationType::kFailure;
  std::string message;
  int iterations = 0;
  int num_measurements = 0;
  int num_residuals = 0;
  int num_estimated = 0;    ///< parameters estimated (mask minus unidentifiable)
  double initial_cost = 0;  ///< 0.5 sum of squared whitened residuals (robust loss applied)
  double final_cost = 0;
  double rms_position = 0;  ///< m, RMS over measurements of the position error norm
  double rms_rotation = 0;  ///< rad, RMS over full-pose measurements of the rotation error
  double max_position = 0;  ///< m, largest position error norm
  /// Rank analysis of the stacked identification Jacobian of the masked parameters at the
  /// initial point (AnalyzeCalibrationIdentifiability: indices into the geometric vector for
  /// the linearized calibration, into [geometry, X_meas_base, p_tool_marker, compliance] for
  /// the nonlinear one); the unidentifiable ones were held at their initial values.
  IdentifiabilityReport identifiability;
  std::vector<std::string> estimated_names;

  bool IsSolutionUsable() const { return termination_type != TerminationType::kFailure; }
  /// One paragraph: termination, iterations, costs, RMS errors, identifiability.
  std::string BriefReport() const;
};

/// Position (m) and rotation (rad) errors of `model` against measurements, with a known
/// measurement frame and marker and no compliance: the summary's RMS figures.
struct ResidualStatistics {
  double rms_position = 0, max_position = 0, rms_rotation = 0;
};
ResidualStatistics ComputeResidualStatistics(
    const kinematics::RobotModel& model, const std::vector<Measurement>& measurements,
    const Eigen::Isometry3d& X_meas_base = Eigen::Isometry3d::Identity(),
    const Eigen::Vector3d& p_tool_marker = Eigen::Vector3d::Zero());

// ---- Linearized calibration (Lin-QP) ------------------------------------------------------

/// Options of the iterated linearized calibration. Each iteration linearizes the residuals at
/// the current parameters p (r + J dp, J from the kinematics module), solves for the step dp
/// of the estimated entries, and sets p += dp; it stops when ||dp||_inf <= step_tolerance,
/// or when the cost stops decreasing by more than function_tolerance * cost (a step that
/// raises the cost is undone), or after max_iterations.
struct LinearCalibrationOptions {
  enum class Method {
    kPseudoInverse,  ///< dp = J^+ r (least squares, complete orthogonal decomposition)
    kBounded,        ///< the paper's Lin-QP: box-constrained linear least squares
  };
  Method method = Method::kPseudoInverse;
  ParameterSet parameter_set = ParameterSet::kAuto;
  /// Entries to estimate (size NumGeometricParameters); empty: all.
  std::vector<bool> mask;
  /// kBounded: nominal + lower_delta <= p <= nominal + upper_delta; empty: unbounded.
  ParameterBounds bounds;
  /// Known pose of the robot base in the measurement frame and known marker offset.
  Eigen::Isometry3d X_meas_base = Eigen::Isometry3d::Identity();
  Eigen::Vector3d p_tool_marker = Eigen::Vector3d::Zero();
  int max_iterations = 50;
  double step_tolerance = 1e-14;
  double function_tolerance = 1e-12;
  IdentifiabilityOptions identifiability;

  bool IsValid(std::string* error) const;
};

struct LinearCalibrationResult {
  kinematics::RobotModel model;                    ///< the calibrated model
  ParameterSet parameter_set = ParameterSet::kDh;  ///< resolved
  std::vector<std::string> parameter_names;
  Eigen::VectorXd nominal_parameters;
  Eigen::VectorXd parameters;
  CalibrationSummary summary;
};

/// Calibrates `nominal` against `measurements` (each q of size n). Throws
/// std::invalid_argument on invalid options or measurement sizes (API misuse).
LinearCalibrationResult CalibrateLinearized(const kinematics::RobotModel& nominal,
                                            const std::vector<Measurement>& measurements,
                                            const LinearCalibrationOptions& options = {});

// ---- Nonlinear least squares (Ceres) ------------------------------------------------------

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
  Eigen::Vector3d gravity_base = Eigen::Vector3d(0, 0, -9.80665);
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
    double tracker_position_m = 10.0;    ///< X_meas_base translation: nearly uninformative
    double tracker_rotation_rad = 3.14;  ///< X_meas_base rotation vector
    double marker_m = 0.1;               ///< p_tool_marker
    double compliance = 1e-4;            ///< rad/(N m), joint and bending
    double payload_mass_kg = 2.0;
    double payload_moment_kgm = 0.2;  ///< first moment m p (kg m)
    double backlash_rad = 1e-3;       ///< half-width
    /// Geometric bounds that set geometry sigmas only (not hard bounds); empty: `bounds`.
    ParameterBounds bounds;
  };
  PriorOptions priors;
  /// Prior mean of phi (size 4 n + 4; empty: zeros), e.g. a known nominal payload.
  Eigen::VectorXd physics_prior_mean;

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
  Eigen::Vector3d gravity_base = Eigen::Vector3d(0, 0, -9.80665);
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

  /// Predicted measured pose at commanded q reached from q_previous (nullptr: approached from
  /// below): X_meas_base * PhysicalToolPose, translation moved to the marker (m, measurement
  /// frame).
  Eigen::Isometry3d PredictMeasurement(const Eigen::VectorXd& q,
                                       const Eigen::VectorXd* q_previous = nullptr) const;
};

NonlinearCalibrationResult CalibrateNonlinear(const kinematics::RobotModel& nominal,
                                              const std::vector<Measurement>& measurements,
                                              const NonlinearCalibrationOptions& options = {});

/// One measurement's whitened residual (file comment) and its Jacobians with respect to the
/// blocks geometry (P), X_meas_base (6: translation m, rotation vector rad), p_tool_marker
/// (3) and physics (4 n + 4), evaluated exactly as CalibrateNonlinear's cost does (for
/// gradient checks). q_previous: the command before (nullptr: approached from below).
/// numeric_geometry: the geometry block by central differences (what CalibrateNonlinear uses
/// when link bending is in play).
struct MeasurementResidual {
  Eigen::VectorXd r;
  Eigen::MatrixXd J_geometry, J_frame, J_marker, J_physics;
};
MeasurementResidual EvaluateMeasurementResidual(
    const kinematics::RobotModel& nominal, ParameterSet set, const Measurement& m,
    const Eigen::VectorXd* q_previous, const Eigen::VectorXd& geometry,
    const Eigen::Matrix<double, 6, 1>& frame, const Eigen::Vector3d& marker,
    const Eigen::VectorXd& physics, const Eigen::Vector3d& gravity_base, bool numeric_geometry);

/// The identifiability analysis a calibration with these options would run (at the initial
/// point, on the identification Jacobian: rotation rows at zero rotation error, so it does not
/// depend on the measured values), without solving. Indices of the nonlinear report refer to
/// the concatenated vector [geometry (P), X_meas_base (6: x y z rx ry rz), p_tool_marker (3),
/// compliance (n)]; those of the linearized report to the geometric vector.
IdentifiabilityReport AnalyzeCalibrationIdentifiability(
    const kinematics::RobotModel& nominal, const std::vector<Measurement>& measurements,
    const NonlinearCalibrationOptions& options);
IdentifiabilityReport AnalyzeCalibrationIdentifiability(
    const kinematics::RobotModel& nominal, const std::vector<Measurement>& measurements,
    const LinearCalibrationOptions& options);

/// Static gravity torque tau_i (N m, N for prismatic) that the bodies beyond joint i exert
/// about joint i at q, for gravity acceleration gravity_base (m/s^2, base frame). Size n.
Eigen::VectorXd GravityTorques(const kinematics::RobotModel& model,
                               const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Vector3d& gravity_base);

// ---- Export ------------------------------------------------------------------------------

/// URDF text of a calibrated model: its joint origins (and tool transform) carry the
/// calibrated geometry with encoder offsets folded in (kinematics::ExportUrdf), so that any
/// URDF consumer reproduces the calibrated FK (within 1e-9 m / rad); no <calibration> tags.
/// Compliance and the measurement frame are not part of it.
std::string ExportCalibratedUrdf(const kinematics::RobotModel& calibrated);
/// Same with an XML comment after the declaration, e.g. what the URDF cannot carry
/// (UncarriedTerms); an empty comment adds nothing.
std::string ExportCalibratedUrdf(const kinematics::RobotModel& calibrated,
                                 const std::string& comment);
/// What a URDF of the estimate leaves out: its non-zero physical terms (names and values) and
/// that the tracker frame and marker are folded in. Empty for a rigid estimate.
std::string UncarriedTerms(const NonlinearCalibrationResult& estimate);
/// Writes ExportCalibratedUrdf to `path`; throws std::runtime_error if it cannot be written.
void WriteCalibratedUrdf(const kinematics::RobotModel& calibrated, const std::string& path);

}  // namespace twincal::calib
