// SPDX-License-Identifier: MIT
// The parametric part's share of a hybrid model's predictive uncertainty, for selection: with
// the MAP parameters theta (geometry, X_meas_base, p_tool_marker, physical terms; size K) and
// their posterior covariance Sigma (ParametricEstimate::covariance), the predicted
// measurement at a candidate q has covariance
//     C(q) = J(q) Sigma J(q)^T,   J(q) = d prediction / d theta   (3 or 6 rows)
// (a GP with explicit basis functions, Rasmussen and Williams section 2.7, linearised at the
// MAP). The strategies add its diagonal to the GP's variance (strategy.h).
//
// Between identifications a new measurement at q with noise R = diag(sigma^2) conditions Sigma
// as one Gauss-Newton step on that measurement would (a Kalman update):
//     Sigma <- Sigma - Sigma J^T (J Sigma J^T + R)^-1 J Sigma,
// so that poses picked one after the other between two refreshes do not all go where the
// previous one already went.
//
// Cost: Reset evaluates J at every candidate, O(M) prediction Jacobians (the estimate's
// model, a few chains each), unless no parameter moved by more than kJacobianReuse since J
// was evaluated (then only Sigma is replaced: J is a first-order quantity in theta); an observation
// is O(K^2) plus the variance refresh O(M K^2 rows); memory 8 rows M K bytes (M = 5000, K = 69,
// position: 8 MB). Units: variance in output units^2 (m^2 for positions, rad^2 for rotations); q in
// rad.
#pragma once

#include <Eigen/Core>

#include "twincal/calib/measurement.h"
#include "twincal/calib/parametric_refresh.h"

namespace twincal::calib {

/// Largest change of any parameter (m, rad, kg, rad/(N m): every unit of the estimate) since
/// the last evaluation of J under which Reset keeps J.
inline constexpr double kJacobianReuse = 1e-4;

class ParametricPosterior {
 public:
  /// Takes the estimate's covariance and evaluates J at every candidate (n x M). rows 3
  /// (position outputs) or 6 (position and rotation). An estimate without covariance (not
  /// identified yet) gives zero variance.
  void Reset(const ParametricEstimate& estimate, const Eigen::MatrixXd& candidates, int rows);
  /// Appends candidates (the pool grew).
  void AddCandidates(const Eigen::MatrixXd& candidates);
  /// Conditions Sigma on a measurement (file comment); m.q is approached from below.
  void Observe(const Measurement& m);
  /// M x rows: the diagonal of C at every candidate (output units^2).
  const Eigen::MatrixXd& variance() const { return variance_; }
  bool empty() const { return sigma_.size() == 0; }

 private:
  void RefreshVariance(Eigen::Index first);

  ParametricEstimate estimate_;  // for J of new candidates and of observations
  Eigen::VectorXd values_at_J_;  // estimate.all_values when J was evaluated
  Eigen::MatrixXd sigma_;        // K x K
  Eigen::MatrixXd J_position_;   // 3 M x K: candidate j's position rows at 3 j
  Eigen::MatrixXd J_rotation_;   // 3 M x K (rows 6), else empty
  Eigen::MatrixXd variance_;     // M x rows
  int rows_ = 3;
};

}  // namespace twincal::calib
