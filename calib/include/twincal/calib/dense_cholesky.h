// SPDX-License-Identifier: MIT
// Dense symmetric positive-definite factorisation and inverse through LAPACK (OpenBLAS):
// the O(N^3) steps of the marginal likelihood and its gradient.
//
// OpenBLAS picks AVX2 / AVX-512 kernels at run time, so these run several times faster than
// Eigen's portable (SSE2) build of the same algorithms without compiling twincal for one
// processor. twincal parallelises over GP outputs itself, so the first call sets OpenBLAS to
// one thread per call for the whole process (it would otherwise start its own threads inside
// each of ours and oversubscribe the cores).
//
// Only the lower triangle is read or written; the strict upper triangle is left as it was.
// Both functions throw std::invalid_argument for a non-square matrix.
#pragma once

#include <Eigen/Core>

namespace twincal::calib {

/// In place: the lower triangle of A (N x N, symmetric positive definite) becomes its
/// Cholesky factor L, A = L L^T (LAPACK dpotrf). Returns false if A is not positive definite
/// to working precision (A is then partly overwritten).
bool CholeskyLowerInPlace(Eigen::MatrixXd& A);

/// In place: given L from CholeskyLowerInPlace in the lower triangle, the lower triangle
/// becomes that of A^-1 = L^-T L^-1 (LAPACK dpotri). Returns false on a zero pivot.
bool InverseFromCholeskyInPlace(Eigen::MatrixXd& L);

}  // namespace twincal::calib
