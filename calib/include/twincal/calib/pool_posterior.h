// SPDX-License-Identifier: MIT
// Posterior mean and variance over a fixed pool of M candidate configurations, kept current
// in O(N M) per new observation instead of O(N^2 M).
//
// For each factor group of a MultiOutputGp (P groups, or one with a shared kernel) the pool
// keeps V = L^-1 K(X, X*), N x M. When the GP appends observation n (Cholesky row l^T, l_nn,
// beta row b_n), V gains the row
//
//   v_n = (k(x_n, X*) - l^T V) / l_nn          (one pass over V: O(N M), memory bound)
//
// and every candidate's posterior follows in O(M):  mean += v_n b_n,  variance -= v_n^2.
// V depends on the factor L only, not on the targets. A group that kept its factor while its
// targets changed (GaussianProcess::data_version: a new normalisation, the hybrid's new base
// model, a refit that moved only other groups) keeps V and has its mean and variance
// recomputed from it in one O(N M) pass (mean = V^T beta, variance = sf^2 - column sums of
// squares). Only groups with a new factor (GaussianProcess::factor_version: new
// hyperparameters, a jitter refactorisation) are rebuilt, O(N^2 M) by blocked triangular
// solves.
//
// The pool can grow: AddCandidates appends K candidates, filling their V columns
// L^-1 K(X, Q_new) (O(N^2 K)) and their mean and variance; later O(N M) updates cover them.
// V is stored row-major with a row stride of column_capacity >= M, so appends only
// reallocate (and copy the N x M block) when M outgrows it, by at least half.
//
// Memory: V takes capacity x column_capacity x (8 or 4) bytes per group (virtual: untouched
// pages of new rows and spare columns are never resident). At N = 1500, M = 1e5 and 7 groups
// that is 8.4 GB in float64 and 4.2 GB (3.9 GiB) in float32; a shared kernel needs one group.
// With float32 storage the rebuild is still computed in double; incremental rows then carry a
// relative error of about 1e-7 (ample for ranking candidates by UCB).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "twincal/calib/large_buffer.h"
#include "twincal/calib/multi_output_gp.h"

namespace twincal::calib {

enum class PoolStorage { kFloat64, kFloat32 };

/// Bytes of one stored entry of V: 8 (float64) or 4 (float32). The update reads every entry
/// once per step, so its time and memory scale with this.
constexpr std::size_t BytesPerEntry(PoolStorage storage) {
  return storage == PoolStorage::kFloat32 ? sizeof(float) : sizeof(double);
}

struct PoolPosteriorOptions {
  PoolStorage storage = PoolStorage::kFloat64;
  /// Rows of V reserved up front (0: grow by half as needed). Reserve the final N to avoid
  /// reallocation peaks (a growth briefly holds old and new buffers).
  int capacity = 0;
  /// Columns of V reserved up front (0: the initial M; grow by half as needed). Reserve the
  /// final pool size when candidates will be appended (AddCandidates).
  int column_capacity = 0;
  /// Threads sharing the candidates of one update or rebuild (>= 1).
  int num_threads = 1;

  /// A known storage, capacities >= 0, num_threads >= 1; *why =
  /// "PoolPosteriorOptions: <field> must ..., got <value>" otherwise.
  bool IsValid(std::string* why) const;
};

struct PoolUpdateReport {
  bool ok = true;        ///< false if the GP's factor is not valid (nothing was updated)
  bool rebuilt = false;  ///< a full O(N^2 M) rebuild was done instead of an O(N M) update
  std::string message;
};

class PoolPosterior {
 public:
  /// \param[in] candidates d x M joint configurations (rad), copied. Throws
  ///            std::invalid_argument for an empty pool or options that fail IsValid.
  explicit PoolPosterior(const Eigen::Ref<const Eigen::MatrixXd>& candidates,
                         PoolPosteriorOptions options = {});

  /// Recomputes V, mean and variance from the GP's current factor.
  PoolUpdateReport Rebuild(const MultiOutputGp& gp);
  /// Brings the pool up to date with gp: an O(N M) row append when gp gained exactly one
  /// observation since the last call with an unchanged factor; after a refactorisation with
  /// at most one new observation, the groups whose V still holds are refreshed from it
  /// (O(N M)) and the others rebuilt; a full rebuild otherwise (report.rebuilt: any group was).
  PoolUpdateReport Update(const MultiOutputGp& gp);
  /// Appends candidates (d x K, rad; K may be 0). When the pool is current with gp (same
  /// factor and size), only the K new columns of V, mean and variance are computed
  /// (O(N^2 K)); when it is stale it is rebuilt over all M + K; before the first Update or
  /// Rebuild the candidates are only stored.
  PoolUpdateReport AddCandidates(const Eigen::Ref<const Eigen::MatrixXd>& q_new,
                                 const MultiOutputGp& gp);

  /// Posterior mean at every candidate, M x P (output units: m or rad).
  const Eigen::MatrixXd& mean() const { return mean_; }
  /// Posterior variance of the latent residual, M x P (output units^2); may be a rounding
  /// error below zero for candidates at training inputs: clamp before taking a square root.
  const Eigen::MatrixXd& variance() const { return variance_; }

  int num_candidates() const { return static_cast<int>(candidates_.cols()); }
  const Eigen::MatrixXd& candidates() const { return candidates_; }
  /// N the cache reflects.
  int size() const { return static_cast<int>(n_); }
  /// Bytes held by the V matrices (allocated capacity: rows x column capacity).
  std::size_t storage_bytes() const;
  /// Columns of V allocated per row (>= num_candidates()).
  Eigen::Index column_capacity() const { return stride_; }
  /// Row i (< size()) of V for group g, as double (for tests and diagnostics).
  Eigen::VectorXd VRow(int g, int i) const;

 private:
  struct Group {
    LargeBuffer<double> v64;
    LargeBuffer<float> v32;
    Eigen::Index capacity = 0;
    std::uint64_t factor_version = 0;  // of the GP group V was built from
    std::uint64_t data_version = 0;    // and of the beta the mean was made of
  };

  void Reserve(Eigen::Index rows);
  /// Makes the row stride >= cols, keeping the first n_ rows' num_candidates() columns.
  void ReserveColumns(Eigen::Index cols);
  /// Columns [begin, end) of V, mean and variance from gp's factor (n_ rows, allocated; the
  /// leading n_ x n_ block of the factor when gp holds more), for the groups in `which`
  /// (empty: all).
  void FillColumns(const MultiOutputGp& gp, Eigen::Index begin, Eigen::Index end,
                   const std::vector<bool>& which = {});
  /// Group g's mean and variance over every candidate from its kept V rows (n_) and gp's
  /// beta and normaliser.
  void RefreshFromV(const MultiOutputGp& gp, int g);
  /// The O(N M) append of gp's observation n_ (gp.size() == n_ + 1).
  void AppendRow(const MultiOutputGp& gp);
  /// Keeps the versions of gp's factors and targets that the pool now reflects.
  void RecordVersions(const MultiOutputGp& gp);
  bool CurrentWith(const MultiOutputGp& gp) const;
  void CheckGp(const MultiOutputGp& gp) const;

  Eigen::MatrixXd candidates_;
  PoolPosteriorOptions options_;
  std::vector<Group> groups_;
  Eigen::MatrixXd mean_;
  Eigen::MatrixXd variance_;
  Eigen::Index n_ = 0;
  Eigen::Index stride_ = 0;  ///< row stride of V (its column capacity)
  bool built_ = false;
};

}  // namespace twincal::calib
