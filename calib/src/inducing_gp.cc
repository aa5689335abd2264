// SPDX-License-Identifier: MIT
#include "twincal/calib/inducing_gp.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "parallel_tasks.h"
#include "twincal/calib/dense_cholesky.h"
#include "twincal/calib/pivoted_cholesky.h"

namespace twincal::calib {
namespace {

constexpr Eigen::Index kBlock = 2048;  // columns of K_mn (fit) or K_m* (predict) at a time

std::string Size(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

// The columns `rows` of X (d x N), in that order.
Eigen::MatrixXd Columns(const Eigen::Ref<const Eigen::MatrixXd>& X, const std::vector<int>& rows) {
  Eigen::MatrixXd Z(X.rows(), static_cast<Eigen::Index>(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i) Z.col(static_cast<Eigen::Index>(i)) = X.col(rows[i]);
  return Z;
}

}  // namespace

const char* ToString(GpApproximation approximation) {
  return approximation == GpApproximation::kInducing ? "inducing" : "exact";
}

bool ParseGpApproximation(const std::string& name, GpApproximation* out) {
  for (GpApproximation a : {GpApproximation::kExact, GpApproximation::kInducing}) {
    if (name == ToString(a)) {
      *out = a;
      return true;
    }
  }
  return false;
}

const char* ToString(InducingSelection selection) {
  return selection == InducingSelection::kPivotedCholesky ? "pivoted-cholesky" : "strided";
}

bool ParseInducingSelection(const std::string& name, InducingSelection* out) {
  for (InducingSelection s : {InducingSelection::kStrided, InducingSelection::kPivotedCholesky}) {
    if (name == ToString(s)) {
      *out = s;
      return true;
    }
  }
  return false;
}

std::vector<int> StridedRows(int n, int count) {
  const int k = std::max(0, std::min(n, count));
  std::vector<int> rows(k);
  for (int i = 0; i < k; ++i) rows[i] = static_cast<int>(static_cast<long>(i) * n / k);
  return rows;
}

InducingGp::InducingGp(const Kernel& kernel, int num_outputs, GpOptions options)
    : kernel_(kernel), options_(options), num_outputs_(num_outputs) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("InducingGp: " + why);
  if (num_outputs < 1) {
    throw std::invalid_argument("InducingGp: num_outputs must be >= 1, got " +
                                std::to_string(num_outputs));
  }
}

FactorReport InducingGp::Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                             const Eigen::Ref<const Eigen::MatrixXd>& Y,
                             const Eigen::Ref<const Eigen::MatrixXd>& Z, const Kernel& kernel) {
  const int d = kernel_.input_dim();
  if (kernel.type() != kernel_.type() || kernel.input_dim() != d || kernel.ard() != kernel_.ard() ||
      X.rows() != d || Z.rows() != d || Z.cols() < 1 || Y.rows() != X.cols() ||
      Y.cols() != num_outputs_) {
    throw std::invalid_argument("InducingGp::Fit: expected a kernel of the same kind, X " +
                                std::to_string(d) + " x N, Y N x " + std::to_string(num_outputs_) +
                                " and Z " + std::to_string(d) + " x m (m >= 1), got X " +
                                Size(X.rows(), X.cols()) + ", Y " + Size(Y.rows(), Y.cols()) +
                                " and Z " + Size(Z.rows(), Z.cols()));
  }
  kernel_ = kernel;
  Z_ = Z;
  n_ = static_cast<int>(X.cols());
  const Eigen::Index m = Z.cols();
  FactorReport report;
  ok_ = false;
  // L_m: K_mm with the exact GP's jitter policy, relative to sf^2.
  if (!JitteredCholesky(kernel_.Cross(Z_, Z_), kernel_.signal_variance(), options_, &Lm_, &jitter_,
                        &report.attempts)) {
    report.ok = false;
    report.jitter = jitter_;
    report.message = "inducing K_mm Cholesky failed with jitter up to " + std::to_string(jitter_) +
                     " at m = " + std::to_string(m);
    return report;
  }
  // A = I + B B^T / sn^2 and B Y / sn^2, one block of B = L_m^-1 K_mn at a time.
  const double inv_noise = 1.0 / kernel_.noise_variance();
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(m, m);
  Eigen::MatrixXd BY = Eigen::MatrixXd::Zero(m, num_outputs_);
  Eigen::MatrixXd Bb;
  for (Eigen::Index j0 = 0; j0 < n_; j0 += kBlock) {
    const Eigen::Index b = std::min<Eigen::Index>(kBlock, n_ - j0);
    Bb.resize(m, b);
    kernel_.CrossInto(Z_, X.middleCols(j0, b), Bb);
    SolveLowerFromLeftInPlace(Lm_, Bb);
    AddScaledGramLowerInPlace(Bb, inv_noise, A);
    BY.noalias() += Bb * Y.middleRows(j0, b);
  }
  // A's eigenvalues are >= 1: it needs no jitter unless sn^2 is negligible against |B|^2.
  double a_jitter = 0.0;
  const bool a_ok = JitteredCholesky(A, 1.0, options_, &La_, &a_jitter, &report.attempts);
  if (!a_ok) {
    report.ok = false;
    report.jitter = jitter_;
    report.message =
        "inducing I + B B^T / sn^2 is not positive definite to working precision "
        "(sn^2 = " +
        std::to_string(kernel_.noise_variance()) + ", m = " + std::to_string(m) + ")";
    return report;
  }
  // alpha = L_m^-T L_a^-T L_a^-1 B Y / sn^2.
  alpha_ = BY * inv_noise;
  SolveLowerFromLeftInPlace(La_, alpha_);
  SolveLowerFromLeftInPlace(La_, alpha_, /*transposed=*/true);
  SolveLowerFromLeftInPlace(Lm_, alpha_, /*transposed=*/true);
  ok_ = true;
  report.jitter = jitter_;
  if (jitter_ > 0.0) {
    report.message = "inducing K_mm jitter " + std::to_string(jitter_) + " added after " +
                     std::to_string(report.attempts) + " attempts";
  }
  return report;
}

GpPrediction InducingGp::Predict(const Eigen::Ref<const Eigen::MatrixXd>& Xs,
                                 PredictWhat what) const {
  if (Xs.rows() != kernel_.input_dim()) {
    throw std::invalid_argument("InducingGp::Predict: expected Xs " +
                                std::to_string(kernel_.input_dim()) + " x M, got " +
                                Size(Xs.rows(), Xs.cols()));
  }
  if (!ok_) throw std::logic_error("InducingGp::Predict: no successful fit");
  const bool variance = what == PredictWhat::kMeanAndVariance;
  const Eigen::Index M = Xs.cols(), m = Z_.cols();
  GpPrediction out;
  out.mean.resize(M, num_outputs_);
  if (variance) out.variance.setConstant(M, kernel_.signal_variance());
  Eigen::MatrixXd Ks;
  for (Eigen::Index j0 = 0; j0 < M; j0 += kBlock) {
    const Eigen::Index b = std::min(kBlock, M - j0);
    Ks.resize(m, b);
    kernel_.CrossInto(Z_, Xs.middleCols(j0, b), Ks);
    // Fixed-order dot products, as the exact GP's: a point's mean does not depend on its batch.
    for (Eigen::Index c = 0; c < alpha_.cols(); ++c) {
      for (Eigen::Index j = 0; j < b; ++j)
        out.mean(j0 + j, c) = FixedOrderDot(Ks.col(j).data(), alpha_.col(c).data(), m);
    }
    if (!variance) continue;
    SolveLowerFromLeftInPlace(Lm_, Ks);  // V = L_m^-1 K_m*
    out.variance.segment(j0, b).array() -= Ks.colwise().squaredNorm().transpose().array();
    SolveLowerFromLeftInPlace(La_, Ks);  // W = L_a^-1 V
    out.variance.segment(j0, b).array() += Ks.colwise().squaredNorm().transpose().array();
  }
  return out;
}

InducingMultiOutputGp::InducingMultiOutputGp(const Kernel& prototype, int num_outputs,
                                             MultiOutputGpOptions options)
    : num_outputs_(num_outputs), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("InducingMultiOutputGp: " + why);
  if (num_outputs < 1) {
    throw std::invalid_argument("InducingMultiOutputGp: num_outputs must be >= 1, got " +
                                std::to_string(num_outputs));
  }
  normalizer_ = OutputNormalizer::Identity(num_outputs);
  const int groups = options_.shared_kernel ? 1 : num_outputs;
  for (int g = 0; g < groups; ++g)
    groups_.emplace_back(prototype, options_.shared_kernel ? num_outputs : 1, options_.gp);
}

FactorReport InducingMultiOutputGp::Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                        const Eigen::Ref<const Eigen::MatrixXd>& Y,
                                        const std::vector<Kernel>& kernels, int num_inducing,
                                        int num_threads, InducingSelection selection) {
  if (Y.rows() != X.cols() || Y.cols() != num_outputs_ || X.cols() < 1 || num_inducing < 1 ||
      static_cast<int>(kernels.size()) != num_groups()) {
    throw std::invalid_argument(
        "InducingMultiOutputGp::Fit: expected Y N x " + std::to_string(num_outputs_) +
        " for X d x N (N >= 1), num_inducing >= 1 and " + std::to_string(num_groups()) +
        " kernels, got Y " + Size(Y.rows(), Y.cols()) + ", X " + Size(X.rows(), X.cols()) +
        ", num_inducing " + std::to_string(num_inducing) + " and " +
        std::to_string(kernels.size()) + " kernels");
  }
  normalizer_ = options_.normalize_outputs ? OutputNormalizer::FromData(Y)
                                           : OutputNormalizer::Identity(num_outputs_);
  const Eigen::MatrixXd Yn = normalizer_.Apply(Y);
  const bool pivoted = selection == InducingSelection::kPivotedCholesky;
  const Eigen::MatrixXd strided =
      pivoted ? Eigen::MatrixXd()
              : Columns(X, StridedRows(static_cast<int>(X.cols()), num_inducing));
  // Groups in parallel, each on its own thread's single-threaded BLAS; the results do not
  // depend on the thread count.
  std::vector<FactorReport> reports(groups_.size());
  internal::ForEachTask(num_groups(), num_threads, [&](int g) {
    const Eigen::MatrixXd Z =
        pivoted ? Columns(X, PivotedCholeskyRows(kernels[g], X, num_inducing)) : strided;
    reports[g] = options_.shared_kernel ? groups_[g].Fit(X, Yn, Z, kernels[g])
                                        : groups_[g].Fit(X, Yn.col(g), Z, kernels[g]);
  });
  return MultiOutputGp::Merge(reports);
}

MultiOutputPrediction InducingMultiOutputGp::Predict(const Eigen::Ref<const Eigen::MatrixXd>& Xs,
                                                     PredictWhat what) const {
  MultiOutputPrediction out;
  out.mean.resize(Xs.cols(), num_outputs_);
  if (what == PredictWhat::kMeanAndVariance) out.variance.resize(Xs.cols(), num_outputs_);
  for (int g = 0; g < num_groups(); ++g) {
    StoreGroupPrediction(normalizer_, options_.shared_kernel, g, groups_[g].Predict(Xs, what),
                         &out);
  }
  return out;
}

}  // namespace twincal::calib
