// SPDX-License-Identifier: MIT
#include "twincal/calib/gaussian_process.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "twincal/calib/dense_cholesky.h"

namespace twincal::calib {
namespace {

constexpr Eigen::Index kPredictBlock = 2048;

std::string Size(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

}  // namespace

GaussianProcess::GaussianProcess(const Kernel& kernel, int num_outputs, GpOptions options)
    : kernel_(kernel), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("GaussianProcess: " + why);
  if (num_outputs < 1) {
    throw std::invalid_argument("GaussianProcess: num_outputs must be >= 1, got " +
                                std::to_string(num_outputs));
  }
  X_.resize(kernel_.input_dim(), 0);
  Y_.resize(0, num_outputs);
  beta_.resize(0, num_outputs);
}

void GaussianProcess::Reserve(Eigen::Index capacity) {
  if (capacity <= X_.cols()) return;
  X_.conservativeResize(Eigen::NoChange, capacity);
  Y_.conservativeResize(capacity, Eigen::NoChange);
  beta_.conservativeResize(capacity, Eigen::NoChange);
  L_.conservativeResize(capacity, capacity);
}

void GaussianProcess::SetData(const Eigen::Ref<const Eigen::MatrixXd>& X,
                              const Eigen::Ref<const Eigen::MatrixXd>& Y) {
  if (X.rows() != input_dim() || Y.rows() != X.cols() || Y.cols() != num_outputs()) {
    throw std::invalid_argument("GaussianProcess::Fit: expected X " + std::to_string(input_dim()) +
                                " x N and Y N x " + std::to_string(num_outputs()) + ", got X " +
                                Size(X.rows(), X.cols()) + " and Y " + Size(Y.rows(), Y.cols()));
  }
  n_ = X.cols();
  Reserve(std::max<Eigen::Index>(n_, 16));
  X_.leftCols(n_) = X;
  Y_.topRows(n_) = Y;
}

void GaussianProcess::CheckSameKind(const Kernel& kernel) const {
  if (kernel.type() != kernel_.type() || kernel.input_dim() != kernel_.input_dim() ||
      kernel.ard() != kernel_.ard()) {
    throw std::invalid_argument("GaussianProcess::SetKernel: kernel must keep type, input_dim (" +
                                std::to_string(kernel_.input_dim()) +
                                ") and ARD flag; got input_dim " +
                                std::to_string(kernel.input_dim()));
  }
}

FactorReport GaussianProcess::Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                  const Eigen::Ref<const Eigen::MatrixXd>& Y) {
  SetData(X, Y);
  return Factorize();
}

FactorReport GaussianProcess::Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                  const Eigen::Ref<const Eigen::MatrixXd>& Y,
                                  const Kernel& kernel) {
  CheckSameKind(kernel);
  SetData(X, Y);
  kernel_ = kernel;
  return Factorize();
}

FactorReport GaussianProcess::SetKernel(const Kernel& kernel) {
  CheckSameKind(kernel);
  if (ok_ && kernel.log_params() == kernel_.log_params()) {
    FactorReport unchanged;
    unchanged.jitter = jitter_;
    return unchanged;
  }
  kernel_ = kernel;
  return Factorize();
}

void GaussianProcess::SetTargets(const Eigen::Ref<const Eigen::MatrixXd>& Y) {
  if (Y.rows() != n_ || Y.cols() != num_outputs()) {
    throw std::invalid_argument("GaussianProcess::SetTargets: expected Y " +
                                Size(n_, num_outputs()) + ", got " + Size(Y.rows(), Y.cols()));
  }
  if (!ok_) throw std::logic_error("GaussianProcess::SetTargets: the last factorisation failed");
  ++data_version_;
  InvalidateAlpha();
  Y_.topRows(n_) = Y;
  beta_.topRows(n_) = Y;
  L_.topLeftCorner(n_, n_).triangularView<Eigen::Lower>().solveInPlace(beta_.topRows(n_));
}

bool JitteredCholesky(const Eigen::MatrixXd& K, double scale, const GpOptions& options,
                      Eigen::MatrixXd* A, double* jitter, int* attempts) {
  *jitter = 0.0;
  // A non-finite or non-positive scale (kernel variances of +-1e308 or 0) would keep the
  // jitter at 0 or inf forever; so would a non-finite Gram matrix. Refuse them up front.
  if (!(std::isfinite(scale) && scale > 0.0) || !K.allFinite()) {
    ++*attempts;
    return false;
  }
  while (true) {
    ++*attempts;
    *A = K;
    A->diagonal().array() += *jitter;
    if (CholeskyLowerInPlace(*A)) {
      const auto d = A->diagonal().array();
      if (d.allFinite() && d.square().minCoeff() >= options.min_pivot_ratio * scale) return true;
    }
    const double next =
        *jitter == 0.0 ? options.jitter_initial * scale : *jitter * options.jitter_factor;
    if (next > options.jitter_max * scale * (1.0 + 1e-12)) return false;
    *jitter = next;
  }
}

void GaussianProcess::InvalidateAlpha() {
  const std::lock_guard<std::mutex> lock(alpha_cache_.mutex);
  alpha_cache_.valid = false;
}

FactorReport GaussianProcess::Factorize() {
  ++factor_version_;
  ++data_version_;
  InvalidateAlpha();
  FactorReport report;
  const double scale = kernel_.signal_variance() + kernel_.noise_variance();
  if (n_ == 0) {
    jitter_ = 0.0;
    ok_ = true;
    return report;
  }
  const Eigen::MatrixXd K = kernel_.Gram(X_.leftCols(n_));
  double jitter = 0.0;
  Eigen::MatrixXd A;  // lower triangle: the factor
  if (!JitteredCholesky(K, scale, options_, &A, &jitter, &report.attempts)) {
    ok_ = false;
    jitter_ = jitter;
    report.ok = false;
    report.jitter = jitter;
    report.message = "Cholesky failed with jitter up to " + std::to_string(jitter) +
                     " at N = " + std::to_string(n_);
    return report;
  }
  jitter_ = jitter;
  ok_ = true;
  L_.topLeftCorner(n_, n_) = A.triangularView<Eigen::Lower>();
  beta_.topRows(n_) = Y_.topRows(n_);
  L_.topLeftCorner(n_, n_).triangularView<Eigen::Lower>().solveInPlace(beta_.topRows(n_));
  report.jitter = jitter;
  if (jitter > 0.0) {
    report.message = "jitter " + std::to_string(jitter) + " added after " +
                     std::to_string(report.attempts) + " attempts";
  }
  return report;
}

FactorReport GaussianProcess::Add(const Eigen::Ref<const Eigen::VectorXd>& x,
                                  const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (x.size() != input_dim() || y.size() != num_outputs()) {
    throw std::invalid_argument("GaussianProcess::Add: expected x of size " +
                                std::to_string(input_dim()) + " and y of size " +
                                std::to_string(num_outputs()) + ", got " +
                                std::to_string(x.size()) + " and " + std::to_string(y.size()));
  }
  if (n_ == X_.cols()) Reserve(std::max<Eigen::Index>(16, 2 * X_.cols()));
  const Eigen::Index n = n_;
  InvalidateAlpha();
  X_.col(n) = x;
  Y_.row(n) = y.transpose();
  FactorReport report;
  if (ok_) {
    const double scale = kernel_.signal_variance() + kernel_.noise_variance();
    Eigen::VectorXd l = kernel_.Cross(X_.leftCols(n), x);
    L_.topLeftCorner(n, n).triangularView<Eigen::Lower>().solveInPlace(l);
    const double d2 = kernel_.signal_variance() + diagonal_offset() - l.squaredNorm();
    if (d2 >= options_.min_pivot_ratio * scale && std::isfinite(d2)) {
      const double lnn = std::sqrt(d2);
      L_.row(n).head(n) = l.transpose();
      L_.col(n).head(n).setZero();
      L_(n, n) = lnn;
      beta_.row(n) = (Y_.row(n) - l.transpose() * beta_.topRows(n)) / lnn;
      n_ = n + 1;
      report.jitter = jitter_;
      return report;
    }
  }
  // Negligible pivot (a duplicate input with little noise) or a failed factor: refactorise
  // with escalated jitter.
  n_ = n + 1;
  report = Factorize();
  report.refactorized = true;
  return report;
}

const Eigen::MatrixXd& GaussianProcess::Alpha() const {
  const std::lock_guard<std::mutex> lock(alpha_cache_.mutex);
  if (!alpha_cache_.valid) {
    alpha_cache_.alpha = beta();
    SolveLowerFromLeftInPlace(cholesky(), alpha_cache_.alpha, /*transposed=*/true);
    alpha_cache_.valid = true;
  }
  return alpha_cache_.alpha;
}

double FixedOrderDot(const double* a, const double* b, Eigen::Index n) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  Eigen::Index i = 0;
  for (; i + 4 <= n; i += 4) {
    s0 += a[i] * b[i];
    s1 += a[i + 1] * b[i + 1];
    s2 += a[i + 2] * b[i + 2];
    s3 += a[i + 3] * b[i + 3];
  }
  for (; i < n; ++i) s0 += a[i] * b[i];
  return (s0 + s1) + (s2 + s3);
}

GpPrediction GaussianProcess::Predict(const Eigen::Ref<const Eigen::MatrixXd>& Xs,
                                      PredictWhat what) const {
  if (Xs.rows() != input_dim()) {
    throw std::invalid_argument("GaussianProcess::Predict: expected Xs " +
                                std::to_string(input_dim()) + " x M, got " +
                                Size(Xs.rows(), Xs.cols()));
  }
  if (!ok_) throw std::logic_error("GaussianProcess::Predict: the last factorisation failed");
  const bool variance = what == PredictWhat::kMeanAndVariance;
  const Eigen::Index m = Xs.cols();
  GpPrediction out;
  out.mean.setZero(m, num_outputs());
  if (variance) out.variance.setConstant(m, kernel_.signal_variance());
  if (n_ == 0) return out;
  const Eigen::MatrixXd& alpha = Alpha();
  Eigen::MatrixXd Ks;
  for (Eigen::Index j0 = 0; j0 < m; j0 += kPredictBlock) {
    const Eigen::Index b = std::min(kPredictBlock, m - j0);
    Ks.resize(n_, b);
    kernel_.CrossInto(inputs(), Xs.middleCols(j0, b), Ks);
    // One fixed-order dot product per (point, output), not a GEMM: a point's mean then has
    // the same summation order whatever the batch it is predicted in (a GEMM and the GEMV of
    // a single point differ by eps * cond(A), 5e-12 relative on noisy 2R data).
    for (Eigen::Index c = 0; c < alpha.cols(); ++c) {
      for (Eigen::Index j = 0; j < b; ++j)
        out.mean(j0 + j, c) = FixedOrderDot(Ks.col(j).data(), alpha.col(c).data(), n_);
    }
    if (!variance) continue;
    SolveLowerFromLeftInPlace(cholesky(), Ks);  // V = L^-1 K(X, X*), all b columns at once
    out.variance.segment(j0, b).array() -= Ks.colwise().squaredNorm().transpose().array();
  }
  return out;
}

double GaussianProcess::NegLogMarginalLikelihood() const {
  if (!ok_) return std::numeric_limits<double>::infinity();
  const double p = num_outputs();
  const double log_det = 2.0 * cholesky().diagonal().array().log().sum();
  return 0.5 * beta().squaredNorm() + 0.5 * p * log_det +
         0.5 * p * static_cast<double>(n_) * std::log(2.0 * std::numbers::pi);
}

}  // namespace twincal::calib
