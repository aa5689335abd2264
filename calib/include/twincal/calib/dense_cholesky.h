// SPDX-License-Identifier: MIT
// Dense symmetric positive-definite factorisation and inverse through LAPACK (OpenBLAS):
// the O(N^3) steps of the marginal likelihood and its gradient, and the level-3 products the
// inducing-point GP and its row selection need.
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
/// becomes that of A^-1 = L^-T L^-1: L^-1 by recursive halving into dtrmm calls (level 3;
/// OpenBLAS's dtrtri is level 2 on blocks of ~150), then LAPACK dlauum, as dpotri does.
/// Returns false on a zero pivot.
bool InverseFromCholeskyInPlace(Eigen::MatrixXd& L);

/// In place: B (K x N) becomes B L^-T for L (N x N) lower triangular with a nonzero diagonal
/// (LAPACK dtrsm, right side, transposed): the rows of the result are L^-1 applied to the
/// rows of B. L may be a block of a larger matrix (its outer stride is honoured). Throws
/// std::invalid_argument when the sizes do not match.
void SolveTransposedLowerFromRightInPlace(const Eigen::Ref<const Eigen::MatrixXd>& L,
                                          Eigen::Ref<Eigen::MatrixXd> B);

/// In place: B (N x K) becomes L^-1 B, or L^-T B with `transposed`, for L (N x N) lower
/// triangular with a nonzero diagonal (LAPACK dtrsm, left side): one blocked solve for all
/// K right-hand sides. L and B may be blocks of larger matrices (outer strides honoured).
/// Throws std::invalid_argument when the sizes do not match.
void SolveLowerFromLeftInPlace(const Eigen::Ref<const Eigen::MatrixXd>& L,
                               Eigen::Ref<Eigen::MatrixXd> B, bool transposed = false);

/// In place: the lower triangle of C (K x K) becomes that of C + alpha B B^T for B (K x N)
/// (BLAS dsyrk: K^2 N flops, half a GEMM's). B may be a block of a larger matrix. Throws
/// std::invalid_argument when the sizes do not match.
void AddScaledGramLowerInPlace(const Eigen::Ref<const Eigen::MatrixXd>& B, double alpha,
                               Eigen::Ref<Eigen::MatrixXd> C);

/// In place: C (M x N) becomes C + alpha A B^T for A (M x K) and B (N x K) (BLAS dgemm).
/// Blocks of larger matrices are fine; a row of a column-major matrix as B is copied first
/// (Ref's temporary). Throws std::invalid_argument when the sizes do not match.
void AddScaledProductInPlace(const Eigen::Ref<const Eigen::MatrixXd>& A,
                             const Eigen::Ref<const Eigen::MatrixXd>& B, double alpha,
                             Eigen::Ref<Eigen::MatrixXd> C);

}  // namespace twincal::calib
