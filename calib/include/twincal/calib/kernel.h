// SPDX-License-Identifier: MIT
// Stationary covariance functions over joint space with gradients in log-hyperparameters.
//
// Inputs are joint configurations stored as columns: a matrix X of size d x N holds N
// configurations q (rad, or m for prismatic joints) of dimension d. With per-dimension
// lengthscales l_k (same unit as q_k) the scaled squared distance is
//
//   r2(x, x') = sum_k (x_k - x'_k)^2 / l_k^2        (ARD; isotropic: one l for every k)
//
// and the kernels (the paper's SE kernel, eq. SEK, and Matern 5/2) are
//
//   SE:         k(x, x') = sf^2 exp(-r2 / 2)
//   Matern 5/2: k(x, x') = sf^2 (1 + s + s^2 / 3) exp(-s),  s = sqrt(5 r2)
//
// plus sn^2 delta_ij on the Gram matrix of the training set, where delta_ij is 1 for the same
// observation index (not for equal inputs: two measurements at one configuration are two noisy
// observations). sf (signal standard deviation) and sn (noise standard deviation) are in the
// unit of the modelled output (m or rad, or normalised units when the outputs are normalised).
//
// Hyperparameters live in log space, theta = [log l_1 .. log l_L, log sf, log sn] with L = d
// (ARD) or 1 (isotropic), because they are positive scales and the marginal likelihood is far
// better conditioned in log coordinates. Every gradient is with respect to theta:
//   dk/dlog l_k = sf^2 h(r2) (x_k - x'_k)^2 / l_k^2,  h = exp(-r2/2) (SE),
//                                                     h = 5/3 (1 + s) exp(-s) (Matern 5/2);
//   dk/dlog sf = 2 k;  dK_ij/dlog sn = 2 sn^2 delta_ij.
#pragma once

#include <Eigen/Core>

namespace twincal::calib {

enum class KernelType { kSquaredExponential, kMatern52 };

/// A stationary kernel with its hyperparameters. Cheap to copy (a few small vectors).
class Kernel {
 public:
  /// \param[in] type Covariance family.
  /// \param[in] input_dim d, the number of joints (>= 1).
  /// \param[in] ard One lengthscale per input dimension (true) or one shared (false).
  /// Defaults: l = 1 rad, sf = 1, sn = 0.1 (output units). Throws std::invalid_argument.
  Kernel(KernelType type, int input_dim, bool ard);

  static Kernel SquaredExponential(int input_dim, bool ard = false) {
    return Kernel(KernelType::kSquaredExponential, input_dim, ard);
  }
  static Kernel Matern52(int input_dim, bool ard = false) {
    return Kernel(KernelType::kMatern52, input_dim, ard);
  }

  KernelType type() const { return type_; }
  int input_dim() const { return input_dim_; }
  bool ard() const { return ard_; }
  /// L: d (ARD) or 1.
  int num_lengthscales() const { return ard_ ? input_dim_ : 1; }
  /// L + 2.
  int num_params() const { return num_lengthscales() + 2; }
  int signal_index() const { return num_lengthscales(); }
  int noise_index() const { return num_lengthscales() + 1; }

  /// theta = [log l_1 .. log l_L, log sf, log sn] (size num_params()).
  const Eigen::VectorXd& log_params() const { return log_params_; }
  /// Throws std::invalid_argument on a wrong size or a non-finite entry.
  void set_log_params(const Eigen::VectorXd& theta);

  /// Lengthscale for input dimension k (0 <= k < d), in the unit of q_k.
  double lengthscale(int k) const;
  double signal_variance() const { return signal_variance_; }
  double noise_variance() const { return noise_variance_; }
  /// Sets every lengthscale to l (> 0), or one per dimension (ARD only, size d).
  void SetLengthscale(double l);
  void SetLengthscales(const Eigen::VectorXd& l);
  void SetSignalStd(double sf);
  void SetNoiseStd(double sn);

  /// k(a, b) without the noise term; a, b of size d.
  double Eval(const Eigen::Ref<const Eigen::VectorXd>& a,
              const Eigen::Ref<const Eigen::VectorXd>& b) const;
  /// Cross-covariance K(A, B), Na x Nb, without noise; A is d x Na, B is d x Nb.
  Eigen::MatrixXd Cross(const Eigen::Ref<const Eigen::MatrixXd>& A,
                        const Eigen::Ref<const Eigen::MatrixXd>& B) const;
  /// As Cross, written into out (resized by the caller to Na x Nb).
  void CrossInto(const Eigen::Ref<const Eigen::MatrixXd>& A,
                 const Eigen::Ref<const Eigen::MatrixXd>& B, Eigen::Ref<Eigen::MatrixXd> out) const;
  /// K(X, X) + sn^2 I, N x N, for the training inputs X (d x N).
  Eigen::MatrixXd Gram(const Eigen::Ref<const Eigen::MatrixXd>& X) const;
  /// The lower triangle (diagonal included) of Gram(X) written into *K, which is resized to
  /// N x N when its size differs (its strict upper triangle is then zeroed; otherwise it is
  /// left as it was). Values agree with Gram(X)'s to a few ulp (the exponential is a
  /// vectorised polynomial, 2.4x faster than Eigen's on SSE2 builds; r2 > 1416 gives
  /// sf^2 exp(-708) instead of 0). For the marginal likelihood's inner loop: no allocation
  /// when *K already has the size. The GP's own factor uses Gram.
  void GramLowerInto(const Eigen::Ref<const Eigen::MatrixXd>& X, Eigen::MatrixXd* K) const;
  /// dGram/dtheta_p, N x N (0 <= p < num_params()).
  Eigen::MatrixXd GramGradient(const Eigen::Ref<const Eigen::MatrixXd>& X, int p) const;
  /// g_p = sum_ij W_ij dGram_ij/dtheta_p for every p, in O(N^2 d) without forming the
  /// derivative matrices, for W symmetric N x N (what the marginal-likelihood gradient needs).
  /// Only W's lower triangle is read (the derivatives are symmetric, so half the pairs do).
  /// gram, when given, is this kernel's Gram(X) (N x N, only its strict lower triangle is
  /// read): the kernel values are taken from it instead of evaluated again, which for the
  /// squared exponential leaves no exp to compute (dk/dlog l_k = k D_k). The result equals the
  /// one without gram to rounding.
  Eigen::VectorXd ContractGramGradients(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                        const Eigen::Ref<const Eigen::MatrixXd>& W,
                                        const Eigen::MatrixXd* gram = nullptr) const;

 private:
  void CheckInputs(const Eigen::Ref<const Eigen::MatrixXd>& A, const char* what) const;
  void Refresh();

  KernelType type_;
  int input_dim_;
  bool ard_;
  Eigen::VectorXd log_params_;
  Eigen::VectorXd inv_lengthscales_;  // size d, even when isotropic
  double signal_variance_ = 1.0;
  double noise_variance_ = 0.01;
};

}  // namespace twincal::calib
