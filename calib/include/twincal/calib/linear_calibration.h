// SPDX-License-Identifier: MIT
// The paper's linearized calibration (Lin-QP, iterated as Kalibrot does): each iteration
// linearizes the whitened residuals (measurement_residual.h) at the current geometric
// parameters p (r + J dp, J from the kinematics module), solves for the step dp of the
// estimated entries, and sets p += dp. The measurement frame and the marker are known.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "twincal/calib/calibration_summary.h"
#include "twincal/calib/geometric_parameters.h"
#include "twincal/calib/identifiability.h"
#include "twincal/calib/measurement.h"
#include "twincal/calib/parameter_bounds.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// Options of the iterated linearized calibration. It stops when ||dp||_inf <=
/// step_tolerance, or when the cost stops decreasing by more than function_tolerance * cost
/// (a step that raises the cost is undone), or after max_iterations.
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

/// The linearization every iteration solves: the stacked whitened residual r (3 or 6 rows per
/// measurement, in order) of `model` at its current parameters and, when J is not null, its
/// Jacobian dr/dp over all P geometric parameters of `set` (rows x P). `identification`:
/// rotation rows at zero rotation error (EvaluatePoseResidual).
void LinearizeMeasurements(const kinematics::RobotModel& model, ParameterSet set,
                           const std::vector<Measurement>& measurements,
                           const Eigen::Isometry3d& X_meas_base,
                           const Eigen::Vector3d& p_tool_marker, Eigen::VectorXd* r,
                           Eigen::MatrixXd* J, bool identification = false);

/// The identifiability analysis CalibrateLinearized would run (at the nominal, on the
/// identification Jacobian), without solving; indices refer to the geometric vector.
IdentifiabilityReport AnalyzeCalibrationIdentifiability(
    const kinematics::RobotModel& nominal, const std::vector<Measurement>& measurements,
    const LinearCalibrationOptions& options);

}  // namespace twincal::calib
