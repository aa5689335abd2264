// SPDX-License-Identifier: MIT
// Seeded synthetic joint-space data shared by the calib tests.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <utility>

#include "twincal/calib/kernel.h"

namespace twincal::calib::testing {

/// d x n configurations uniform in [-range, range] rad.
inline Eigen::MatrixXd UniformInputs(int d, int n, std::mt19937_64& rng, double range = 1.5) {
  std::uniform_real_distribution<double> u(-range, range);
  Eigen::MatrixXd X(d, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < d; ++i) X(i, j) = u(rng);
  return X;
}

/// rows x cols matrix of uniform entries in [-1, 1].
inline Eigen::MatrixXd UniformMatrix(int rows, int cols, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd A(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) A(i, j) = u(rng);
  return A;
}

/// A smooth residual-like function of q (first three joints, repeated when q has fewer),
/// output o in 0..6 (m-scale).
inline double SmoothFunction(const Eigen::VectorXd& q, int o) {
  const double a = 1.0 + 0.3 * o;
  const double q1 = q(1 % q.size());  // q(1) of a 1-D q read past the end (ASan)
  return 1e-3 *
         (std::sin(a * q(0)) * std::cos(q1) + 0.5 * q(2 % q.size()) * std::sin(q1) + 0.2 * o);
}

/// N x P targets of SmoothFunction plus Gaussian noise of standard deviation noise.
inline Eigen::MatrixXd SmoothTargets(const Eigen::MatrixXd& X, int P, double noise,
                                     std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, noise);
  Eigen::MatrixXd Y(X.cols(), P);
  for (int j = 0; j < X.cols(); ++j)
    for (int o = 0; o < P; ++o) Y(j, o) = SmoothFunction(X.col(j), o) + (noise > 0 ? g(rng) : 0);
  return Y;
}

/// The kernel k at log-parameters theta with parameter p moved by +step and by -step, for a
/// central difference in log-parameter space.
inline std::pair<Kernel, Kernel> CentralStepKernels(const Kernel& k, const Eigen::VectorXd& theta,
                                                    int p, double step) {
  Kernel plus = k, minus = k;
  Eigen::VectorXd tp = theta, tm = theta;
  tp(p) += step;
  tm(p) -= step;
  plus.set_log_params(tp);
  minus.set_log_params(tm);
  return {plus, minus};
}

/// max |a - b| / max(max |b|, 1e-300): the relative difference of two matrices of equal
/// size (a size mismatch is a test failure).
inline double RelativeDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), 1e-300);
}

}  // namespace twincal::calib::testing
