// SPDX-License-Identifier: MIT
#include "twincal/calib/bounded_least_squares.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace twincal::calib {

BoundedLeastSquaresResult SolveBoundedLeastSquares(const Eigen::MatrixXd& A,
                                                   const Eigen::VectorXd& b,
                                                   const Eigen::VectorXd& lower,
                                                   const Eigen::VectorXd& upper,
                                                   int max_iterations) {
  const Eigen::Index n = A.cols();
  if (b.size() != A.rows() || lower.size() != n || upper.size() != n) {
    std::ostringstream os;
    os << "SolveBoundedLeastSquares: A is " << A.rows() << " x " << n << ", b has " << b.size()
       << " entries, lower " << lower.size() << ", upper " << upper.size();
    throw std::invalid_argument(os.str());
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(lower[i] <= upper[i])) {
      std::ostringstream os;
      os << "SolveBoundedLeastSquares: lower[" << i << "] = " << lower[i] << " > upper[" << i
         << "] = " << upper[i];
      throw std::invalid_argument(os.str());
    }
  }
  if (max_iterations <= 0) max_iterations = static_cast<int>(10 * (n + 1));

  // state: 0 free, -1 held at lower, +1 held at upper.
  std::vector<int> state(n, 0);
  BoundedLeastSquaresResult result;
  result.x = Eigen::VectorXd::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (lower[i] >= 0) {
      result.x[i] = lower[i];
      state[i] = -1;
    } else if (upper[i] <= 0) {
      result.x[i] = upper[i];
      state[i] = 1;
    }
  }
  Eigen::VectorXd& x = result.x;
  const double gradient_tolerance =
      1e-12 * std::max(1.0, (A.transpose() * b).cwiseAbs().maxCoeff());

  for (int iter = 0; iter < max_iterations; ++iter) {
    result.iterations = iter;
    std::vector<Eigen::Index> free;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (state[i] == 0) free.push_back(i);
    }
    bool feasible = true;
    if (!free.empty()) {
      Eigen::MatrixXd A_free(A.rows(), static_cast<Eigen::Index>(free.size()));
      Eigen::VectorXd rhs = b;
      for (Eigen::Index i = 0, k = 0; i < n; ++i) {
        if (state[i] == 0) {
          A_free.col(k++) = A.col(i);
        } else {
          rhs -= A.col(i) * x[i];
        }
      }
      const Eigen::VectorXd z = A_free.completeOrthogonalDecomposition().solve(rhs);
      // Largest step t in (0, 1] from x toward z that stays in the box.
      double t = 1.0;
      Eigen::Index blocking = -1;
      for (size_t k = 0; k < free.size(); ++k) {
        const Eigen::Index i = free[k];
        const double dx = z[k] - x[i];
        double ti = 1.0;
        if (z[k] > upper[i]) {
          ti = (upper[i] - x[i]) / dx;
        } else if (z[k] < lower[i]) {
          ti = (lower[i] - x[i]) / dx;
        } else {
          continue;
        }
        feasible = false;
        if (ti < t || blocking < 0) {
          t = std::max(0.0, std::min(t, ti));
          blocking = i;
        }
      }
      for (size_t k = 0; k < free.size(); ++k) {
        const Eigen::Index i = free[k];
        x[i] = feasible ? z[k] : x[i] + t * (z[k] - x[i]);
        x[i] = std::clamp(x[i], lower[i], upper[i]);
      }
      if (!feasible) {
        // Hold the blocking variable, and any other that reached its bound.
        for (const Eigen::Index i : free) {
          if (i == blocking || x[i] <= lower[i] || x[i] >= upper[i]) {
            const bool at_upper =
                (i == blocking)
                    ? (z[std::find(free.begin(), free.end(), i) - free.begin()] > upper[i])
                    : x[i] >= upper[i];
            state[i] = at_upper ? 1 : -1;
            x[i] = at_upper ? upper[i] : lower[i];
          }
        }
        continue;
      }
    }
    // Free problem solved and feasible: check the multipliers of the held variables.
    const Eigen::VectorXd g = A.transpose() * (A * x - b);
    Eigen::Index release = -1;
    double worst = gradient_tolerance;
    for (Eigen::Index i = 0; i < n; ++i) {
      // Held at lower: moving up helps iff g_i < 0. Held at upper: moving down iff g_i > 0.
      const double violation = state[i] == -1 ? -g[i] : (state[i] == 1 ? g[i] : 0.0);
      if (violation > worst && lower[i] < upper[i]) {
        worst = violation;
        release = i;
      }
    }
    if (release < 0) {
      result.converged = true;
      return result;
    }
    state[release] = 0;
  }
  return result;
}

}  // namespace twincal::calib
