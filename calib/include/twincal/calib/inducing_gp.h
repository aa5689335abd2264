// SPDX-License-Identifier: MIT
// Inducing-point (sparse) GP regression for logs longer than an exact GP should hold: the
// deterministic training conditional (DTC, also "projected process"; Seeger, Williams and
// Lawrence 2003; Quinonero-Candela and Rasmussen 2005), whose predictive mean and variance
// are also those of Titsias' (2009) variational approximation (VFE) at fixed inducing inputs.
//
// Sizes and units: training inputs X (d x N, one joint configuration q per column, rad or m),
// targets Y (N x P, P outputs sharing the kernel, output units), inducing inputs Z (d x m, m
// of X's columns: InducingRows), test inputs X* (d x M). The kernel has signal variance sf^2
// and noise variance sn^2 (output units^2); K_mm = K(Z, Z), K_mn = K(Z, X) = K_nm^T,
// k_m* = K(Z, x*), all without the noise term.
//
// DTC replaces the prior covariance of the N training values by Q_nn = K_nm K_mm^-1 K_mn
// (rank m). The posterior at x*:
//   Sigma    = (K_mm + sn^-2 K_mn K_nm)^-1                                m x m
//   mean(x*) = sn^-2 k_*m Sigma K_mn Y                                    1 x P
//   var(x*)  = k(x*, x*) - k_*m K_mm^-1 k_m* + k_*m Sigma k_m*            latent (no sn^2)
// computed without inverting K_mm (O(N m^2 + m^3) to fit, O(m (d + P)) per mean, O(m^2) per
// variance):
//   K_mm + jitter I = L_m L_m^T       jitter escalated as in JitteredCholesky (GpOptions),
//                                     relative to sf^2
//   B = L_m^-1 K_mn                   m x N, formed 2048 columns at a time (never whole)
//   A = I + B B^T / sn^2 = L_a L_a^T  eigenvalues >= 1
//   c = L_a^-1 B Y / sn^2             m x P
//   v* = L_m^-1 k_m*,  w* = L_a^-1 v*
//   mean(x*) = w*^T c = k_*m alpha,   alpha = L_m^-T L_a^-T c    (m x P, kept)
//   var(x*)  = sf^2 - |v*|^2 + |w*|^2
// With Z = X (m = N) and no jitter this is the exact GP (gaussian_process.h): Q_nn = K_nn,
// Sigma = sn^2 K^-1 (K + sn^2 I)^-1, so mean = K_*n (K + sn^2 I)^-1 Y and
// var = k** - K_*n (K + sn^2 I)^-1 K_n* (calib_inducing_gp_test checks both).
// Memory: 3 m^2 + m (2048 + P) doubles while fitting, 2 m^2 + m (d + P) kept.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "twincal/calib/gaussian_process.h"
#include "twincal/calib/kernel.h"
#include "twincal/calib/multi_output_gp.h"

namespace twincal::calib {

/// The residual GP a model is fitted with: exact (gaussian_process.h; the online loop's and
/// the default) or inducing points (this file; offline fits of long logs only).
enum class GpApproximation { kExact, kInducing };
/// "exact" or "inducing".
const char* ToString(GpApproximation approximation);
/// From ToString's names; false (and *out untouched) for anything else.
bool ParseGpApproximation(const std::string& name, GpApproximation* out);

/// How the m inducing rows are chosen among the N rows of the log: evenly strided
/// (StridedRows; the default) or greedily by pivoted Cholesky of the kernel matrix
/// (pivoted_cholesky.h: each the row worst represented by those before it).
enum class InducingSelection { kStrided, kPivotedCholesky };
/// "strided" or "pivoted-cholesky".
const char* ToString(InducingSelection selection);
/// From ToString's names; false (and *out untouched) for anything else.
bool ParseInducingSelection(const std::string& name, InducingSelection* out);

/// `count` of the rows 0 .. n-1, evenly strided: row i * n / count for i < count (every row
/// when count >= n), ascending. A recorded trajectory stays covered end to end. The rows of
/// the hyperparameter fit subset (ResidualModelOptions::fit_max_rows) and the inducing inputs.
std::vector<int> StridedRows(int n, int count);

/// One kernel, P outputs sharing it, m inducing inputs: the DTC posterior above.
class InducingGp {
 public:
  /// \param[in] num_outputs P >= 1. Throws std::invalid_argument (also for options that fail
  ///            IsValid).
  InducingGp(const Kernel& kernel, int num_outputs = 1, GpOptions options = {});

  /// Fits to X (d x N), Y (N x P) with inducing inputs Z (d x m, 1 <= m) and `kernel` (same
  /// type, dimension and ARD flag as the constructor's). O(N m^2 + m^3). A failed factorisation
  /// (K_mm beyond the jitter policy, or A) leaves ok() false and the message in the report.
  FactorReport Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                   const Eigen::Ref<const Eigen::MatrixXd>& Y,
                   const Eigen::Ref<const Eigen::MatrixXd>& Z, const Kernel& kernel);
  /// Posterior at Xs (d x M), blocks of 2048 columns: mean M x P (output units), variance M
  /// (latent, output units^2; empty with kMeanOnly). Throws std::logic_error after a failed
  /// fit, std::invalid_argument for a wrong row count.
  GpPrediction Predict(const Eigen::Ref<const Eigen::MatrixXd>& Xs,
                       PredictWhat what = PredictWhat::kMeanAndVariance) const;

  int size() const { return n_; }                                   ///< N
  int num_inducing() const { return static_cast<int>(Z_.cols()); }  ///< m
  int num_outputs() const { return num_outputs_; }
  const Kernel& kernel() const { return kernel_; }
  bool ok() const { return ok_; }
  double jitter() const { return jitter_; }  ///< on K_mm's diagonal (output units^2)
  /// alpha = L_m^-T L_a^-T c (m x P): mean(x*) = K(x*, Z) alpha.
  const Eigen::MatrixXd& alpha() const { return alpha_; }

 private:
  Kernel kernel_;
  GpOptions options_;
  int num_outputs_;
  int n_ = 0;
  Eigen::MatrixXd Z_;   // d x m
  Eigen::MatrixXd Lm_;  // m x m, lower triangle: chol(K_mm + jitter I)
  Eigen::MatrixXd La_;  // m x m, lower triangle: chol(I + B B^T / sn^2)
  Eigen::MatrixXd alpha_;
  double jitter_ = 0.0;
  bool ok_ = false;
};

/// MultiOutputGp's layout (P groups of one output, or one shared group; the same output
/// normalisation) with an InducingGp per group: all on the same strided rows, or each group
/// on the rows the pivoted Cholesky of its own kernel picks (the criterion K - Q depends on
/// the group's lengthscales).
class InducingMultiOutputGp {
 public:
  /// As MultiOutputGp's constructor.
  InducingMultiOutputGp(const Kernel& prototype, int num_outputs, MultiOutputGpOptions options);

  /// X (d x N), Y (N x P, output units), one kernel per group, inducing inputs the columns
  /// StridedRows(N, num_inducing) of X (num_inducing >= 1), or with kPivotedCholesky the
  /// columns PivotedCholeskyRows(kernels[g], X, num_inducing) for group g (O(N m^2) more).
  /// Sets the normaliser. The groups are fitted on up to num_threads std::threads (the same
  /// result for any count).
  FactorReport Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                   const Eigen::Ref<const Eigen::MatrixXd>& Y, const std::vector<Kernel>& kernels,
                   int num_inducing, int num_threads = 1,
                   InducingSelection selection = InducingSelection::kStrided);
  /// Posterior at Xs (d x M) in output units, as MultiOutputGp::Predict.
  MultiOutputPrediction Predict(const Eigen::Ref<const Eigen::MatrixXd>& Xs,
                                PredictWhat what = PredictWhat::kMeanAndVariance) const;

  int num_outputs() const { return num_outputs_; }
  int num_groups() const { return static_cast<int>(groups_.size()); }
  const InducingGp& group(int g) const { return groups_.at(g); }
  const OutputNormalizer& normalizer() const { return normalizer_; }
  int size() const { return groups_.front().size(); }

 private:
  int num_outputs_;
  MultiOutputGpOptions options_;
  OutputNormalizer normalizer_;
  std::vector<InducingGp> groups_;
};

}  // namespace twincal::calib
