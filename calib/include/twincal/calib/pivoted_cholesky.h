// SPDX-License-Identifier: MIT
// Greedy inducing-row selection by pivoted (partial) Cholesky of the kernel matrix K = K(X, X)
// (no noise term) of N inputs X (d x N, one joint configuration q per column, rad or m).
//
// After k steps with chosen rows S = {p_1 .. p_k}, L (N x k) holds the partial factor with
// L L^T = Q = K_nS K_SS^-1 K_Sn (the Nystrom / DTC approximation of K on S), and the residual
// diagonal is r_i = K_ii - Q_ii (output units^2, as the kernel's sf^2). Step k + 1 picks the
// row with the largest r_i (the lowest index among equal ones: deterministic), then
//   l = (K(X, x_p) - L L_p^T) / sqrt(r_p),   r <- r - l .* l
// (Fine, Scheinberg 2001; Harbrecht, Peters, Schneider 2012). The greedy step maximises the
// trace reduction of K - Q; the chosen rows are those a dense pivoted Cholesky (LAPACK's
// dpstrf rule: largest remaining diagonal) of K would pivot on.
// Cost: O(N m^2) time (the products with L in panels of 64 steps, one dgemm each; see
// pivoted_cholesky.cc), N (m + 130) doubles of memory; K itself (N x N) is never formed.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "twincal/calib/kernel.h"

namespace twincal::calib {

/// Residual K_ii - Q_ii, relative to max_i K_ii, at or below which PivotedCholeskyRows stops:
/// every remaining row is then represented by the chosen ones to about sqrt(eps).
inline constexpr double kPivotedCholeskyTolerance = 1e-12;

/// Up to `count` rows of X (d x N, d = kernel.input_dim()), in the order the pivoted Cholesky
/// of K(X, X) picks them (see above). Fewer than min(count, N) when the largest residual
/// falls to kPivotedCholeskyTolerance relative to max K_ii first (then the rest add nothing
/// but rounding and an ill-conditioned K_mm). count <= 0 or N = 0: no rows. The result
/// depends only on X and the kernel's hyperparameters (single-threaded, fixed order).
std::vector<int> PivotedCholeskyRows(const Kernel& kernel,
                                     const Eigen::Ref<const Eigen::MatrixXd>& X, int count);

}  // namespace twincal::calib
