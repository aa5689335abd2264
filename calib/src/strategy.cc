// SPDX-License-Identifier: MIT
#include "twincal/calib/strategy.h"

#include "twincal/calib/parametric_posterior.h"
#include "twincal/kinematics/check.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace twincal::calib {
namespace {

// Untaken candidate with the largest score, or -1.
int ArgMaxUntaken(const Eigen::VectorXd& score, const std::vector<bool>& taken,
                  const std::vector<int>& also_taken) {
  int best = -1;
  double best_score = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < score.size(); ++i) {
    if (taken[i] || std::find(also_taken.begin(), also_taken.end(), i) != also_taken.end()) {
      continue;
    }
    if (score[i] > best_score || best < 0) {
      best = i;
      best_score = score[i];
    }
  }
  return best;
}

// The k best untaken candidates, best first.
std::vector<int> TopUntaken(const Eigen::VectorXd& score, const std::vector<bool>& taken, int k) {
  std::vector<int> out;
  for (int step = 0; step < k; ++step) {
    const int i = ArgMaxUntaken(score, taken, out);
    if (i < 0) break;
    out.push_back(i);
  }
  return out;
}

std::vector<int> RandomUntaken(const std::vector<bool>& taken, int k, std::mt19937_64* rng) {
  std::vector<int> free;
  for (int i = 0; i < static_cast<int>(taken.size()); ++i) {
    if (!taken[i]) free.push_back(i);
  }
  std::vector<int> out;
  for (int s = 0; s < k && !free.empty(); ++s) {
    const size_t j = std::uniform_int_distribution<size_t>(0, free.size() - 1)(*rng);
    out.push_back(free[j]);
    free[j] = free.back();
    free.pop_back();
  }
  return out;
}

bool HasData(const SelectionContext& ctx) {
  return ctx.model != nullptr && ctx.model->size() > 0 && ctx.posterior != nullptr &&
         ctx.model->gp() != nullptr;
}

// The GP's posterior variance at every candidate plus the parametric part's (M x P, output
// units^2).
Eigen::MatrixXd TotalVariance(const SelectionContext& ctx) {
  const Eigen::MatrixXd& gp = ctx.posterior->variance();
  if (ctx.extra_variance == nullptr) return gp;
  // The caller builds both from the same pool: a mismatch is a bug (SelectionContext).
  TWINCAL_CHECK(ctx.extra_variance->rows() == gp.rows() && ctx.extra_variance->cols() == gp.cols(),
                ctx.extra_variance->rows(), ctx.extra_variance->cols(), gp.rows(), gp.cols());
  return gp + *ctx.extra_variance;
}

// Per-output normalisation scale s_i (output units).
Eigen::VectorXd Scales(const SelectionContext& ctx) { return ctx.model->gp()->normalizer().scale; }

Eigen::VectorXd UcbFromVariance(const SelectionContext& ctx, const Eigen::MatrixXd& variance,
                                const BetaSchedule& beta, UcbMeanTerm mean_term) {
  const Eigen::MatrixXd& mean = ctx.posterior->mean();
  const Eigen::VectorXd s = Scales(ctx);
  const double sqrt_beta =
      std::sqrt(beta(ctx.t, static_cast<int>(ctx.pool->rows()), ctx.domain_side));
  Eigen::VectorXd score = Eigen::VectorXd::Zero(mean.rows());
  for (Eigen::Index o = 0; o < mean.cols(); ++o) {
    const double inv = 1.0 / s[o];
    for (Eigen::Index i = 0; i < mean.rows(); ++i) {
      double m = 0.0;
      if (mean_term == UcbMeanTerm::kAbsolute) m = std::abs(mean(i, o));
      if (mean_term == UcbMeanTerm::kLiteral) m = mean(i, o);
      score[i] += inv * (m + sqrt_beta * std::sqrt(std::max(variance(i, o), 0.0)));
    }
  }
  return score;
}

// A strategy that ranks candidates by a pointwise acquisition (larger is better). Before the
// model has data it picks at random from its own seeded stream.
class AcquisitionStrategy : public Strategy {
 public:
  explicit AcquisitionStrategy(const StrategyOptions& o) : options_(o), rng_(o.seed) {}
  bool has_acquisition() const final { return true; }
  std::optional<Eigen::VectorXd> Acquisition(const SelectionContext& ctx) const final {
    if (!HasData(ctx)) return std::nullopt;
    return Scores(ctx);
  }

 protected:
  // The acquisition of every candidate (size M); the model has data.
  virtual Eigen::VectorXd Scores(const SelectionContext& ctx) const = 0;
  std::vector<int> RandomPicks(const SelectionContext& ctx, int k) {
    return RandomUntaken(*ctx.taken, k, &rng_);
  }

  StrategyOptions options_;

 private:
  std::mt19937_64 rng_;
};

class GpUcb : public AcquisitionStrategy {
 public:
  using AcquisitionStrategy::AcquisitionStrategy;
  std::string name() const override { return "gp-ucb"; }
  std::vector<int> Select(const SelectionContext& ctx, int k) override {
    if (!HasData(ctx)) return RandomPicks(ctx, k);
    return TopUntaken(Scores(ctx), *ctx.taken, k);
  }

 protected:
  Eigen::VectorXd Scores(const SelectionContext& ctx) const override {
    return UcbScores(ctx, options_.beta, options_.mean_term);
  }
};

// GP-BUCB: after each pick, the pool variance is conditioned on a hallucinated observation
// at the pick (its mean, so the posterior mean is unchanged), through the posterior
// covariance columns c(x, x_j) = k(x, x_j) - V(:, x)^T V(:, x_j).
class BatchUcb : public AcquisitionStrategy {
 public:
  using AcquisitionStrategy::AcquisitionStrategy;
  std::string name() const override { return "batch-ucb"; }
  bool supports_batches() const override { return true; }
  std::vector<int> Select(const SelectionContext& ctx, int k) override {
    if (!HasData(ctx)) return RandomPicks(ctx, k);
    const MultiOutputGp& gp = *ctx.model->gp();
    const Eigen::MatrixXd& pool = *ctx.pool;
    const Eigen::Index M = pool.cols();
    const int P = gp.num_outputs();
    const int N = ctx.posterior->size();
    Eigen::MatrixXd variance = ctx.posterior->variance();
    const Eigen::VectorXd s = Scales(ctx);
    // Rows of V per group, loaded once: N x M per group.
    std::vector<Eigen::MatrixXd> V(gp.num_groups(), Eigen::MatrixXd(N, M));
    for (int g = 0; g < gp.num_groups(); ++g) {
      for (int r = 0; r < N; ++r) V[g].row(r) = ctx.posterior->VRow(g, r).transpose();
    }
    std::vector<int> out;
    std::vector<std::vector<Eigen::VectorXd>> u(gp.num_groups());  // conditioning vectors
    for (int step = 0; step < k; ++step) {
      const Eigen::VectorXd score =
          UcbFromVariance(ctx, variance, options_.beta, options_.mean_term);
      const int j = ArgMaxUntaken(score, *ctx.taken, out);
      if (j < 0) break;
      out.push_back(j);
      if (step + 1 == k) break;
      for (int g = 0; g < gp.num_groups(); ++g) {
        const Kernel& kernel = gp.group(g).kernel();
        // Normalised-units posterior covariance with candidate j.
        Eigen::VectorXd c = kernel.Cross(pool, pool.col(j)).col(0);
        if (N > 0) c -= V[g].transpose() * V[g].col(j);
        for (const Eigen::VectorXd& um : u[g]) c -= um * um[j];
        const double d = std::max(c[j], 0.0) + gp.group(g).diagonal_offset();
        Eigen::VectorXd un = c / std::sqrt(d);
        for (int o = 0; o < P; ++o) {
          if (gp.group_of(o) != g) continue;
          variance.col(o) -= (s[o] * s[o]) * un.cwiseAbs2();
        }
        u[g].push_back(std::move(un));
      }
    }
    return out;
  }

 protected:
  // The batch's first pick maximises this; later picks condition on the earlier ones.
  Eigen::VectorXd Scores(const SelectionContext& ctx) const override {
    return UcbScores(ctx, options_.beta, options_.mean_term);
  }
};

double NormalPdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI); }
double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

class ExpectedImprovement : public AcquisitionStrategy {
 public:
  using AcquisitionStrategy::AcquisitionStrategy;
  std::string name() const override { return "ei"; }
  std::vector<int> Select(const SelectionContext& ctx, int k) override {
    if (!HasData(ctx)) return RandomPicks(ctx, k);
    return TopUntaken(Scores(ctx), *ctx.taken, k);
  }

 protected:
  Eigen::VectorXd Scores(const SelectionContext& ctx) const override {
    return EiScores(ctx, options_.ei_xi);
  }
};

// Integrated variance reduction over a reference set (integrated_variance.h). The reference
// set is fixed at the first call with data; the cross-covariances follow the model.
class Ivr : public AcquisitionStrategy {
 public:
  using AcquisitionStrategy::AcquisitionStrategy;
  std::string name() const override { return "ivr"; }
  bool supports_batches() const override { return true; }
  std::vector<int> Select(const SelectionContext& ctx, int k) override {
    if (!HasData(ctx)) return RandomPicks(ctx, k);
    if (ctx.parametric == nullptr || ctx.extra_variance == nullptr) {
      Synced(ctx);
      return ivr_->SelectBatch(*ctx.model->gp(), *ctx.posterior, *ctx.taken, k);
    }
    // On the whole posterior: one pick by Scores; a batch conditions a copy of the parametric
    // posterior on each fantasised pick (and, for a hybrid, the GP part as well).
    if (k == 1) return TopUntaken(Scores(ctx), *ctx.taken, 1);
    const ParametricTerms terms = Terms(ctx);
    ParametricPosterior work = *ctx.parametric;
    IvrParametricTerm term{&work, terms.weights, terms.other, Fantasy(ctx)};
    if (!ctx.parametric_only) {
      Synced(ctx);
      return ivr_->SelectBatch(*ctx.model->gp(), *ctx.posterior, *ctx.taken, k, &term);
    }
    WithReference(ctx);
    std::vector<int> out;
    for (int step = 0; step < k; ++step) {
      const int j = ArgMaxUntaken(
          work.IntegratedReduction(ivr_->reference(), terms.weights, terms.other), *ctx.taken, out);
      if (j < 0) break;
      out.push_back(j);
      if (step + 1 == k) break;
      term.fantasy.q = ctx.pool->col(j);
      work.Observe(term.fantasy);
    }
    return out;
  }

 protected:
  // On the whole posterior (ctx.parametric): the GP's reduction, its denominator including
  // the parametric variance, plus the parametric part's own reduction over the same reference
  // set (I-optimality, ParametricPosterior::IntegratedReduction), both in normalised units.
  // A parametric model (ctx.parametric_only) predicts without the GP: its own reduction alone,
  // with the sensor's noise, in units of the sensor's variance.
  Eigen::VectorXd Scores(const SelectionContext& ctx) const override {
    const bool parametric_only =
        ctx.parametric != nullptr && ctx.extra_variance != nullptr && ctx.parametric_only;
    // A parametric model's score reads only the reference set: the GP's cache is not kept.
    if (parametric_only) {
      WithReference(ctx);
    } else {
      Synced(ctx);
    }
    const MultiOutputGp& gp = *ctx.model->gp();
    if (ctx.parametric == nullptr || ctx.extra_variance == nullptr)
      return ivr_->Scores(gp, *ctx.posterior);
    const ParametricTerms terms = Terms(ctx);
    if (parametric_only) {
      return ctx.parametric->IntegratedReduction(ivr_->reference(), terms.weights, terms.other);
    }
    Eigen::VectorXd score = ivr_->Scores(gp, *ctx.posterior, ctx.extra_variance);
    score += ctx.parametric->IntegratedReduction(ivr_->reference(), terms.weights, terms.other);
    return score;
  }

 private:
  // The parametric reduction's weights (size rows, output units^-2) and the rest of each
  // candidate's variance (M x rows, output units^2): the GP's noise estimate plus its
  // variance; for a parametric model the sensor's noise where it is known (the GP's noise
  // estimate also holds the model's own error), in units of the sensor's variance.
  struct ParametricTerms {
    Eigen::VectorXd weights;
    Eigen::MatrixXd other;
  };
  static ParametricTerms Terms(const SelectionContext& ctx) {
    const MultiOutputGp& gp = *ctx.model->gp();
    const Eigen::VectorXd s = gp.normalizer().scale;
    const Eigen::Index rows = ctx.extra_variance->cols();
    ParametricTerms t;
    t.weights = s.head(rows).cwiseAbs2().cwiseInverse();
    t.other.resize(ctx.posterior->variance().rows(), rows);
    for (Eigen::Index o = 0; o < rows; ++o) {
      const double known = Known(ctx, o);
      const double noise = gp.group(gp.group_of(static_cast<int>(o))).diagonal_offset();
      if (ctx.parametric_only && known > 0) {
        t.other.col(o).setConstant(known);
        t.weights[o] = 1.0 / known;
      } else {
        t.other.col(o).setConstant(noise * s[o] * s[o]);
      }
    }
    if (!ctx.parametric_only) t.other += ctx.posterior->variance().leftCols(rows);
    return t;
  }
  // The sensor's noise variance of output o (output units^2), 0 when unknown.
  static double Known(const SelectionContext& ctx, Eigen::Index o) {
    return ctx.noise_variance.size() == ctx.extra_variance->cols() ? ctx.noise_variance[o] : 0.0;
  }
  // A fantasised measurement as the sensor would take it (its q is set per pick): the sensor's
  // noise where known, else the GP's noise estimate (output units).
  static Measurement Fantasy(const SelectionContext& ctx) {
    const MultiOutputGp& gp = *ctx.model->gp();
    const Eigen::Index rows = ctx.extra_variance->cols();
    auto sigma = [&](Eigen::Index o) {
      const double known = Known(ctx, o);
      if (known > 0) return std::sqrt(known);
      const double s = gp.normalizer().scale(static_cast<int>(o));
      return std::sqrt(gp.group(gp.group_of(static_cast<int>(o))).diagonal_offset()) * s;
    };
    Measurement m;
    m.position_only = rows == 3;
    m.sigma_position = sigma(0);
    if (rows == 6) m.sigma_rotation = sigma(3);
    return m;
  }
  // The cache is not the strategy's state (its choices depend only on the model): mutable.
  void WithReference(const SelectionContext& ctx) const {
    if (!ivr_) {
      ivr_.emplace(IvrReferenceSet(options_, *ctx.pool), options_.ivr.extra_covariance);
    }
  }
  void Synced(const SelectionContext& ctx) const {
    WithReference(ctx);
    ivr_->Sync(*ctx.model->gp(), *ctx.posterior);
  }
  mutable std::optional<IntegratedVariance> ivr_;
};

class RandomSelection : public Strategy {
 public:
  explicit RandomSelection(const StrategyOptions& o) : rng_(o.seed) {}
  std::string name() const override { return "random"; }
  bool supports_batches() const override { return true; }
  std::vector<int> Select(const SelectionContext& ctx, int k) override {
    return RandomUntaken(*ctx.taken, k, &rng_);
  }

 private:
  std::mt19937_64 rng_;
};

// Greedy D-optimal design (a sequential Fedorov-type exchange without removals): each pick
// maximises log det(M + J_c^T J_c) = log det(M) + log det(I + J_c M^-1 J_c^T), with M the
// information matrix of the poses measured so far over the parameter Jacobian (DH parameters
// when the base model has a DH table, joint-origin parameters otherwise), after
// `d_optimal_initial` random poses as in the paper.
class DOptimal : public Strategy {
 public:
  explicit DOptimal(const StrategyOptions& o) : options_(o), rng_(o.seed) {}
  std::string name() const override { return "d-optimal"; }
  std::vector<int> Select(const SelectionContext& ctx, int k) override {
    const int measured = std::count(ctx.taken->begin(), ctx.taken->end(), true);
    if (measured < options_.d_optimal_initial || ctx.model == nullptr) {
      return RandomUntaken(*ctx.taken, k, &rng_);
    }
    const kinematics::RobotModel& model = ctx.model->base_model();
    const bool position_only = ctx.model->options().outputs == ResidualOutputs::kPosition;
    const int rows = position_only ? 3 : 6;
    const bool dh = options_.d_optimal_dh && model.dh().has_value();
    auto jacobian = [&](const Eigen::VectorXd& q) -> Eigen::MatrixXd {
      const Eigen::MatrixXd J =
          dh ? model.DhParameterJacobian(q) : model.OriginParameterJacobian(q);
      return J.topRows(rows);
    };
    // Cached per candidate; a pool that grew in place only needs its new columns.
    if (cached_pool_ != ctx.pool || static_cast<Eigen::Index>(J_.size()) > ctx.pool->cols()) {
      cached_pool_ = ctx.pool;
      J_.clear();
    }
    for (Eigen::Index i = static_cast<Eigen::Index>(J_.size()); i < ctx.pool->cols(); ++i)
      J_.push_back(jacobian(ctx.pool->col(i)));
    const Eigen::Index P = J_.front().cols();
    Eigen::MatrixXd info = Eigen::MatrixXd::Zero(P, P);
    for (int i = 0; i < static_cast<int>(ctx.taken->size()); ++i) {
      if ((*ctx.taken)[i]) info.noalias() += J_[i].transpose() * J_[i];
    }
    std::vector<int> out;
    for (int step = 0; step < k; ++step) {
      // Tikhonov term: unidentifiable directions would make M singular.
      const double ridge = 1e-9 * std::max(info.trace() / P, 1e-12);
      const Eigen::LLT<Eigen::MatrixXd> llt(info + ridge * Eigen::MatrixXd::Identity(P, P));
      Eigen::VectorXd score(ctx.pool->cols());
      for (Eigen::Index i = 0; i < ctx.pool->cols(); ++i) {
        const Eigen::MatrixXd B = llt.matrixL().solve(J_[i].transpose());  // P x rows
        const Eigen::MatrixXd S = Eigen::MatrixXd::Identity(rows, rows) + B.transpose() * B;
        score[i] = std::log(S.determinant());
      }
      const int j = ArgMaxUntaken(score, *ctx.taken, out);
      if (j < 0) break;
      out.push_back(j);
      info.noalias() += J_[j].transpose() * J_[j];
    }
    return out;
  }

 private:
  StrategyOptions options_;
  std::mt19937_64 rng_;
  const Eigen::MatrixXd* cached_pool_ = nullptr;
  std::vector<Eigen::MatrixXd> J_;
};

}  // namespace

Eigen::VectorXd UcbScores(const SelectionContext& ctx, const BetaSchedule& beta,
                          UcbMeanTerm mean_term) {
  return UcbFromVariance(ctx, TotalVariance(ctx), beta, mean_term);
}

Eigen::VectorXd EiScores(const SelectionContext& ctx, double xi) {
  const Eigen::MatrixXd& mean = ctx.posterior->mean();
  const Eigen::MatrixXd variance = TotalVariance(ctx);
  const Eigen::VectorXd s = Scales(ctx);
  // Best observed residual per output (the incumbent of a maximisation).
  Eigen::VectorXd best =
      Eigen::VectorXd::Constant(mean.cols(), -std::numeric_limits<double>::infinity());
  for (int k = 0; k < ctx.model->size(); ++k) best = best.cwiseMax(ctx.model->Residual(k));
  Eigen::VectorXd score = Eigen::VectorXd::Zero(mean.rows());
  for (Eigen::Index o = 0; o < mean.cols(); ++o) {
    for (Eigen::Index i = 0; i < mean.rows(); ++i) {
      const double sigma = std::sqrt(std::max(variance(i, o), 0.0)) / s[o];
      const double gain = (mean(i, o) - best[o]) / s[o] - xi;
      if (sigma <= 0.0) {
        score[i] += std::max(gain, 0.0);
        continue;
      }
      const double z = gain / sigma;
      score[i] += gain * NormalCdf(z) + sigma * NormalPdf(z);
    }
  }
  return score;
}

Eigen::MatrixXd IvrReferenceSet(const StrategyOptions& options, const Eigen::MatrixXd& pool) {
  const IvrOptions& o = options.ivr;
  const Eigen::Index d = pool.rows();
  if (o.reference.size() > 0) {
    if (o.reference.rows() != d) {
      throw std::invalid_argument("ivr: reference configurations have " +
                                  std::to_string(o.reference.rows()) + " joints, the pool " +
                                  std::to_string(d));
    }
    return o.reference;
  }
  if (o.reference_size < 1) {
    throw std::invalid_argument("ivr: reference_size must be >= 1, got " +
                                std::to_string(o.reference_size));
  }
  // Its own stream: the reference set does not shift the strategy's random picks.
  std::mt19937_64 rng(options.seed ^ 0x9e3779b97f4a7c15ULL);
  if (o.box.size() > 0) {
    if (o.box.rows() != d || o.box.cols() != 2 || (o.box.col(1) - o.box.col(0)).minCoeff() < 0) {
      throw std::invalid_argument("ivr: box must be " + std::to_string(d) +
                                  " x 2 [min, max] with min <= max");
    }
    Eigen::MatrixXd R(d, o.reference_size);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (Eigen::Index j = 0; j < R.cols(); ++j)
      for (Eigen::Index i = 0; i < d; ++i)
        R(i, j) = o.box(i, 0) + u(rng) * (o.box(i, 1) - o.box(i, 0));
    return R;
  }
  const std::vector<bool> none(pool.cols(), false);
  const std::vector<int> idx = RandomUntaken(none, o.reference_size, &rng);
  Eigen::MatrixXd R(d, static_cast<Eigen::Index>(idx.size()));
  for (size_t j = 0; j < idx.size(); ++j) R.col(j) = pool.col(idx[j]);
  return R;
}

std::optional<Eigen::VectorXd> Strategy::Acquisition(const SelectionContext& /*ctx*/) const {
  return std::nullopt;
}

namespace {

bool Ask(const std::string& name, StrategyCapability capability) {
  StrategyOptions options;
  options.name = name;
  return (*MakeStrategy(options).*capability)();  // the strategy's own answer
}

}  // namespace

bool StrategyHasAcquisition(const std::string& name) {
  return Ask(name, &Strategy::has_acquisition);
}

bool StrategySupportsBatches(const std::string& name) {
  return Ask(name, &Strategy::supports_batches);
}

std::string StrategiesWith(StrategyCapability capability) {
  std::vector<std::string> names;
  for (const std::string& name : StrategyNames()) {
    if (Ask(name, capability)) names.push_back(name);
  }
  std::string list;
  for (size_t i = 0; i < names.size(); ++i) {
    list += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  }
  return list;
}

const std::vector<std::string>& StrategyNames() {
  static const std::vector<std::string> kNames = {"gp-ucb",    "ei",        "random",
                                                  "d-optimal", "batch-ucb", "ivr"};
  return kNames;
}

std::unique_ptr<Strategy> MakeStrategy(const StrategyOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  if (options.name == "gp-ucb") return std::make_unique<GpUcb>(options);
  if (options.name == "batch-ucb") return std::make_unique<BatchUcb>(options);
  if (options.name == "ei") return std::make_unique<ExpectedImprovement>(options);
  if (options.name == "random") return std::make_unique<RandomSelection>(options);
  if (options.name == "d-optimal") return std::make_unique<DOptimal>(options);
  if (options.name == "ivr") return std::make_unique<Ivr>(options);
  std::string list;
  for (const auto& n : StrategyNames()) list += (list.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown strategy \"" + options.name +
                              "\"; expected one of: " + list);
}

}  // namespace twincal::calib
