// SPDX-License-Identifier: MIT
// Box-constrained linear least squares: min ||A x - b||^2 subject to lower <= x <= upper.
//
// A primal active-set method (the bounded-variable least squares idea of Stark and Parker):
// variables are either free or held at one of their bounds. Each iteration solves the
// unconstrained problem in the free variables (minimum-norm, complete orthogonal
// decomposition, so rank-deficient A is fine); if that point leaves the box the step is cut
// at the first bound met and that variable is held; otherwise the multipliers of the held
// variables (the gradient A^T (A x - b)) are checked and the one most pointing into the box
// is released. The cost decreases monotonically; the optimum satisfies the KKT conditions.
#pragma once

#include <Eigen/Core>

namespace twincal::calib {

struct BoundedLeastSquaresResult {
  Eigen::VectorXd x;       ///< size A.cols(), inside [lower, upper]
  int iterations = 0;      ///< active-set changes
  bool converged = false;  ///< KKT conditions met within tolerance
};

/// \param[in] A m x n, \param[in] b size m, \param[in] lower, upper size n with
/// lower <= upper (entries may be +-infinity). Throws std::invalid_argument on bad sizes or
/// lower > upper. \param[in] max_iterations 0: 10 (n + 1).
BoundedLeastSquaresResult SolveBoundedLeastSquares(const Eigen::MatrixXd& A,
                                                   const Eigen::VectorXd& b,
                                                   const Eigen::VectorXd& lower,
                                                   const Eigen::VectorXd& upper,
                                                   int max_iterations = 0);

}  // namespace twincal::calib
