// SPDX-License-Identifier: MIT
// Integrated variance reduction (IVR; Cohn's ALC, also called IMSE) over a fixed reference set
// of R configurations that stands for where the arm will work.
//
// For a GP with posterior covariance k_N, measuring candidate x lowers the latent variance at
// reference point r by
//     k_N(r, x)^2 / (k_N(x, x) + sigma_n^2)
// whatever the measured value. The criterion of candidate x is that reduction averaged over
// the R reference points and summed over the P outputs, in normalised units (each output
// divided by its normalisation scale s_o, so that metres and radians add):
//     IVR(x) = (1/R) sum_o sum_r c_o(r, x)^2 / (v_o(x) + sigma_n,o^2),
// with c_o = k_N + extra cross-covariance, v_o = k_N(x, x) + extra variance (below).
//
// Cost. With V_C = L^-1 K(X, C) (the pool posterior, pool_posterior.h) and V_R = L^-1 K(X, R)
// (a second PoolPosterior over the reference set), the posterior cross-covariance is
//     C(R, C) = K(R, C) - V_R^T V_C            (R x M per factor group),
// kept here. A new observation appends one row to V_R and V_C (O(N (M + R)), done by the two
// pool posteriors) and C loses the rank-one term v_R v_C^T: O(M R). A new factor (refit,
// jitter) rebuilds C in O(N M R). Memory: R x M doubles per factor group, 20 MB at R = 256,
// M = 10^4 (6 groups: 123 MB; a shared kernel needs one); keep R modest (256 to 1024).
//
// Batch form: after each pick j, the working copies of C and of the candidate variances are
// conditioned on a fantasised observation at j (the variance does not depend on its value):
//     C -= C(:, j) c_j^T / d,  v -= c_j^2 / d,  d = v(j) + sigma_n^2,
// with c_j the current posterior covariance between the candidates and x_j (O(N M) from V_C).
// With a parametric term (a hybrid model, IvrParametricTerm), each pick's score is a single
// pick's (strategy.h: the GP's reduction over the GP's plus the parametric variance, plus the
// parametric reduction over the GP's variance and noise), and after it the parametric
// posterior is conditioned on the fantasised measurement too (ParametricPosterior::Observe,
// O(M K^2 rows) per pick, as its IntegratedReduction is). Measured on wam7_real (M = 5000,
// position rows), model parametric: 100 picks take 7.8 s in rounds of 5 and 4.4 s one by
// one (selection time, median over 10 seeds).
//
// Extra covariance (one hook, for the parametric part of a hybrid model, J(q) Sigma J(q)^T):
// a function giving, per output, the covariance of an independent additive term between two
// sets of configurations. It is added to the GP's (outputs stay independent of each other).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "twincal/calib/measurement.h"
#include "twincal/calib/multi_output_gp.h"
#include "twincal/calib/parametric_posterior.h"
#include "twincal/calib/pool_posterior.h"

namespace twincal::calib {

/// Covariance of an additive latent term of output o, normalised units^2.
struct ExtraCovariance {
  Eigen::MatrixXd cross;     ///< A x B: cov(a_i, b_j)
  Eigen::VectorXd variance;  ///< B: var(b_j)
};
/// (output o, a: d x A, b: d x B configurations in rad) -> the extra covariance of output o.
using ExtraCovarianceFn = std::function<ExtraCovariance(
    int output, const Eigen::MatrixXd& a, const Eigen::MatrixXd& b)>;

/// The parametric part of a hybrid model in a batch (file comment).
struct IvrParametricTerm {
  ParametricPosterior* posterior = nullptr;  ///< a working copy: conditioned on each pick
  Eigen::VectorXd weights;  ///< size rows, output units^-2 (IntegratedReduction's weights)
  /// M x rows: the rest of each candidate's variance before the batch, the GP's noise plus
  /// its variance (output units^2, IntegratedReduction's other_variance of a single pick).
  Eigen::MatrixXd other;
  /// position_only and sigmas of a fantasised measurement; its q is set to each pick.
  Measurement fantasy;
};

struct IvrSyncReport {
  bool rebuilt = false;  ///< the cross-covariances were recomputed in O(N M R)
};

class IntegratedVariance {
 public:
  /// \param[in] reference d x R reference configurations (rad), R >= 1; copied.
  /// \param[in] extra optional extra covariance (empty: the GP's alone).
  explicit IntegratedVariance(const Eigen::Ref<const Eigen::MatrixXd>& reference,
                              ExtraCovarianceFn extra = {});

  /// Brings the cross-covariances current with gp and the pool posterior `pool` (which must
  /// be current with gp, pool.size() == gp.size() >= 1): a rank-one update per group when gp
  /// gained one observation with an unchanged factor, new columns when the pool grew, a
  /// rebuild otherwise. Throws std::logic_error on a stale pool.
  IvrSyncReport Sync(const MultiOutputGp& gp, const PoolPosterior& pool);

  /// IVR of every candidate of `pool` (size M, normalised units, larger is better). Sync first.
  /// other_variance (M x P, output units^2, optional): variance at each candidate from a term
  /// outside the GP (the parametric part), added to the denominator v_o(x) + sigma_n,o^2 (the
  /// term's own reduction is its owner's: ParametricPosterior::IntegratedReduction).
  Eigen::VectorXd Scores(const MultiOutputGp& gp, const PoolPosterior& pool,
                         const Eigen::MatrixXd* other_variance = nullptr) const;

  /// Up to k distinct candidates not in `taken` (size M), greedily by IVR with fantasised
  /// observations between picks; with `parametric`, on the whole posterior, conditioning
  /// *parametric->posterior as well (its rows must be the GP's outputs). Sync first.
  std::vector<int> SelectBatch(const MultiOutputGp& gp, const PoolPosterior& pool,
                               const std::vector<bool>& taken, int k,
                               IvrParametricTerm* parametric = nullptr) const;

  const Eigen::MatrixXd& reference() const { return reference_; }
  /// Posterior cross-covariance of group g's latent function, R x M (normalised units^2).
  const Eigen::MatrixXd& cross(int g) const { return cross_.at(g); }

 private:
  // Working state of one block (a factor group, or one output when an extra term is set).
  struct Block {
    int group = 0;
    int output = -1;      ///< -1: every output of the group
    double weight = 1.0;  ///< outputs the block stands for
    Eigen::MatrixXd cross;     ///< R x M
    Eigen::VectorXd variance;  ///< M, normalised
    double noise = 0.0;        ///< sigma_n^2 + jitter, normalised
  };
  std::vector<Block> Blocks(const MultiOutputGp& gp, const PoolPosterior& pool) const;
  void Rebuild(const MultiOutputGp& gp, const PoolPosterior& pool);
  void AppendColumns(const MultiOutputGp& gp, const PoolPosterior& pool, Eigen::Index m0);

  Eigen::MatrixXd reference_;
  ExtraCovarianceFn extra_;
  PoolPosterior reference_posterior_;
  std::vector<Eigen::MatrixXd> cross_;
  std::uint64_t factor_version_ = 0;
  int n_ = -1;  ///< N the cross-covariances reflect; -1: never built
  Eigen::Index m_ = 0;
};

/// Every row of V (N x M, normalised) of group g of the pool posterior.
Eigen::MatrixXd PoolV(const PoolPosterior& pool, int g);

}  // namespace twincal::calib
