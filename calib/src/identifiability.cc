// SPDX-License-Identifier: MIT
#include "twincal/calib/identifiability.h"

#include <Eigen/QR>
#include <Eigen/SPQRSupport>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace twincal::calib {

bool IdentifiabilityOptions::IsValid(std::string* error) const {
  if (rank_tolerance > 0 && rank_tolerance < 1 && sparse_threshold >= 0) return true;
  if (error) {
    std::ostringstream os;
    os << "IdentifiabilityOptions: expected 0 < rank_tolerance < 1 and sparse_threshold >= 0, "
          "got rank_tolerance = "
       << rank_tolerance << ", sparse_threshold = " << sparse_threshold;
    *error = os.str();
  }
  return false;
}

namespace {

void CheckInputs(Eigen::Index cols, const std::vector<std::string>& names,
                 const IdentifiabilityOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
  if (!names.empty() && static_cast<Eigen::Index>(names.size()) != cols) {
    std::ostringstream os;
    os << "AnalyzeIdentifiability: " << names.size() << " names for " << cols << " columns";
    throw std::invalid_argument(os.str());
  }
}

// Fills the identifiable/unidentifiable lists from the pivot order and rank, then the
// singular values and indices from the singular values of the identifiable columns.
void Finish(const std::vector<int>& pivot_order, int rank, const Eigen::VectorXd& s_in,
            const std::vector<std::string>& names, IdentifiabilityReport* report) {
  report->rank = rank;
  report->identifiable.assign(pivot_order.begin(), pivot_order.begin() + rank);
  report->unidentifiable.assign(pivot_order.begin() + rank, pivot_order.end());
  std::sort(report->identifiable.begin(), report->identifiable.end());
  std::sort(report->unidentifiable.begin(), report->unidentifiable.end());
  for (const int c : report->unidentifiable) {
    report->unidentifiable_names.push_back(names.empty() ? "#" + std::to_string(c) : names[c]);
  }
  Eigen::VectorXd s = s_in;
  std::sort(s.data(), s.data() + s.size(), std::greater<double>());
  report->singular_values = s;
  const double inf = std::numeric_limits<double>::infinity();
  if (s.size() == 0 || s[s.size() - 1] <= 0) {
    report->condition_number = inf;
    return;
  }
  const double m = static_cast<double>(s.size());
  const double s1 = s[0], sm = s[s.size() - 1];
  report->condition_number = s1 / sm;
  report->O1 = std::exp(s.array().log().sum() / m) /
               std::sqrt(static_cast<double>(std::max(1, report->num_measurements)));
  report->O2 = sm / s1;
  report->O3 = sm;
  report->O4 = sm * sm / s1;
  report->O5 = 1.0 / s.cwiseInverse().sum();
}

Eigen::VectorXd ColumnScales(const Eigen::MatrixXd& J) {
  Eigen::VectorXd scale(J.cols());
  for (Eigen::Index c = 0; c < J.cols(); ++c) {
    const double norm = J.col(c).norm();
    scale[c] = norm > 0 ? 1.0 / norm : 0.0;
  }
  return scale;
}

}  // namespace

IdentifiabilityReport AnalyzeIdentifiability(const Eigen::MatrixXd& J, int num_measurements,
                                             const std::vector<std::string>& names,
                                             const IdentifiabilityOptions& options) {
  CheckInputs(J.cols(), names, options);
  if (static_cast<double>(J.rows()) * static_cast<double>(J.cols()) > options.sparse_threshold) {
    return AnalyzeIdentifiability(Eigen::SparseMatrix<double>(J.sparseView()), num_measurements,
                                  names, options);
  }
  IdentifiabilityReport report;
  report.num_parameters = static_cast<int>(J.cols());
  report.num_measurements = num_measurements;
  const Eigen::VectorXd scale = ColumnScales(J);
  const Eigen::MatrixXd J_scaled = J * scale.asDiagonal();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(J_scaled.rows(), J_scaled.cols());
  qr.setThreshold(options.rank_tolerance);
  qr.compute(J_scaled);
  int rank = static_cast<int>(qr.rank());
  // A zero column (parameter with no effect at all) has scale 0 and must never count.
  std::vector<int> order;
  for (Eigen::Index k = 0; k < J.cols(); ++k) order.push_back(qr.colsPermutation().indices()[k]);
  Eigen::MatrixXd J_identifiable(J.rows(), rank);
  for (int k = 0; k < rank; ++k) J_identifiable.col(k) = J.col(order[k]);
  const Eigen::VectorXd s =
      rank > 0 ? Eigen::VectorXd(Eigen::BDCSVD<Eigen::MatrixXd>(J_identifiable).singularValues())
               : Eigen::VectorXd();
  Finish(order, rank, s, names, &report);
  return report;
}

IdentifiabilityReport AnalyzeIdentifiability(const Eigen::SparseMatrix<double>& J_in,
                                             int num_measurements,
                                             const std::vector<std::string>& names,
                                             const IdentifiabilityOptions& options) {
  CheckInputs(J_in.cols(), names, options);
  using SpqrMatrix = Eigen::SPQR<Eigen::SparseMatrix<double>>::MatrixType;
  IdentifiabilityReport report;
  report.num_parameters = static_cast<int>(J_in.cols());
  report.num_measurements = num_measurements;
  report.used_sparse_qr = true;
  SpqrMatrix J = J_in.cast<double>();
  Eigen::VectorXd scale(J.cols());
  for (Eigen::Index c = 0; c < J.cols(); ++c) {
    const double norm = J.col(c).norm();
    scale[c] = norm > 0 ? 1.0 / norm : 0.0;
  }
  SpqrMatrix J_scaled = J * scale.asDiagonal();
  J_scaled.makeCompressed();
  // SPQR treats columns whose remaining norm is below the threshold as dependent and moves
  // them to the end of its column permutation. Columns have unit norm, so this is relative.
  Eigen::SPQR<Eigen::SparseMatrix<double>> spqr;
  spqr.setPivotThreshold(options.rank_tolerance);
  spqr.compute(J_scaled);
  if (spqr.info() != Eigen::Success) {
    throw std::runtime_error("AnalyzeIdentifiability: SuiteSparseQR failed");
  }
  const int rank = static_cast<int>(spqr.rank());
  std::vector<int> order;
  const auto perm = spqr.colsPermutation();
  for (Eigen::Index k = 0; k < J.cols(); ++k) order.push_back(static_cast<int>(perm.indices()[k]));
  // Singular values of the identifiable columns: those of R from a second (full-rank) QR.
  SpqrMatrix J_identifiable(J.rows(), rank);
  {
    std::vector<Eigen::Triplet<double, SpqrMatrix::StorageIndex>> triplets;
    for (int k = 0; k < rank; ++k) {
      for (SpqrMatrix::InnerIterator it(J, order[k]); it; ++it) {
        triplets.emplace_back(it.row(), k, it.value());
      }
    }
    J_identifiable.setFromTriplets(triplets.begin(), triplets.end());
    J_identifiable.makeCompressed();
  }
  Eigen::VectorXd s;
  if (rank > 0) {
    Eigen::SPQR<Eigen::SparseMatrix<double>> spqr_id;
    spqr_id.setPivotThreshold(0.0);
    spqr_id.compute(J_identifiable);
    const Eigen::MatrixXd R = Eigen::MatrixXd(spqr_id.matrixR()).topRows(rank);
    s = Eigen::JacobiSVD<Eigen::MatrixXd>(R).singularValues();
  }
  Finish(order, rank, s, names, &report);
  return report;
}

std::string IdentifiabilityReport::Report() const {
  std::ostringstream os;
  os << "identifiability: rank " << rank << " of " << num_parameters << " parameters, "
     << num_measurements << " measurements";
  if (used_sparse_qr) os << " (SuiteSparseQR)";
  os << "\n  condition number " << condition_number << "\n  O1 " << O1 << "  O2 " << O2 << "  O3 "
     << O3 << "  O4 " << O4 << "  O5 " << O5;
  if (!unidentifiable_names.empty()) {
    os << "\n  unidentifiable (held fixed):";
    for (const auto& n : unidentifiable_names) os << " " << n;
  }
  return os.str();
}

}  // namespace twincal::calib
