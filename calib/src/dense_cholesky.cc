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
void dpotri_(const char* uplo, const int* n, double* a, const int* lda, int* info, std::size_t);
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

}  // namespace

bool CholeskyLowerInPlace(Eigen::MatrixXd& A) {
  CheckSquare(A, "CholeskyLowerInPlace");
  SingleThreadedBlas();
  const int n = static_cast<int>(A.rows());
  if (n == 0) return true;
  const int lda = static_cast<int>(A.outerStride());
  int info = 0;
  dpotrf_("L", &n, A.data(), &lda, &info, 1);
  return info == 0;
}

bool InverseFromCholeskyInPlace(Eigen::MatrixXd& L) {
  CheckSquare(L, "InverseFromCholeskyInPlace");
  SingleThreadedBlas();
  const int n = static_cast<int>(L.rows());
  if (n == 0) return true;
  const int lda = static_cast<int>(L.outerStride());
  int info = 0;
  dpotri_("L", &n, L.data(), &lda, &info, 1);
  return info == 0;
}

}  // namespace twincal::calib
