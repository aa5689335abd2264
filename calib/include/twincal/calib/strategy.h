// SPDX-License-Identifier: MIT
// Pose-selection strategies behind one interface: GP-UCB (the paper's Algorithm 1), Expected
// Improvement, random, D-optimal design, batch GP-BUCB, and integrated variance reduction
// (ivr: integrated_variance.h, over a reference set chosen by IvrOptions).
//
// Every strategy picks indices into the safe candidate pool (candidate_pool.h; refined
// candidates, candidate_refinement.h, are checked the same way), so no strategy can propose
// an unsafe or out-of-limit pose; an index is never picked twice.
//
// GP-UCB utility (the paper's eq. utilitymod), summed over the P outputs:
//   V_t(x) = sum_i  m_i(x) / s_i + beta_t^1/2 sigma_i(x) / s_i,
// where s_i is output i's normalisation scale (so that metres and radians add) and m_i is
//   UcbMeanTerm::kAbsolute (default): |mu_i(x)|: a large residual of either sign is worth
//     measuring; the residual's sign carries no information about where the model is wrong;
//   UcbMeanTerm::kLiteral: mu_i(x), the paper's literal form (favours positive residuals);
//   UcbMeanTerm::kNone: 0, pure uncertainty sampling.
// beta_t follows the paper's eq. (beta) (Srinivas et al. 2009, Theorem 2):
//   beta_t = 2 log(t^2 2 pi^2 / (3 delta)) + 2 d log(t^2 d a b r sqrt(log(4 d / delta))),
// with d the number of joints, times `beta_scale`.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "twincal/calib/integrated_variance.h"
#include "twincal/calib/pool_posterior.h"
#include "twincal/calib/residual_model.h"

namespace twincal::calib {

class ParametricPosterior;

struct BetaSchedule {
  double delta = 0.1;  ///< confidence parameter, (0, 1)
  double a = 1.0;      ///< Srinivas et al.'s Lipschitz-tail constants
  double b = 1.0;
  double r = 0.0;      ///< input-domain side length; 0: the largest joint range of the pool
  double scale = 1.0;  ///< multiplies beta_t
  /// beta_t for iteration t >= 1 and input dimension d, with domain side r_domain when r = 0.
  double operator()(int t, int d, double r_domain) const;
  /// delta in (0, 1), a > 0, b > 0, r >= 0, scale >= 0; else false with *why.
  bool IsValid(std::string* why) const;
};

enum class UcbMeanTerm { kAbsolute, kLiteral, kNone };

/// What a strategy sees when choosing.
struct SelectionContext {
  const ResidualModel* model = nullptr;      ///< the residual model (may be empty, size 0)
  const PoolPosterior* posterior = nullptr;  ///< pool posterior (null while the model is empty)
  const Eigen::MatrixXd* pool = nullptr;     ///< n x M candidates
  const std::vector<bool>* taken = nullptr;  ///< size M, candidates already measured
  int t = 1;                                 ///< iteration (1-based)
  double domain_side = 1.0;                  ///< largest joint range of the pool (rad)
  /// M x P: the parametric part's predictive variance at each candidate (output units^2,
  /// parametric_posterior.h), added to the GP's by gp-ucb and ei; null: the GP's alone.
  const Eigen::MatrixXd* extra_variance = nullptr;
  /// The parametric part's posterior (with extra_variance): ivr adds its integrated
  /// reduction over the reference set to the GP's; null: the GP's alone.
  const ParametricPosterior* parametric = nullptr;
  /// With `parametric`: the model predicts with the parametric part alone (model: parametric),
  /// so the GP's variance and its reduction do not count (ivr).
  bool parametric_only = false;
  /// With `parametric`: the sensor's noise variance per output of `parametric` (output
  /// units^2; 0 or empty: unknown, the GP's noise estimate stands in). ivr scores a
  /// parametric model in it, and its batches fantasise measurements with it.
  Eigen::VectorXd noise_variance;
};

class Strategy {
 public:
  virtual ~Strategy() = default;
  virtual std::string name() const = 0;
  /// Up to k distinct untaken candidate indices, best first.
  virtual std::vector<int> Select(const SelectionContext& ctx, int k) = 0;
  /// True if the strategy ranks candidates by a pointwise acquisition (gp-ucb, batch-ucb:
  /// the GP-UCB score; ei: expected improvement), which pool refinement needs.
  virtual bool has_acquisition() const { return false; }
  /// True if Select(ctx, k) with k > 1 picks a batch the strategy designed as one (batch-ucb,
  /// ivr: conditioned picks; random: k distinct draws). The others pick one pose per round.
  virtual bool supports_batches() const { return false; }
  /// The acquisition of every candidate of ctx.pool (size M, larger is better, unitless),
  /// or nullopt when the strategy has none or the model has no data yet. Does not change
  /// the strategy's state (its random stream).
  virtual std::optional<Eigen::VectorXd> Acquisition(const SelectionContext& ctx) const;
};

/// The reference set of `ivr`: where the integrated variance is measured.
struct IvrOptions {
  /// R: reference configurations drawn (from the pool or the box), 1..65536. The strategy
  /// keeps R x M doubles per factor group (integrated_variance.h); 256 to 1024 is ample.
  int reference_size = 256;
  /// d x R reference configurations given by the user (rad); empty: drawn.
  Eigen::MatrixXd reference;
  /// d x 2 joint box [min, max] (rad): R configurations drawn uniformly in it (seeded by the
  /// strategy seed); empty: R distinct candidates of the initial pool (a sample of the safe
  /// pool box, the distribution of the hold-out set's random part).
  Eigen::MatrixXd box;
  /// Extra covariance added to the GP's (the parametric part's, later); empty: none.
  ExtraCovarianceFn extra_covariance;
  /// reference_size in [1, 65536], a finite reference, a box of two columns with min <= max;
  /// else false with *why (the sizes against the pool are checked by IvrReferenceSet).
  bool IsValid(std::string* why) const;
};

struct StrategyOptions {
  std::string name = "gp-ucb";  ///< gp-ucb | ei | random | d-optimal | batch-ucb | ivr
  std::uint64_t seed = 1;
  BetaSchedule beta;
  UcbMeanTerm mean_term = UcbMeanTerm::kAbsolute;
  double ei_xi = 0.01;         ///< EI exploration margin (normalised units)
  int d_optimal_initial = 10;  ///< random poses before the D-optimal exchange starts
  bool d_optimal_dh = true;    ///< D-optimal over DH parameters when the model has a table
  IvrOptions ivr;
  /// ei_xi >= 0, d_optimal_initial >= 0, beta and ivr valid; else false with *why. The name
  /// is MakeStrategy's to check (StrategyNames).
  bool IsValid(std::string* why) const;
};

/// The strategies' names, for validation messages.
const std::vector<std::string>& StrategyNames();

/// True for the strategies that have an acquisition (Strategy::has_acquisition): those
/// that pool refinement (PoolRefinementOptions) works with. Throws std::invalid_argument
/// for an unknown name.
bool StrategyHasAcquisition(const std::string& name);

/// True for the strategies that choose batches (Strategy::supports_batches): those that
/// CalibratorOptions::batch_size > 1 works with. Throws std::invalid_argument for an unknown
/// name.
bool StrategySupportsBatches(const std::string& name);

/// A capability a strategy reports about itself (&Strategy::has_acquisition, ...).
using StrategyCapability = bool (Strategy::*)() const;
/// The strategies that have `capability`, in StrategyNames order, for messages:
/// "gp-ucb, ei, batch-ucb or ivr".
std::string StrategiesWith(StrategyCapability capability);

/// Makes a strategy; throws std::invalid_argument for an unknown name.
std::unique_ptr<Strategy> MakeStrategy(const StrategyOptions& options);

/// GP-UCB scores of every candidate (size M), for inspection and tests.
Eigen::VectorXd UcbScores(const SelectionContext& ctx, const BetaSchedule& beta,
                          UcbMeanTerm mean_term);
/// Expected-improvement scores of every candidate (size M, summed over the outputs in
/// normalised units), with exploration margin xi; needs a model with data.
Eigen::VectorXd EiScores(const SelectionContext& ctx, double xi);
/// The reference set (d x R, rad) `ivr` uses for a pool (d x M): options.ivr.reference, or R
/// draws in options.ivr.box, or R distinct pool candidates; seeded by options.seed.
Eigen::MatrixXd IvrReferenceSet(const StrategyOptions& options, const Eigen::MatrixXd& pool);

}  // namespace twincal::calib
