// SPDX-License-Identifier: MIT
// Predictions at a fixed set of T configurations (the hold-out test set) kept current as the
// model changes, so that scoring after every measurement does not start from nothing.
//
// The GP mean at query q_j of one output group is m_j = k(X, q_j)^T alpha, X the N training
// inputs (d x N, rad). The cache holds K(X, Q) per group (N x T, one column per query, each
// contiguous over the training points). When the GP has grown by appends since the last call
// (same kernel, same first inputs) only the new rows are evaluated, T kernel values per
// observation; when a group's kernel or its inputs changed the block is evaluated again. A
// mean then costs N T P flops and no kernel evaluation. The values are those of
// MultiOutputGp::Predict(Q, kMeanOnly), bit for bit: the same kernel values (Kernel::CrossInto
// evaluates each pair alone) and the same per-point dot products (FixedOrderDot).
//
// The base model's poses at the queries are kept per base version (ResidualModel or
// Calibrator, which change it when the base model changes).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <vector>

#include "twincal/calib/multi_output_gp.h"

namespace twincal::calib {

class PredictionCache {
 public:
  /// Q: n x T joint configurations (rad or m), one column per query.
  explicit PredictionCache(Eigen::MatrixXd Q);

  const Eigen::MatrixXd& queries() const { return Q_; }
  int size() const { return static_cast<int>(Q_.cols()); }

  /// The posterior mean of gp at the queries, T x P in output units (equal to
  /// gp.Predict(queries(), PredictWhat::kMeanOnly).mean). gp.input_dim() must be n.
  Eigen::MatrixXd Mean(const MultiOutputGp& gp);

  /// The base poses at the queries for base model `version`: computed by pose(j) for
  /// j = 0..T-1 when the version differs from the last call's, else the kept ones.
  const std::vector<Eigen::Isometry3d>& BasePoses(
      std::uint64_t version, const std::function<Eigen::Isometry3d(Eigen::Index)>& pose);

 private:
  struct Group {
    Eigen::VectorXd log_params;  // the kernel the block was evaluated with
    Eigen::MatrixXd X;           // d x N: the training inputs of its rows
    Eigen::MatrixXd K;           // capacity x T: K(X, Q), rows 0..X.cols()-1 in use
  };
  void Extend(const GaussianProcess& gp, Group* g) const;

  Eigen::MatrixXd Q_;
  std::vector<Group> groups_;
  bool have_base_ = false;
  std::uint64_t base_version_ = 0;
  std::vector<Eigen::Isometry3d> base_poses_;
};

/// A number not returned before in this process (base-model versions).
std::uint64_t NextModelVersion();

}  // namespace twincal::calib
