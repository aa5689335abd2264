// SPDX-License-Identifier: MIT
// Identifiability of calibration parameters from a stacked identification Jacobian: numerical
// rank by rank-revealing QR, the unidentifiable parameters, and observability indices.
//
// The stacked Jacobian J (rows: every residual of every measurement, whitened; columns: the
// parameters considered) is analysed in two steps:
//  1. rank: columns are scaled to unit norm (so that m and rad columns compare), then a
//     column-pivoted QR (Eigen ColPivHouseholderQR, or SuiteSparseQR through Eigen's
//     SPQRSupport for large sparse problems) orders them; the columns whose pivots fall below
//     rank_tolerance times the largest are unidentifiable (a combination of earlier columns).
//  2. observability: the singular values s_1 >= ... >= s_m of the identifiable columns of the
//     unscaled J (m = their count, N = number of measurements), with the definitions of Sun
//     and Hollerbach as reported by Kalibrot:
//       O1 = (s_1 s_2 ... s_m)^(1/m) / sqrt(N),  O2 = s_m / s_1,  O3 = s_m,
//       O4 = s_m^2 / s_1,                        O5 = 1 / sum_i (1 / s_i),
//     and the condition number s_1 / s_m.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <string>
#include <vector>

namespace twincal::calib {

struct IdentifiabilityOptions {
  /// A scaled pivot below rank_tolerance * (largest pivot) counts as zero.
  double rank_tolerance = 1e-8;
  /// The dense overload switches to SuiteSparseQR when rows * cols exceeds this.
  double sparse_threshold = 4e6;

  bool IsValid(std::string* error) const;
};

struct IdentifiabilityReport {
  int num_parameters = 0;  ///< columns analysed
  int num_measurements = 0;
  int rank = 0;
  std::vector<int> identifiable;    ///< column indices, ascending
  std::vector<int> unidentifiable;  ///< column indices, ascending
  std::vector<std::string> unidentifiable_names;
  Eigen::VectorXd singular_values;  ///< of the identifiable columns, descending
  double condition_number = 0;      ///< s_1 / s_m (inf when rank 0)
  double O1 = 0, O2 = 0, O3 = 0, O4 = 0, O5 = 0;
  bool used_sparse_qr = false;

  /// Multi-line human-readable report.
  std::string Report() const;
};

/// \param[in] J stacked Jacobian, rows x cols (whitened residuals per parameter unit).
/// \param[in] num_measurements N in O1. \param[in] names cols names (or empty).
IdentifiabilityReport AnalyzeIdentifiability(const Eigen::MatrixXd& J, int num_measurements,
                                             const std::vector<std::string>& names = {},
                                             const IdentifiabilityOptions& options = {});

/// Same with SuiteSparseQR on a sparse J (always the sparse path).
IdentifiabilityReport AnalyzeIdentifiability(const Eigen::SparseMatrix<double>& J,
                                             int num_measurements,
                                             const std::vector<std::string>& names = {},
                                             const IdentifiabilityOptions& options = {});

}  // namespace twincal::calib
