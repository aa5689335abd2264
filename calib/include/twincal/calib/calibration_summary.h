// SPDX-License-Identifier: MIT
// What a parametric calibration did (termination, costs, RMS errors, identifiability), in the
// manner of ceres::Solver::Summary: numerical outcomes are results, not exceptions.
#pragma once

#include <string>
#include <vector>

#include "twincal/calib/identifiability.h"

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
  /// the linearized calibration, into [geometry, X_meas_base, p_tool_marker, physics] for
  /// the nonlinear one); the unidentifiable ones were held at their initial values.
  IdentifiabilityReport identifiability;
  std::vector<std::string> estimated_names;

  bool IsSolutionUsable() const { return termination_type != TerminationType::kFailure; }
  /// One paragraph: termination, iterations, costs, RMS errors, identifiability.
  std::string BriefReport() const;
};

}  // namespace twincal::calib
