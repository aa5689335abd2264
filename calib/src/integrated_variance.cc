// SPDX-License-Identifier: MIT
#include "twincal/calib/integrated_variance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "twincal/kinematics/check.h"

namespace twincal::calib {
namespace {

// The first output of group g and the number of outputs it holds.
int FirstOutput(const MultiOutputGp& gp, int g) { return gp.shared_kernel() ? 0 : g; }
int OutputsOf(const MultiOutputGp& gp) { return gp.shared_kernel() ? gp.num_outputs() : 1; }

// Candidate latent variances of group g in normalised units (M).
Eigen::VectorXd NormalisedVariance(const MultiOutputGp& gp, const PoolPosterior& pool, int g) {
  const int o = FirstOutput(gp, g);
  const double s = gp.normalizer().scale(o);
  return pool.variance().col(o) / (s * s);
}

// sum_r cross(r, c)^2 / (variance(c) + noise), per candidate c.
Eigen::VectorXd Reduction(const Eigen::MatrixXd& cross, const Eigen::VectorXd& variance,
                          double noise) {
  const Eigen::ArrayXd denom = variance.array().max(0.0) + noise;
  return (cross.colwise().squaredNorm().transpose().array() / denom).matrix();
}

// A block's normalised variance plus the other term's (output units^2, M x P, may be null):
// for a block of the whole group (output -1) the mean over the group's outputs, normalised.
Eigen::VectorXd WithOther(const MultiOutputGp& gp, int g, int output, Eigen::VectorXd variance,
                          const Eigen::MatrixXd* other) {
  if (other == nullptr) return variance;
  Eigen::VectorXd extra = Eigen::VectorXd::Zero(variance.size());
  int count = 0;
  for (int o = 0; o < gp.num_outputs(); ++o) {
    if (gp.group_of(o) != g || (output >= 0 && o != output)) continue;
    const double s = gp.normalizer().scale(o);
    extra += other->col(o) / (s * s);
    ++count;
  }
  return variance + extra / std::max(count, 1);
}

void CheckOther(const MultiOutputGp& gp, const PoolPosterior& pool, const Eigen::MatrixXd& other) {
  TWINCAL_CHECK(other.rows() == pool.num_candidates() && other.cols() == gp.num_outputs(),
                other.rows(), other.cols(), pool.num_candidates(), gp.num_outputs());
}

}  // namespace

Eigen::MatrixXd PoolV(const PoolPosterior& pool, int g) {
  Eigen::MatrixXd V(pool.size(), pool.num_candidates());
  for (int i = 0; i < pool.size(); ++i) V.row(i) = pool.VRow(g, i).transpose();
  return V;
}

IntegratedVariance::IntegratedVariance(const Eigen::Ref<const Eigen::MatrixXd>& reference,
                                       ExtraCovarianceFn extra)
    : reference_(reference), extra_(std::move(extra)), reference_posterior_(reference) {}

void IntegratedVariance::Rebuild(const MultiOutputGp& gp, const PoolPosterior& pool) {
  cross_.assign(gp.num_groups(), Eigen::MatrixXd());
  for (int g = 0; g < gp.num_groups(); ++g) {
    const Kernel& kernel = gp.group(g).kernel();
    cross_[g] = kernel.Cross(reference_, pool.candidates());
    cross_[g].noalias() -= PoolV(reference_posterior_, g).transpose() * PoolV(pool, g);
  }
}

void IntegratedVariance::AppendColumns(const MultiOutputGp& gp, const PoolPosterior& pool,
                                       Eigen::Index m0) {
  const Eigen::Index m1 = pool.num_candidates(), k = m1 - m0;
  for (int g = 0; g < gp.num_groups(); ++g) {
    Eigen::MatrixXd Vc(pool.size(), k);
    for (int i = 0; i < pool.size(); ++i) Vc.row(i) = pool.VRow(g, i).tail(k).transpose();
    cross_[g].conservativeResize(Eigen::NoChange, m1);
    cross_[g].rightCols(k) = gp.group(g).kernel().Cross(reference_, pool.candidates().rightCols(k));
    cross_[g].rightCols(k).noalias() -= PoolV(reference_posterior_, g).transpose() * Vc;
  }
}

IvrSyncReport IntegratedVariance::Sync(const MultiOutputGp& gp, const PoolPosterior& pool) {
  // The pool posterior must be current with the GP and of the reference's dimension.
  TWINCAL_CHECK(
      pool.size() == gp.size() && gp.size() >= 1 && pool.candidates().rows() == reference_.rows(),
      pool.size(), gp.size(), pool.candidates().rows(), reference_.rows());
  const PoolUpdateReport ref = reference_posterior_.Update(gp);
  if (!ref.ok) throw std::logic_error("IntegratedVariance::Sync: " + ref.message);
  const int n = gp.size();
  const bool same_factor = n_ >= 0 && gp.factor_version() == factor_version_ && !ref.rebuilt &&
                           static_cast<int>(cross_.size()) == gp.num_groups();
  IvrSyncReport report;
  if (same_factor && n == n_ + 1 && pool.num_candidates() == m_) {
    for (int g = 0; g < gp.num_groups(); ++g) {
      const Eigen::VectorXd vc = pool.VRow(g, n - 1);
      const Eigen::VectorXd vr = reference_posterior_.VRow(g, n - 1);
      cross_[g].noalias() -= vr * vc.transpose();
    }
  } else if (same_factor && n == n_ && pool.num_candidates() >= m_) {
    if (pool.num_candidates() > m_) AppendColumns(gp, pool, m_);
  } else {
    Rebuild(gp, pool);
    report.rebuilt = true;
  }
  n_ = n;
  m_ = pool.num_candidates();
  factor_version_ = gp.factor_version();
  return report;
}

std::vector<IntegratedVariance::Block> IntegratedVariance::Blocks(const MultiOutputGp& gp,
                                                                  const PoolPosterior& pool) const {
  std::vector<Block> blocks;
  for (int g = 0; g < gp.num_groups(); ++g) {
    Block b;
    b.group = g;
    b.noise = gp.group(g).diagonal_offset();
    b.variance = NormalisedVariance(gp, pool, g);
    if (!extra_) {
      b.weight = OutputsOf(gp);
      b.cross = cross_[g];
      blocks.push_back(std::move(b));
      continue;
    }
    for (int o = 0; o < gp.num_outputs(); ++o) {
      if (gp.group_of(o) != g) continue;
      const ExtraCovariance e = extra_(o, reference_, pool.candidates());
      Block bo = b;
      bo.output = o;
      bo.cross = cross_[g] + e.cross;
      bo.variance += e.variance;
      blocks.push_back(std::move(bo));
    }
  }
  return blocks;
}

Eigen::VectorXd IntegratedVariance::Scores(const MultiOutputGp& gp, const PoolPosterior& pool,
                                           const Eigen::MatrixXd* other_variance) const {
  Eigen::VectorXd score = Eigen::VectorXd::Zero(pool.num_candidates());
  if (other_variance != nullptr) CheckOther(gp, pool, *other_variance);
  if (!extra_) {  // no copies of the cross-covariances
    for (int g = 0; g < gp.num_groups(); ++g) {
      const Eigen::VectorXd variance =
          WithOther(gp, g, -1, NormalisedVariance(gp, pool, g), other_variance);
      score += OutputsOf(gp) * Reduction(cross_[g], variance, gp.group(g).diagonal_offset());
    }
  } else {
    for (const Block& b : Blocks(gp, pool)) {
      score +=
          b.weight *
          Reduction(b.cross, WithOther(gp, b.group, b.output, b.variance, other_variance), b.noise);
    }
  }
  return score / static_cast<double>(reference_.cols());
}

std::vector<int> IntegratedVariance::SelectBatch(const MultiOutputGp& gp, const PoolPosterior& pool,
                                                 const std::vector<bool>& taken, int k,
                                                 IvrParametricTerm* parametric) const {
  const Eigen::Index M = pool.num_candidates();
  // One taken flag per candidate, after a Sync with this GP.
  TWINCAL_CHECK(static_cast<Eigen::Index>(taken.size()) == M && m_ == M && n_ == gp.size(),
                taken.size(), M, m_, n_, gp.size());
  std::vector<bool> out_mask = taken;
  auto best_of = [&](const Eigen::VectorXd& score) {
    int best = -1;
    for (Eigen::Index i = 0; i < M; ++i) {
      if (out_mask[i]) continue;
      if (best < 0 || score[i] > score[best]) best = static_cast<int>(i);
    }
    return best;
  };
  std::vector<int> out;
  if (k <= 0) return out;
  if (k == 1 && parametric == nullptr) {
    const int j = best_of(Scores(gp, pool));
    if (j >= 0) out.push_back(j);
    return out;
  }
  std::vector<Block> blocks = Blocks(gp, pool);
  std::vector<Eigen::MatrixXd> V(gp.num_groups());
  for (int g = 0; g < gp.num_groups(); ++g) V[g] = PoolV(pool, g);
  std::vector<std::vector<Eigen::VectorXd>> u(blocks.size());  // fantasy conditioning vectors
  const double R = static_cast<double>(reference_.cols());
  ParametricPosterior* par = parametric != nullptr ? parametric->posterior : nullptr;
  const Eigen::VectorXd& s = gp.normalizer().scale;
  // The parametric reduction's other variance, conditioned with the blocks below.
  Eigen::MatrixXd other;
  if (par != nullptr) {
    CheckOther(gp, pool, par->variance());
    CheckOther(gp, pool, parametric->other);
    other = parametric->other;
  }
  for (int step = 0; step < k; ++step) {
    Eigen::VectorXd score = Eigen::VectorXd::Zero(M);
    const Eigen::MatrixXd* pv = par != nullptr ? &par->variance() : nullptr;
    for (const Block& b : blocks) {
      score +=
          b.weight * Reduction(b.cross, WithOther(gp, b.group, b.output, b.variance, pv), b.noise);
    }
    score /= R;
    if (par != nullptr) score += par->IntegratedReduction(reference_, parametric->weights, other);
    const int j = best_of(score);
    if (j < 0) break;
    out.push_back(j);
    out_mask[j] = true;
    if (step + 1 == k) break;
    if (par != nullptr) {
      parametric->fantasy.q = pool.candidates().col(j);
      par->Observe(parametric->fantasy);
    }
    for (size_t bi = 0; bi < blocks.size(); ++bi) {
      Block& b = blocks[bi];
      const Eigen::MatrixXd xj = pool.candidates().col(j);
      // Current posterior covariance between the candidates and x_j.
      Eigen::VectorXd c = gp.group(b.group).kernel().Cross(pool.candidates(), xj).col(0);
      if (V[b.group].rows() > 0) c.noalias() -= V[b.group].transpose() * V[b.group].col(j);
      if (b.output >= 0) c += extra_(b.output, pool.candidates(), xj).cross.col(0);
      for (const Eigen::VectorXd& um : u[bi]) c -= um * um[j];
      const double d = std::max(b.variance[j], 0.0) + b.noise;
      const Eigen::VectorXd cr = b.cross.col(j);
      b.cross.noalias() -= cr * (c.transpose() / d);
      b.variance -= c.cwiseAbs2() / d;
      if (par != nullptr) {
        for (int o = 0; o < gp.num_outputs(); ++o) {
          if (gp.group_of(o) != b.group || (b.output >= 0 && o != b.output)) continue;
          other.col(o) -= (s[o] * s[o] / d) * c.cwiseAbs2();
        }
      }
      u[bi].push_back(c / std::sqrt(d));
    }
  }
  return out;
}

}  // namespace twincal::calib
