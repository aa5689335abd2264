// SPDX-License-Identifier: MIT
// Exact Gaussian-process regression with a Cholesky factor that grows one row per observation.
//
// With training inputs X (d x N, one joint configuration q per column, rad), targets Y (N x P,
// P outputs sharing this kernel, in output units) and A = K(X, X) + (sn^2 + jitter) I = L L^T,
// the posterior at test inputs X* (the paper's eqs. deGP1 and deGP2) is
//
//   mean     = K(X*, X) A^-1 Y            = V^T beta,     V = L^-1 K(X, X*),  beta = L^-1 Y
//   variance = k(x*, x*) - K(X*, X) A^-1 K(X, X*) = sf^2 - colwise |V|^2
//
// (variance of the latent function f; add noise_variance() for a new noisy observation).
// Adding an observation (x, y) appends one row to L: l = L^-1 k(X, x),
// l_nn = sqrt(k(x, x) + sn^2 + jitter - l^T l), and one row to beta: (y - l^T beta) / l_nn,
// in O(N^2 + N P) instead of the O(N^3) batch factorisation.
//
// Jitter: when the factorisation fails or a pivot is negligible (duplicate inputs with little
// noise), a diagonal jitter is added and escalated geometrically; what was needed is reported
// in FactorReport, and a factorisation that still fails leaves ok = false, never a NaN.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <mutex>
#include <string>

#include "twincal/calib/kernel.h"

namespace twincal::calib {

/// Jitter policy of the Cholesky factorisation (relative values scale with sf^2 + sn^2).
struct GpOptions {
  double jitter_initial = 1e-10;   ///< first jitter tried, relative
  double jitter_max = 1e-4;        ///< last jitter tried, relative
  double jitter_factor = 10.0;     ///< growth between attempts
  double min_pivot_ratio = 1e-12;  ///< a pivot L_ii^2 below this (relative) counts as singular

  /// jitter_initial > 0, jitter_max >= 0 (below jitter_initial: only jitter 0 is tried),
  /// jitter_factor > 1, min_pivot_ratio >= 0, all finite. False and
  /// *why = "GpOptions: <field> must ..., got <value>" otherwise.
  bool IsValid(std::string* why) const;
};

/// Cholesky factor of K + jitter I with the GpOptions escalation: jitter 0, then
/// jitter_initial * scale growing by jitter_factor up to jitter_max * scale, until every pivot
/// L_ii^2 is finite and at least min_pivot_ratio * scale (scale: signal + noise variance).
/// On success the lower triangle of *A holds L and *jitter the absolute jitter used; on
/// failure *jitter is the last one tried. *attempts counts the factorisations. Fails at once
/// (false, no loop) when scale is not finite and positive or K has a non-finite entry.
bool JitteredCholesky(const Eigen::MatrixXd& K, double scale, const GpOptions& options,
                      Eigen::MatrixXd* A, double* jitter, int* attempts);

/// Outcome of a factorisation (Fit, SetKernel) or of adding one observation.
struct FactorReport {
  bool ok = true;             ///< the factor is valid and finite
  double jitter = 0.0;        ///< absolute jitter on the diagonal now in force (output units^2)
  int attempts = 0;           ///< factorisations tried (0 for a plain incremental add)
  bool refactorized = false;  ///< Add had to refactorise the whole matrix (jitter changed)
  std::string message;        ///< empty when ok and no jitter was needed
};

/// Posterior at M test inputs: mean M x P (output units), variance M (output units^2, latent;
/// empty when only the mean was asked for).
struct GpPrediction {
  Eigen::MatrixXd mean;
  Eigen::VectorXd variance;
};

/// What Predict computes: the mean costs O(N M (d + P)) given the cached alpha; the variance
/// adds one blocked triangular solve, O(N^2 M).
enum class PredictWhat { kMeanAndVariance, kMeanOnly };

/// sum_i a_i b_i over n values, added in an order fixed by n alone (four interleaved partial
/// sums, combined at the end), whatever the addresses of a and b: a posterior mean is then
/// the same number whichever buffer its kernel values sit in (Eigen's dot starts its packets
/// at the first aligned element, so its rounding depends on the address).
double FixedOrderDot(const double* a, const double* b, Eigen::Index n);

/// One kernel, P outputs sharing it (P = 1 for a plain GP), one factorisation.
class GaussianProcess {
 public:
  /// \param[in] num_outputs P >= 1. Throws std::invalid_argument (also for options that fail
  ///            IsValid).
  GaussianProcess(const Kernel& kernel, int num_outputs = 1, GpOptions options = {});

  /// Replaces the data and factorises. X is d x N (d = kernel().input_dim()), Y is N x P.
  FactorReport Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                   const Eigen::Ref<const Eigen::MatrixXd>& Y);
  /// Replaces the data and the hyperparameters (same rules as SetKernel) with one
  /// factorisation: the state of Fit(X, Y) followed by SetKernel(kernel), at half the cost.
  FactorReport Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                   const Eigen::Ref<const Eigen::MatrixXd>& Y, const Kernel& kernel);
  /// Appends one observation: x of size d (rad), y of size P. O(N^2).
  FactorReport Add(const Eigen::Ref<const Eigen::VectorXd>& x,
                   const Eigen::Ref<const Eigen::VectorXd>& y);
  /// New hyperparameters (same type, dimension and ARD flag): refactorises the data. The
  /// same hyperparameters as now change nothing (no refactorisation).
  FactorReport SetKernel(const Kernel& kernel);
  /// New targets Y (N x P) for the same N inputs, keeping the factor: beta = L^-1 Y, O(N^2 P)
  /// instead of O(N^3). Throws std::invalid_argument on a size mismatch and std::logic_error
  /// when the last factorisation failed.
  void SetTargets(const Eigen::Ref<const Eigen::MatrixXd>& Y);
  /// Allocates room for `capacity` observations (the factor alone is capacity^2 doubles), so
  /// that Adds up to it never reallocate; Add otherwise doubles the room when it is full.
  void Reserve(Eigen::Index capacity);

  /// Posterior at Xs (d x M), all M columns in one call (blocks of 2048: one kernel block, one
  /// GEMM with alpha, one blocked triangular solve for the variance). Throws
  /// std::logic_error if the last factorisation failed.
  GpPrediction Predict(const Eigen::Ref<const Eigen::MatrixXd>& Xs,
                       PredictWhat what = PredictWhat::kMeanAndVariance) const;
  /// -log p(Y | X, theta) summed over the P outputs (eq. MLL), with the jitter in force.
  double NegLogMarginalLikelihood() const;

  int size() const { return static_cast<int>(n_); }
  int input_dim() const { return kernel_.input_dim(); }
  int num_outputs() const { return static_cast<int>(Y_.cols()); }
  const Kernel& kernel() const { return kernel_; }
  const GpOptions& options() const { return options_; }
  bool ok() const { return ok_; }
  double jitter() const { return jitter_; }
  /// sn^2 + jitter: what is added to the diagonal of K(X, X).
  double diagonal_offset() const { return kernel_.noise_variance() + jitter_; }
  /// Incremented by every full factorisation (Fit, SetKernel, jitter refactorisation), so that
  /// caches built on L (PoolPosterior) know when to rebuild rather than extend.
  std::uint64_t factor_version() const { return factor_version_; }
  /// Incremented whenever beta changes other than by Add's new row (factorisations,
  /// SetTargets), so that caches of the posterior mean know to recompute it.
  std::uint64_t data_version() const { return data_version_; }

  /// Training inputs d x N, targets N x P, lower factor N x N, beta = L^-1 Y (N x P).
  Eigen::Ref<const Eigen::MatrixXd> inputs() const { return X_.leftCols(n_); }
  Eigen::Ref<const Eigen::MatrixXd> targets() const { return Y_.topRows(n_); }
  Eigen::Ref<const Eigen::MatrixXd> cholesky() const { return L_.topLeftCorner(n_, n_); }
  Eigen::Ref<const Eigen::MatrixXd> beta() const { return beta_.topRows(n_); }
  /// A^-1 Y (N x P): computed once per state of the data and hyperparameters (O(N^2 P)),
  /// then cached until the next Fit, Add or SetKernel. Safe to call from several threads.
  const Eigen::MatrixXd& Alpha() const;

 private:
  FactorReport Factorize();
  void InvalidateAlpha();
  void CheckSameKind(const Kernel& kernel) const;  // throws std::invalid_argument
  void SetData(const Eigen::Ref<const Eigen::MatrixXd>& X,
               const Eigen::Ref<const Eigen::MatrixXd>& Y);  // checks sizes, no factorisation

  // The alpha cache: filled on first use under the mutex (Predict is const and may be called
  // concurrently); a copied GP gets its own mutex and the same cached values.
  struct AlphaCache {
    Eigen::MatrixXd alpha;
    bool valid = false;
    std::mutex mutex;
    AlphaCache() = default;
    AlphaCache(const AlphaCache& o) : alpha(o.alpha), valid(o.valid) {}
    AlphaCache& operator=(const AlphaCache& o) {
      alpha = o.alpha;
      valid = o.valid;
      return *this;
    }
  };

  Kernel kernel_;
  GpOptions options_;
  Eigen::Index n_ = 0;
  Eigen::MatrixXd X_;     // d x capacity
  Eigen::MatrixXd Y_;     // capacity x P
  Eigen::MatrixXd L_;     // capacity x capacity, top-left n x n lower triangle valid
  Eigen::MatrixXd beta_;  // capacity x P
  double jitter_ = 0.0;
  bool ok_ = true;
  std::uint64_t factor_version_ = 0;
  std::uint64_t data_version_ = 0;
  mutable AlphaCache alpha_cache_;
};

}  // namespace twincal::calib
