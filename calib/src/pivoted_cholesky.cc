// SPDX-License-Identifier: MIT
#include "twincal/calib/pivoted_cholesky.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "twincal/calib/dense_cholesky.h"

namespace twincal::calib {
namespace {

// Steps per panel, and candidate rows per panel: the rows with the largest residuals when the
// panel starts, for which L_old L_old(c, :)^T is formed by one matrix product (N x k0 x c,
// compute-bound, OpenBLAS dgemm) instead of one matrix-vector product (memory-bound: all of
// L_old read) per step. A pivot outside the candidates (about 1 in 10 on the 6477-row log of
// docs/performance.md) falls back to the matrix-vector product.
constexpr Eigen::Index kPanel = 64;
constexpr Eigen::Index kCandidates = 2 * kPanel;

// The `count` rows with the largest residual (chosen rows excluded by their -1), ties by index.
std::vector<Eigen::Index> TopRows(const Eigen::VectorXd& residual, Eigen::Index count) {
  std::vector<Eigen::Index> idx(static_cast<size_t>(residual.size()));
  std::iota(idx.begin(), idx.end(), Eigen::Index{0});
  const auto before = [&](Eigen::Index a, Eigen::Index b) {
    return residual(a) > residual(b) || (residual(a) == residual(b) && a < b);
  };
  const Eigen::Index c = std::min<Eigen::Index>(count, residual.size());
  std::partial_sort(idx.begin(), idx.begin() + c, idx.end(), before);
  idx.resize(static_cast<size_t>(c));
  return idx;
}

}  // namespace

std::vector<int> PivotedCholeskyRows(const Kernel& kernel,
                                     const Eigen::Ref<const Eigen::MatrixXd>& X, int count) {
  if (X.rows() != kernel.input_dim()) {
    throw std::invalid_argument("PivotedCholeskyRows: expected X " +
                                std::to_string(kernel.input_dim()) + " x N, got " +
                                std::to_string(X.rows()) + " x " + std::to_string(X.cols()));
  }
  const Eigen::Index n = X.cols();
  const Eigen::Index m = std::min<Eigen::Index>(n, std::max(0, count));
  std::vector<int> rows;
  if (m == 0) return rows;
  rows.reserve(static_cast<size_t>(m));
  Eigen::VectorXd residual(n);  // K_ii - Q_ii; chosen rows are set to -1 (never picked again)
  for (Eigen::Index i = 0; i < n; ++i) residual(i) = kernel.Eval(X.col(i), X.col(i));
  const double stop = kPivotedCholeskyTolerance * residual.maxCoeff();
  Eigen::MatrixXd L(n, m);  // columns 0 .. k-1 filled after k steps
  Eigen::MatrixXd G;        // L_old L_old(candidates, :)^T, N x c
  Eigen::VectorXd column(n);
  std::vector<Eigen::Index> slot(static_cast<size_t>(n), -1);  // row -> column of G, or -1
  for (Eigen::Index k0 = 0; k0 < m; k0 += kPanel) {
    const Eigen::Index k1 = std::min(m, k0 + kPanel);
    std::vector<Eigen::Index> candidates;
    if (k0 > 0) {
      candidates = TopRows(residual, kCandidates);
      Eigen::MatrixXd Lc(static_cast<Eigen::Index>(candidates.size()), k0);
      for (size_t j = 0; j < candidates.size(); ++j) {
        Lc.row(static_cast<Eigen::Index>(j)) = L.row(candidates[j]).head(k0);
        slot[static_cast<size_t>(candidates[j])] = static_cast<Eigen::Index>(j);
      }
      G.setZero(n, Lc.rows());
      AddScaledProductInPlace(L.leftCols(k0), Lc, 1.0, G);
    }
    for (Eigen::Index k = k0; k < k1; ++k) {
      Eigen::Index p = 0;
      const double r_p = residual.maxCoeff(&p);  // the first maximum: the lowest index
      if (!(r_p > stop)) return rows;
      kernel.CrossInto(X, X.col(p), column);
      if (k0 > 0) {
        const Eigen::Index s = slot[static_cast<size_t>(p)];
        if (s >= 0) {
          column -= G.col(s);
        } else {
          AddScaledProductInPlace(L.leftCols(k0), L.row(p).head(k0), -1.0, column);
        }
      }
      if (k > k0) {
        AddScaledProductInPlace(L.middleCols(k0, k - k0), L.row(p).segment(k0, k - k0), -1.0,
                                column);
      }
      column /= std::sqrt(r_p);
      residual -= column.cwiseAbs2();
      residual(p) = -1.0;
      L.col(k) = column;
      rows.push_back(static_cast<int>(p));
    }
    for (Eigen::Index c : candidates) slot[static_cast<size_t>(c)] = -1;
  }
  return rows;
}

}  // namespace twincal::calib
