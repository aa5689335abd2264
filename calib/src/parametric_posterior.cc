// SPDX-License-Identifier: MIT
#include "twincal/calib/parametric_posterior.h"

#include <Eigen/Cholesky>
#include <stdexcept>
#include <string>

namespace twincal::calib {

namespace {
// J of the mean prediction over the torque's uncertainty near a backlash switch (file comment).
constexpr bool kExpectedSide = true;
}  // namespace

void ParametricPosterior::Reset(const ParametricEstimate& estimate,
                                const Eigen::MatrixXd& candidates, int rows) {
  if (rows != 3 && rows != 6)
    throw std::invalid_argument("ParametricPosterior: rows must be 3 or 6, got " +
                                std::to_string(rows));
  const Eigen::Index K = estimate.covariance.rows();
  const bool usable = K > 0 && estimate.all_values.size() == K;
  const bool reuse = usable && rows == rows_ && !empty() && values_at_J_.size() == K &&
                     J_position_.rows() == 3 * candidates.cols() &&
                     (estimate.all_values - values_at_J_).cwiseAbs().maxCoeff() <= kJacobianReuse;
  rows_ = rows;
  estimate_ = estimate;
  sigma_ = usable ? estimate.covariance : Eigen::MatrixXd();
  if (reuse) {
    RefreshVariance(0);
    return;
  }
  values_at_J_ = usable ? estimate.all_values : Eigen::VectorXd();
  J_position_.resize(0, K);
  J_rotation_.resize(0, K);
  variance_.resize(0, rows);
  AddCandidates(candidates);
}

void ParametricPosterior::AddCandidates(const Eigen::MatrixXd& candidates) {
  const Eigen::Index old = variance_.rows();
  const Eigen::Index M = candidates.cols();
  variance_.conservativeResize(old + M, rows_);
  variance_.bottomRows(M).setZero();
  if (empty()) return;
  const Eigen::MatrixXd J = estimate_.PredictionJacobians(candidates, rows_ == 3, kExpectedSide);
  J_position_.conservativeResize(3 * (old + M), sigma_.cols());
  J_position_.bottomRows(3 * M) = J.topRows(3 * M);
  if (rows_ == 6) {
    J_rotation_.conservativeResize(3 * (old + M), sigma_.cols());
    J_rotation_.bottomRows(3 * M) = J.bottomRows(3 * M);
  }
  RefreshVariance(old);
}

void ParametricPosterior::Observe(const Measurement& m) {
  if (empty()) return;
  const Eigen::MatrixXd J =
      estimate_.PredictionJacobians(m.q, m.position_only || rows_ == 3, kExpectedSide);
  Eigen::VectorXd noise(J.rows());
  noise.head(3).setConstant(m.sigma_position * m.sigma_position);
  if (J.rows() == 6) noise.tail(3).setConstant(m.sigma_rotation * m.sigma_rotation);
  const Eigen::MatrixXd SJt = sigma_ * J.transpose();  // K x r
  Eigen::MatrixXd S = J * SJt;
  S.diagonal() += noise;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
  if (ldlt.info() != Eigen::Success) return;  // a degenerate update changes nothing
  sigma_ -= SJt * ldlt.solve(SJt.transpose());
  sigma_ = 0.5 * (sigma_ + sigma_.transpose());
  RefreshVariance(0);
}

Eigen::VectorXd ParametricPosterior::IntegratedReduction(
    const Eigen::MatrixXd& reference, const Eigen::VectorXd& weights,
    const Eigen::MatrixXd& other_variance) const {
  const Eigen::Index M = variance_.rows();
  if (other_variance.rows() != M || other_variance.cols() != rows_ || weights.size() != rows_ ||
      reference.cols() < 1) {
    throw std::invalid_argument(
        "ParametricPosterior::IntegratedReduction: expected " + std::to_string(M) + " x " +
        std::to_string(rows_) + " variances, " + std::to_string(rows_) +
        " weights and a reference set, got " + std::to_string(other_variance.rows()) + " x " +
        std::to_string(other_variance.cols()) + ", " + std::to_string(weights.size()) + " and " +
        std::to_string(reference.cols()) + " configurations");
  }
  Eigen::VectorXd out = Eigen::VectorXd::Zero(M);
  if (empty()) return out;
  const Eigen::Index K = sigma_.rows();
  const Eigen::Index R = reference.cols();
  if (reference_q_.rows() != reference.rows() || reference_q_.cols() != R ||
      reference_q_ != reference || reference_weights_ != weights ||
      reference_values_.size() != values_at_J_.size() || reference_values_ != values_at_J_) {
    const Eigen::MatrixXd J = estimate_.PredictionJacobians(reference, rows_ == 3, kExpectedSide);
    reference_A_ = Eigen::MatrixXd::Zero(K, K);
    for (int b = 0; b < rows_ / 3; ++b) {  // position rows, then rotation rows
      for (Eigen::Index j = 0; j < R; ++j) {
        const auto Jr = J.middleRows(3 * R * b + 3 * j, 3);
        const Eigen::Vector3d w = weights.segment<3>(3 * b);
        reference_A_.noalias() += Jr.transpose() * w.asDiagonal() * Jr;
      }
    }
    reference_q_ = reference;
    reference_weights_ = weights;
    reference_values_ = values_at_J_;
  }
  const Eigen::MatrixXd G = sigma_ * reference_A_ * sigma_;
  Eigen::MatrixXd Jx(rows_, K);
  for (Eigen::Index i = 0; i < M; ++i) {
    Jx.topRows(3) = J_position_.middleRows(3 * i, 3);
    if (rows_ == 6) Jx.bottomRows(3) = J_rotation_.middleRows(3 * i, 3);
    Eigen::MatrixXd S = Jx * sigma_ * Jx.transpose();
    S.diagonal() += other_variance.row(i).transpose();
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
    if (ldlt.info() != Eigen::Success) continue;
    out[i] = ldlt.solve(Jx * G * Jx.transpose()).trace() / static_cast<double>(R);
  }
  return out;
}

void ParametricPosterior::RefreshVariance(Eigen::Index first) {
  // diag(J Sigma J^T) row by row: one matrix product per block of rows.
  const Eigen::Index M = variance_.rows();
  const Eigen::Index count = M - first;
  if (count <= 0) return;
  auto diag = [&](const Eigen::MatrixXd& J) {
    const auto rows = J.middleRows(3 * first, 3 * count);
    const Eigen::VectorXd d = (rows * sigma_).cwiseProduct(rows).rowwise().sum();
    return Eigen::MatrixXd(Eigen::Map<const Eigen::MatrixXd>(d.data(), 3, count));
  };
  variance_.block(first, 0, count, 3) = diag(J_position_).transpose().cwiseMax(0.0);
  if (rows_ == 6) variance_.block(first, 3, count, 3) = diag(J_rotation_).transpose().cwiseMax(0.0);
}

}  // namespace twincal::calib
