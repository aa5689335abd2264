// SPDX-License-Identifier: MIT
#include "twincal/calib/dense_cholesky.h"

#include <cstddef>
#include <mutex>
#include <stdexcept>
#include <string>

extern "C" {
// LAPACK (Fortran calling convention; OpenBLAS implements both in C, the trailing hidden
// string length is passed for LAPACK builds compiled from Fortran).
void dpotrf_(const char* uplo, const int* n, double* a, const int* lda, int* info, std::size_t);
void dtrtri_(const char* uplo, const char* diag, const int* n, double* a, const int* lda, int* info,
             std::size_t, std::size_t);
void dlauum_(const char* uplo, const int* n, double* a, const int* lda, int* info, std::size_t);
void dtrmm_(const char* side, const char* uplo, const char* transa, const char* diag, const int* m,
            const int* n, const double* alpha, const double* a, const int* lda, double* b,
            const int* ldb, std::size_t, std::size_t, std::size_t, std::size_t);
void dtrsm_(const char* side, const char* uplo, const char* transa, const char* diag, const int* m,
            const int* n, const double* alpha, const double* a, const int* lda, double* b,
            const int* ldb, std::size_t, std::size_t, std::size_t, std::size_t);
void dsyrk_(const char* uplo, const char* trans, const int* n, const int* k, const double* alpha,
            const double* a, const int* lda, const double* beta, double* c, const int* ldc,
            std::size_t, std::size_t);
void dgemm_(const char* transa, const char* transb, const int* m, const int* n, const int* k,
            const double* alpha, const double* a, const int* lda, const double* b, const int* ldb,
            const double* beta, double* c, const int* ldc, std::size_t, std::size_t);
void openblas_set_num_threads(int num_threads);
}

namespace twincal::calib {
namespace {

void CheckSquare(const Eigen::MatrixXd& A, const char* what) {
  if (A.rows() != A.cols()) {
    throw std::invalid_argument(std::string(what) + ": expected a square matrix, got " +
                                std::to_string(A.rows()) + " x " + std::to_string(A.cols()));
  }
}

void SingleThreadedBlas() {
  static std::once_flag once;
  std::call_once(once, [] { openblas_set_num_threads(1); });
}

using PotxRoutine = void (*)(const char*, const int*, double*, const int*, int*, std::size_t);

// Runs dpotrf on the lower triangle of A; true when LAPACK's info is 0.
bool LowerInPlace(PotxRoutine routine, Eigen::MatrixXd& A, const char* what) {
  CheckSquare(A, what);
  SingleThreadedBlas();
  const int n = static_cast<int>(A.rows());
  if (n == 0) return true;
  const int lda = static_cast<int>(A.outerStride());
  int info = 0;
  routine("L", &n, A.data(), &lda, &info, 1);
  return info == 0;
}

// Diagonal blocks at most this size are inverted by LAPACK's dtrtri directly.
constexpr int kInverseLeaf = 32;

// In place: the lower triangle of the n x n block at a (leading dimension lda) becomes its
// inverse. Recursive halving, L = [L11 0; L21 L22] with L^-1 = [X11 0; -X22 L21 X11  X22],
// X11 = L11^-1, X22 = L22^-1: both halves first, then two dtrmm for the off-diagonal block.
// With OpenBLAS 0.3.21 at N = 600 this takes a third of the time of its dtrtri (which
// inverts blocks of ~150 with level-2 dtrmv and calls its slower dtrsm). Returns false on a
// zero pivot.
bool InvertLowerRecursive(double* a, int n, int lda) {
  if (n <= kInverseLeaf) {
    int info = 0;
    dtrtri_("L", "N", &n, a, &lda, &info, 1, 1);
    return info == 0;
  }
  const int n1 = n / 2, n2 = n - n1;
  double* a11 = a;
  double* a21 = a + n1;
  double* a22 = a + n1 + static_cast<std::ptrdiff_t>(n1) * lda;
  if (!InvertLowerRecursive(a11, n1, lda) || !InvertLowerRecursive(a22, n2, lda)) return false;
  const double one = 1.0, minus_one = -1.0;
  dtrmm_("R", "L", "N", "N", &n2, &n1, &one, a11, &lda, a21, &lda, 1, 1, 1, 1);
  dtrmm_("L", "L", "N", "N", &n2, &n1, &minus_one, a22, &lda, a21, &lda, 1, 1, 1, 1);
  return true;
}

}  // namespace

bool CholeskyLowerInPlace(Eigen::MatrixXd& A) {
  return LowerInPlace(dpotrf_, A, "CholeskyLowerInPlace");
}

bool InverseFromCholeskyInPlace(Eigen::MatrixXd& L) {
  CheckSquare(L, "InverseFromCholeskyInPlace");
  SingleThreadedBlas();
  const int n = static_cast<int>(L.rows());
  if (n == 0) return true;
  if ((L.diagonal().array() == 0.0).any()) return false;
  const int lda = static_cast<int>(L.outerStride());
  if (!InvertLowerRecursive(L.data(), n, lda)) return false;
  int info = 0;
  dlauum_("L", &n, L.data(), &lda, &info, 1);  // lower triangle of L^-T L^-1
  return info == 0;
}

void SolveTransposedLowerFromRightInPlace(const Eigen::Ref<const Eigen::MatrixXd>& L,
                                          Eigen::Ref<Eigen::MatrixXd> B) {
  if (L.rows() != L.cols() || B.cols() != L.rows()) {
    throw std::invalid_argument(
        "SolveTransposedLowerFromRightInPlace: expected L N x N and B K x N, got L " +
        std::to_string(L.rows()) + " x " + std::to_string(L.cols()) + " and B " +
        std::to_string(B.rows()) + " x " + std::to_string(B.cols()));
  }
  SingleThreadedBlas();
  const int n = static_cast<int>(L.rows());
  const int k = static_cast<int>(B.rows());
  if (n == 0 || k == 0) return;
  const int lda = static_cast<int>(L.outerStride());
  const int ldb = static_cast<int>(B.outerStride());
  const double one = 1.0;
  dtrsm_("R", "L", "T", "N", &k, &n, &one, L.data(), &lda, B.data(), &ldb, 1, 1, 1, 1);
}

void SolveLowerFromLeftInPlace(const Eigen::Ref<const Eigen::MatrixXd>& L,
                               Eigen::Ref<Eigen::MatrixXd> B, bool transposed) {
  if (L.rows() != L.cols() || B.rows() != L.rows()) {
    throw std::invalid_argument(
        "SolveLowerFromLeftInPlace: expected L N x N and B N x K, got L " +
        std::to_string(L.rows()) + " x " + std::to_string(L.cols()) + " and B " +
        std::to_string(B.rows()) + " x " + std::to_string(B.cols()));
  }
  SingleThreadedBlas();
  const int n = static_cast<int>(L.rows());
  const int k = static_cast<int>(B.cols());
  if (n == 0 || k == 0) return;
  const int lda = static_cast<int>(L.outerStride());
  const int ldb = static_cast<int>(B.outerStride());
  const double one = 1.0;
  dtrsm_("L", "L", transposed ? "T" : "N", "N", &n, &k, &one, L.data(), &lda, B.data(), &ldb, 1,
         1, 1, 1);
}

void AddScaledGramLowerInPlace(const Eigen::Ref<const Eigen::MatrixXd>& B, double alpha,
                               Eigen::Ref<Eigen::MatrixXd> C) {
  if (C.rows() != C.cols() || B.rows() != C.rows()) {
    throw std::invalid_argument("AddScaledGramLowerInPlace: expected B K x N and C K x K, got B " +
                                std::to_string(B.rows()) + " x " + std::to_string(B.cols()) +
                                " and C " + std::to_string(C.rows()) + " x " +
                                std::to_string(C.cols()));
  }
  SingleThreadedBlas();
  const int k = static_cast<int>(B.rows());
  const int n = static_cast<int>(B.cols());
  if (k == 0 || n == 0) return;
  const int lda = static_cast<int>(B.outerStride());
  const int ldc = static_cast<int>(C.outerStride());
  const double one = 1.0;
  dsyrk_("L", "N", &k, &n, &alpha, B.data(), &lda, &one, C.data(), &ldc, 1, 1);
}

void AddScaledProductInPlace(const Eigen::Ref<const Eigen::MatrixXd>& A,
                             const Eigen::Ref<const Eigen::MatrixXd>& B, double alpha,
                             Eigen::Ref<Eigen::MatrixXd> C) {
  if (A.cols() != B.cols() || C.rows() != A.rows() || C.cols() != B.rows()) {
    throw std::invalid_argument("AddScaledProductInPlace: expected A M x K, B N x K and C M x N, "
                                "got A " + std::to_string(A.rows()) + " x " +
                                std::to_string(A.cols()) + ", B " + std::to_string(B.rows()) +
                                " x " + std::to_string(B.cols()) + " and C " +
                                std::to_string(C.rows()) + " x " + std::to_string(C.cols()));
  }
  SingleThreadedBlas();
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(B.rows());
  const int k = static_cast<int>(A.cols());
  if (m == 0 || n == 0 || k == 0) return;
  const int lda = static_cast<int>(A.outerStride()), ldb = static_cast<int>(B.outerStride());
  const int ldc = static_cast<int>(C.outerStride());
  const double one = 1.0;
  dgemm_("N", "T", &m, &n, &k, &alpha, A.data(), &lda, B.data(), &ldb, &one, C.data(), &ldc, 1,
         1);
}

}  // namespace twincal::calib
