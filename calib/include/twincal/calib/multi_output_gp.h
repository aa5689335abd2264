// SPDX-License-Identifier: MIT
// Several GP outputs on shared inputs: the 6 or 7 components of the kinematic residual.
//
// The paper (section III-A, eq. RP4KC) models each residual component (tool position in m,
// orientation in rad or as quaternion components) by its own single-output GP over the joint
// angles q. By default every output keeps its own hyperparameters and so its own Cholesky
// factor (P groups of one output). With shared_kernel, one kernel serves every output and one
// factorisation (one group of P outputs) does for all, which divides the factorisation and the
// candidate-pool cache by P.
//
// Output normalisation: each output is shifted by its training mean and divided by its
// training standard deviation, so that one set of hyperparameter bounds (in normalised units)
// suits residuals of any scale. The normalisation is frozen between Fit calls: Add maps new
// targets with the same affine map. Predictions are returned in output units.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "twincal/calib/gaussian_process.h"
#include "twincal/calib/kernel.h"

namespace twincal::calib {

/// Per-output affine map y_normalised = (y - mean) / scale.
struct OutputNormalizer {
  Eigen::VectorXd mean;   ///< size P, output units
  Eigen::VectorXd scale;  ///< size P, output units, > 0

  /// Identity map for P outputs.
  static OutputNormalizer Identity(int num_outputs);
  /// From training targets Y (N x P): column means and standard deviations (a constant
  /// column, or N < 2, keeps scale 1).
  static OutputNormalizer FromData(const Eigen::Ref<const Eigen::MatrixXd>& Y);
  Eigen::MatrixXd Apply(const Eigen::Ref<const Eigen::MatrixXd>& Y) const;  ///< rows N x P
};

struct MultiOutputGpOptions {
  bool shared_kernel = false;     ///< one kernel and one factorisation for every output
  bool normalize_outputs = true;  ///< see the file comment
  GpOptions gp;

  /// gp.IsValid; *why = "MultiOutputGpOptions: GpOptions: ..." otherwise.
  bool IsValid(std::string* why) const;
};

/// Posterior of every output at M inputs: mean and latent variance, both M x P, output units
/// (variance empty when only the mean was asked for).
struct MultiOutputPrediction {
  Eigen::MatrixXd mean;
  Eigen::MatrixXd variance;
};

/// Writes group g's prediction p (normalised units) into *out (output units, sized M x P by
/// the caller; variance only when p has one): the group's columns are output g, or every
/// output with a shared kernel.
void StoreGroupPrediction(const OutputNormalizer& normalizer, bool shared_kernel, int g,
                          const GpPrediction& p, MultiOutputPrediction* out);

class MultiOutputGp {
 public:
  /// \param[in] prototype Kernel copied to every group (its hyperparameters in normalised
  ///            units when normalize_outputs); input_dim d is taken from it.
  /// \param[in] num_outputs P >= 1 (6 or 7 for pose residuals).
  /// Throws std::invalid_argument for P < 1 or options that fail IsValid.
  MultiOutputGp(const Kernel& prototype, int num_outputs, MultiOutputGpOptions options = {});

  /// X: d x N joint configurations (rad); Y: N x P targets (m or rad). Sets the normaliser.
  FactorReport Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                   const Eigen::Ref<const Eigen::MatrixXd>& Y);
  /// Fit and SetKernels in one factorisation per group (kernels: one per group), the groups
  /// on up to num_threads threads (each O(N^3 / 3); the result does not depend on the count).
  FactorReport Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                   const Eigen::Ref<const Eigen::MatrixXd>& Y, const std::vector<Kernel>& kernels,
                   int num_threads = 1);
  /// One observation: x size d, y size P. O(N^2) per group, the groups on up to num_threads
  /// threads (the result does not depend on the count; worth it from a few hundred
  /// observations, where one group's append takes longer than starting a thread).
  FactorReport Add(const Eigen::Ref<const Eigen::VectorXd>& x,
                   const Eigen::Ref<const Eigen::VectorXd>& y, int num_threads = 1);
  /// Room for `capacity` observations in every group (GaussianProcess::Reserve).
  void Reserve(Eigen::Index capacity);
  /// Posterior at Xs (d x M), every column in one batched call per group.
  MultiOutputPrediction Predict(const Eigen::Ref<const Eigen::MatrixXd>& Xs,
                                PredictWhat what = PredictWhat::kMeanAndVariance) const;

  /// New targets Y (N x P, output units) for the same N inputs: a fresh normaliser as Fit
  /// sets, every group's factor kept (GaussianProcess::SetTargets), O(N^2 P).
  void SetTargets(const Eigen::Ref<const Eigen::MatrixXd>& Y);
  /// New hyperparameters, one kernel per group (size num_groups()); refactorises the groups
  /// whose hyperparameters changed, on up to num_threads threads.
  FactorReport SetKernels(const std::vector<Kernel>& kernels, int num_threads = 1);

  int num_outputs() const { return num_outputs_; }
  int input_dim() const { return groups_.front().input_dim(); }
  int size() const { return groups_.front().size(); }
  bool shared_kernel() const { return options_.shared_kernel; }
  /// P groups (one output each) or one group of P outputs.
  int num_groups() const { return static_cast<int>(groups_.size()); }
  const GaussianProcess& group(int g) const { return groups_.at(g); }
  /// Group of output o and its column in that group.
  int group_of(int o) const { return options_.shared_kernel ? 0 : o; }
  int column_of(int o) const { return options_.shared_kernel ? o : 0; }
  const Kernel& kernel(int o) const { return groups_.at(group_of(o)).kernel(); }
  const OutputNormalizer& normalizer() const { return normalizer_; }
  const MultiOutputGpOptions& options() const { return options_; }
  /// Normalised targets N x P (what the groups are fitted to).
  Eigen::MatrixXd NormalizedTargets() const;
  /// Sum over groups of GaussianProcess::factor_version(): changes on any refactorisation.
  std::uint64_t factor_version() const;

 /// One report for several groups: ok if every one is, the largest jitter, the attempts
  /// summed, the messages prefixed with "group g: ".
  static FactorReport Merge(const std::vector<FactorReport>& reports);

 private:

  int num_outputs_;
  MultiOutputGpOptions options_;
  OutputNormalizer normalizer_;
  std::vector<GaussianProcess> groups_;
};

}  // namespace twincal::calib
