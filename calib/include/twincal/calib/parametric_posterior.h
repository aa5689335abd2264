// SPDX-License-Identifier: MIT
// The parametric part's share of a hybrid model's predictive uncertainty, for selection: with
// the MAP parameters theta (geometry, X_meas_base, p_tool_marker, physical terms; size K) and
// their posterior covariance Sigma (ParametricEstimate::covariance), the predicted
// measurement at a candidate q has covariance
//     C(q) = J(q) Sigma J(q)^T,   J(q) = d prediction / d theta   (3 or 6 rows)
// (a GP with explicit basis functions, Rasmussen and Williams section 2.7, linearised at the
// MAP). The strategies add its diagonal to the GP's variance (strategy.h).
//
// Backlash: at a pose whose gravity torque is within its uncertainty of zero, which side of
// the free play the arm takes is uncertain, and a wrong side costs the whole play (1 mrad on
// the WAM: up to 1 mm at the tool). The MAP prediction's side tanh(tau / 0.01 N m) is flat a
// few hundredths of a N m from a switch, so its J says nothing about that. J here is the
// Jacobian of the mean prediction over the torque's spread that the payload's covariance
// leaves (sd_i = sqrt(A_tau,i Sigma_pi A_tau,i^T)): side E[sign tau] = 2 Phi(tau / sd) - 1,
// whose derivative 2 phi(tau / sd) / sd (PredictionJacobians with expected_side) gives the
// payload a large share of C(q) at poses near a switch, and a measurement there a large pull
// on the payload (physical_model.h).
//
// Between identifications a new measurement at q with noise R = diag(sigma^2) conditions Sigma
// as one Gauss-Newton step on that measurement would (a Kalman update):
//     Sigma <- Sigma - Sigma J^T (J Sigma J^T + R)^-1 J Sigma,
// so that poses picked one after the other between two refreshes do not all go where the
// previous one already went.
//
// Integrated reduction (ivr's parametric part; I-optimality): measuring candidate x with
// predictive covariance S_x = J_x Sigma J_x^T + D_x (D_x: the rest of its variance, the GP's
// and the noise, diagonal) lowers the weighted variance summed over a reference set
// {r_1..r_R} by
//     (1/R) sum_r tr(W J_r Sigma J_x^T S_x^-1 J_x Sigma J_r^T) = (1/R) tr(S_x^-1 J_x G J_x^T),
//     G = Sigma A Sigma,  A = sum_r J_r^T W J_r,
// W = diag(weights) per output (1 / s_o^2: ivr's normalised units). A is kept while J is.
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

  /// The integrated reduction above for every candidate (size M; zeros when empty()).
  /// \param[in] reference n x R configurations (rad), R >= 1.
  /// \param[in] weights size rows, >= 0 (output units^-2).
  /// \param[in] other_variance M x rows, D_x's diagonal (output units^2, > 0).
  Eigen::VectorXd IntegratedReduction(const Eigen::MatrixXd& reference,
                                      const Eigen::VectorXd& weights,
                                      const Eigen::MatrixXd& other_variance) const;

 private:
  void RefreshVariance(Eigen::Index first);

  ParametricEstimate estimate_;  // for J of new candidates and of observations
  Eigen::VectorXd values_at_J_;  // estimate.all_values when J was evaluated
  Eigen::MatrixXd sigma_;        // K x K
  Eigen::MatrixXd J_position_;   // 3 M x K: candidate j's position rows at 3 j
  Eigen::MatrixXd J_rotation_;   // 3 M x K (rows 6), else empty
  Eigen::MatrixXd variance_;     // M x rows
  int rows_ = 3;
  // A = sum_r J_r^T W J_r for the reference and weights it was built for, at values_at_J_.
  mutable Eigen::MatrixXd reference_A_, reference_q_;
  mutable Eigen::VectorXd reference_weights_, reference_values_;
};

}  // namespace twincal::calib
