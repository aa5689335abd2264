// SPDX-License-Identifier: MIT
// GP hyperparameters by type-II maximum likelihood: L-BFGS-B on the negative log marginal
// likelihood (the paper's eq. MLL and problem MLLParam) in log space, within bounds.
//
// For one kernel shared by P outputs (columns of Y, N x P) with A = K + (sn^2 + jitter) I:
//
//   NLML(theta) = sum_p [ 1/2 y_p^T A^-1 y_p ] + P/2 log|A| + P N/2 log(2 pi)
//   dNLML/dtheta_j = -1/2 tr( (alpha alpha^T - P A^-1) dA/dtheta_j ),  alpha = A^-1 Y
//
// computed from one Cholesky factor in O(N^3) plus O(N^2 d) for the gradient contraction
// (Kernel::ContractGramGradients). The minimiser (LBFGS++ LBFGSBSolver) is started from the
// current hyperparameters (the warm start: a refit after a few new points converges in a few
// iterations) and from num_starts - 1 further points drawn uniformly in the log bounds with a
// std::mt19937_64 seeded by seed and the group index, so results do not depend on threads.
// The best start wins. Line-search failures are results (the best point seen is kept).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "twincal/calib/gaussian_process.h"
#include "twincal/calib/kernel.h"
#include "twincal/calib/multi_output_gp.h"

namespace twincal::calib {

/// Value (and gradient wrt the log-hyperparameters) of the NLML.
struct NlmlEvaluation {
  bool ok = false;           ///< false when the factorisation failed even with jitter
  double value = 0.0;        ///< NLML (nats)
  Eigen::VectorXd gradient;  ///< size kernel.num_params(), empty unless requested
  double jitter = 0.0;       ///< jitter that was needed (absolute)
};

/// Buffers EvaluateNlml reuses between calls with the same N: an optimiser's evaluations then
/// allocate no N x N matrix (each fresh one cost page faults on first touch). One per thread.
struct NlmlWorkspace {
  Eigen::MatrixXd gram;    ///< lower triangle: K + sn^2 I
  Eigen::MatrixXd factor;  ///< lower triangle: L, then A^-1, then W
  Eigen::MatrixXd alpha;   ///< A^-1 Y
};

/// X: d x N (rad), Y: N x P targets. Throws std::invalid_argument on size mismatches.
/// Cost per call at N = 600 (one output): the Gram matrix's lower triangle, dpotrf, the
/// inverse (InverseFromCholeskyInPlace) and one pass over the pairs for the gradient.
NlmlEvaluation EvaluateNlml(const Kernel& kernel, const Eigen::Ref<const Eigen::MatrixXd>& X,
                            const Eigen::Ref<const Eigen::MatrixXd>& Y, bool with_gradient,
                            const GpOptions& options = {}, NlmlWorkspace* workspace = nullptr);

/// Box bounds in natural units: lengthscales in the input unit (rad), standard deviations in
/// the unit the targets are given in (normalised units inside MultiOutputGp).
struct HyperparameterBounds {
  double lengthscale_min = 1e-2;
  double lengthscale_max = 1e2;
  double signal_std_min = 1e-3;
  double signal_std_max = 1e2;
  double noise_std_min = 1e-5;
  double noise_std_max = 1.0;
};

struct HyperparameterFitOptions {
  int num_starts = 4;                ///< >= 1; the first start is the current hyperparameters
  std::uint64_t seed = 1;            ///< seeds the random starts
  int max_iterations = 200;          ///< per start
  double gradient_tolerance = 1e-4;  ///< on the projected gradient (absolute, nats)
  double relative_decrease = 1e-7;   ///< stop when NLML decreases less than this (relative)
  int num_threads = 2;  ///< groups fitted, then refactorised, in parallel (MultiOutputGp overload)
  /// Coarse-to-fine starts (>= 0; 0: off). With N >= 3 coarse_rows data points, every start
  /// is first minimised on the coarse_rows evenly strided points StridedRows(N, coarse_rows)
  /// (each evaluation (N / coarse_rows)^3 times cheaper), and each start's coarse optimum is
  /// then the start of a minimisation on all N points. The random starts then explore at the
  /// coarse cost and the full data only polishes; the result is one of the full data's
  /// optima, not always the one the starts would find on the full data alone.
  int coarse_rows = 0;
  HyperparameterBounds bounds;
  GpOptions gp;
  /// Returns false and fills error when a value is out of range.
  bool IsValid(std::string* error) const;
};

struct HyperparameterFitResult {
  Kernel kernel;              ///< with the best hyperparameters found
  bool ok = false;            ///< at least one start produced a finite NLML
  double nlml = 0.0;          ///< at the best hyperparameters
  double initial_nlml = 0.0;  ///< at the first start (warm start)
  int best_start = -1;
  int iterations = 0;     ///< summed over starts
  int evaluations = 0;    ///< NLML evaluations, summed over starts
  int failed_starts = 0;  ///< starts whose line search failed (their best point still counts)
  std::string message;
  int coarse_evaluations = 0;  ///< NLML evaluations on the coarse points (coarse_rows), summed
};

/// One kernel fitted to X (d x N), Y (N x P). Throws std::invalid_argument on bad options/sizes.
HyperparameterFitResult FitHyperparameters(const Kernel& initial,
                                           const Eigen::Ref<const Eigen::MatrixXd>& X,
                                           const Eigen::Ref<const Eigen::MatrixXd>& Y,
                                           const HyperparameterFitOptions& options,
                                           std::uint64_t stream = 0);

/// Fits every group of gp on its normalised data (groups in parallel on num_threads
/// std::threads), each starting from its current kernel, and leaves gp unchanged. Returns one
/// result per group. With `which` (size num_groups()), only the groups marked are fitted; the
/// others' results hold their current kernel (ok, no evaluations).
std::vector<HyperparameterFitResult> FitGroupHyperparameters(
    const MultiOutputGp& gp, const HyperparameterFitOptions& options,
    const std::vector<bool>& which = {});

/// FitGroupHyperparameters, then installs the kernels (one refactorisation per group whose
/// kernel changed). Returns one result per group; report receives the refactorisation
/// outcome when non-null.
std::vector<HyperparameterFitResult> FitHyperparameters(MultiOutputGp& gp,
                                                        const HyperparameterFitOptions& options,
                                                        FactorReport* report = nullptr,
                                                        const std::vector<bool>& which = {});

}  // namespace twincal::calib
