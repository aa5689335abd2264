// SPDX-License-Identifier: MIT
#include "twincal/calib/prediction_cache.h"

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <string>

namespace twincal::calib {

std::uint64_t NextModelVersion() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1);
}

PredictionCache::PredictionCache(Eigen::MatrixXd Q) : Q_(std::move(Q)) {}

void PredictionCache::Extend(const GaussianProcess& gp, Group* g) const {
  const Eigen::Index n = gp.size();
  const auto X = gp.inputs();
  Eigen::Index keep = 0;
  const bool same_kernel = g->log_params.size() == gp.kernel().log_params().size() &&
                           g->log_params == gp.kernel().log_params();
  if (same_kernel && g->X.cols() <= n && g->X == X.leftCols(g->X.cols())) keep = g->X.cols();
  if (g->K.rows() < n) {
    // Room for growth by appends without a copy at every one.
    const Eigen::Index capacity = std::max<Eigen::Index>(n, 2 * g->K.rows());
    Eigen::MatrixXd K(capacity, Q_.cols());
    K.topRows(keep) = g->K.topRows(keep);
    g->K.swap(K);
  }
  if (keep < n) {
    Eigen::MatrixXd block(n - keep, Q_.cols());
    gp.kernel().CrossInto(X.rightCols(n - keep), Q_, block);
    g->K.middleRows(keep, n - keep) = block;
  }
  g->log_params = gp.kernel().log_params();
  g->X = X;
}

Eigen::MatrixXd PredictionCache::Mean(const MultiOutputGp& gp) {
  if (gp.input_dim() != Q_.rows()) {
    throw std::invalid_argument("PredictionCache::Mean: the GP takes " +
                                std::to_string(gp.input_dim()) + " inputs, the queries have " +
                                std::to_string(Q_.rows()));
  }
  const Eigen::Index t = Q_.cols();
  const Eigen::Index n = gp.size();
  Eigen::MatrixXd mean(t, gp.num_outputs());
  if (t == 0) return mean;  // no queries (an empty test set): no blocks to keep
  groups_.resize(gp.num_groups());
  for (int gi = 0; gi < gp.num_groups(); ++gi) {
    const GaussianProcess& group = gp.group(gi);
    if (!group.ok()) throw std::logic_error("PredictionCache::Mean: the last factorisation failed");
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(t, group.num_outputs());
    if (n > 0) {
      Extend(group, &groups_[gi]);
      const Eigen::MatrixXd& alpha = group.Alpha();
      const Eigen::MatrixXd& K = groups_[gi].K;
      for (Eigen::Index c = 0; c < alpha.cols(); ++c) {
        for (Eigen::Index j = 0; j < t; ++j)
          m(j, c) = FixedOrderDot(K.col(j).data(), alpha.col(c).data(), n);
      }
    }
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      const int o = gp.shared_kernel() ? static_cast<int>(c) : gi;
      const double s = gp.normalizer().scale(o);
      mean.col(o) = (m.col(c).array() * s + gp.normalizer().mean(o)).matrix();
    }
  }
  return mean;
}

const std::vector<Eigen::Isometry3d>& PredictionCache::BasePoses(
    std::uint64_t version, const std::function<Eigen::Isometry3d(Eigen::Index)>& pose) {
  if (!have_base_ || version != base_version_) {
    base_poses_.resize(Q_.cols());
    for (Eigen::Index j = 0; j < Q_.cols(); ++j) base_poses_[j] = pose(j);
    base_version_ = version;
    have_base_ = true;
  }
  return base_poses_;
}

}  // namespace twincal::calib
