// SPDX-License-Identifier: MIT
#include "twincal/calib/multi_output_gp.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "parallel_tasks.h"

namespace twincal::calib {

OutputNormalizer OutputNormalizer::Identity(int num_outputs) {
  return {Eigen::VectorXd::Zero(num_outputs), Eigen::VectorXd::Ones(num_outputs)};
}

OutputNormalizer OutputNormalizer::FromData(const Eigen::Ref<const Eigen::MatrixXd>& Y) {
  OutputNormalizer out = Identity(static_cast<int>(Y.cols()));
  if (Y.rows() == 0) return out;
  out.mean = Y.colwise().mean().transpose();
  if (Y.rows() < 2) return out;
  for (Eigen::Index o = 0; o < Y.cols(); ++o) {
    const double var =
        (Y.col(o).array() - out.mean(o)).square().sum() / static_cast<double>(Y.rows() - 1);
    const double sd = std::sqrt(var);
    const double tiny = 1e-12 * std::max(1.0, std::abs(out.mean(o)));
    out.scale(o) = sd > tiny ? sd : 1.0;
  }
  return out;
}

Eigen::MatrixXd OutputNormalizer::Apply(const Eigen::Ref<const Eigen::MatrixXd>& Y) const {
  if (Y.cols() != mean.size()) {
    throw std::invalid_argument("OutputNormalizer::Apply: expected " + std::to_string(mean.size()) +
                                " columns, got " + std::to_string(Y.cols()));
  }
  return ((Y.rowwise() - mean.transpose()).array().rowwise() / scale.transpose().array()).matrix();
}

MultiOutputGp::MultiOutputGp(const Kernel& prototype, int num_outputs, MultiOutputGpOptions options)
    : num_outputs_(num_outputs), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("MultiOutputGp: " + why);
  if (num_outputs < 1) {
    throw std::invalid_argument("MultiOutputGp: num_outputs must be >= 1, got " +
                                std::to_string(num_outputs));
  }
  normalizer_ = OutputNormalizer::Identity(num_outputs);
  if (options_.shared_kernel) {
    groups_.emplace_back(prototype, num_outputs, options_.gp);
  } else {
    for (int o = 0; o < num_outputs; ++o) groups_.emplace_back(prototype, 1, options_.gp);
  }
}

FactorReport MultiOutputGp::Merge(const std::vector<FactorReport>& reports) {
  FactorReport out;
  for (std::size_t g = 0; g < reports.size(); ++g) {
    const FactorReport& r = reports[g];
    out.ok = out.ok && r.ok;
    out.jitter = std::max(out.jitter, r.jitter);
    out.attempts += r.attempts;
    out.refactorized = out.refactorized || r.refactorized;
    if (!r.message.empty()) {
      if (!out.message.empty()) out.message += "; ";
      out.message += "group " + std::to_string(g) + ": " + r.message;
    }
  }
  return out;
}

FactorReport MultiOutputGp::Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                const Eigen::Ref<const Eigen::MatrixXd>& Y) {
  std::vector<Kernel> kernels;
  for (const GaussianProcess& g : groups_) kernels.push_back(g.kernel());
  return Fit(X, Y, kernels);
}

FactorReport MultiOutputGp::Fit(const Eigen::Ref<const Eigen::MatrixXd>& X,
                                const Eigen::Ref<const Eigen::MatrixXd>& Y,
                                const std::vector<Kernel>& kernels, int num_threads) {
  if (X.rows() != input_dim() || Y.rows() != X.cols() || Y.cols() != num_outputs_ ||
      static_cast<int>(kernels.size()) != num_groups()) {
    throw std::invalid_argument("MultiOutputGp::Fit: expected X " + std::to_string(input_dim()) +
                                " x N, Y N x " + std::to_string(num_outputs_) + " and " +
                                std::to_string(num_groups()) + " kernels, got X " +
                                std::to_string(X.rows()) + " x " + std::to_string(X.cols()) +
                                ", Y " + std::to_string(Y.rows()) + " x " +
                                std::to_string(Y.cols()) + " and " +
                                std::to_string(kernels.size()) + " kernels");
  }
  normalizer_ = options_.normalize_outputs ? OutputNormalizer::FromData(Y)
                                           : OutputNormalizer::Identity(num_outputs_);
  const Eigen::MatrixXd Yn = normalizer_.Apply(Y);
  std::vector<FactorReport> reports(groups_.size());
  internal::ForEachTask(num_groups(), num_threads, [&](int g) {
    reports[g] = options_.shared_kernel ? groups_[g].Fit(X, Yn, kernels[g])
                                        : groups_[g].Fit(X, Yn.col(g), kernels[g]);
  });
  return Merge(reports);
}

FactorReport MultiOutputGp::Add(const Eigen::Ref<const Eigen::VectorXd>& x,
                                const Eigen::Ref<const Eigen::VectorXd>& y, int num_threads) {
  if (x.size() != input_dim() || y.size() != num_outputs_) {
    throw std::invalid_argument("MultiOutputGp::Add: expected x of size " +
                                std::to_string(input_dim()) + " and y of size " +
                                std::to_string(num_outputs_) + ", got " + std::to_string(x.size()) +
                                " and " + std::to_string(y.size()));
  }
  const Eigen::VectorXd yn = ((y - normalizer_.mean).array() / normalizer_.scale.array()).matrix();
  if (options_.shared_kernel) return Merge({groups_[0].Add(x, yn)});
  std::vector<FactorReport> reports(groups_.size());
  internal::ForEachTask(num_groups(), num_threads,
                        [&](int o) { reports[o] = groups_[o].Add(x, yn.segment(o, 1)); });
  return Merge(reports);
}

void MultiOutputGp::Reserve(Eigen::Index capacity) {
  for (GaussianProcess& g : groups_) g.Reserve(capacity);
}

void MultiOutputGp::SetTargets(const Eigen::Ref<const Eigen::MatrixXd>& Y) {
  if (Y.rows() != size() || Y.cols() != num_outputs_) {
    throw std::invalid_argument("MultiOutputGp::SetTargets: expected Y " + std::to_string(size()) +
                                " x " + std::to_string(num_outputs_) + ", got " +
                                std::to_string(Y.rows()) + " x " + std::to_string(Y.cols()));
  }
  normalizer_ = options_.normalize_outputs ? OutputNormalizer::FromData(Y)
                                           : OutputNormalizer::Identity(num_outputs_);
  const Eigen::MatrixXd Yn = normalizer_.Apply(Y);
  if (options_.shared_kernel) {
    groups_[0].SetTargets(Yn);
  } else {
    for (int o = 0; o < num_outputs_; ++o) groups_[o].SetTargets(Yn.col(o));
  }
}

FactorReport MultiOutputGp::SetKernels(const std::vector<Kernel>& kernels, int num_threads) {
  if (static_cast<int>(kernels.size()) != num_groups()) {
    throw std::invalid_argument("MultiOutputGp::SetKernels: expected " +
                                std::to_string(num_groups()) + " kernels, got " +
                                std::to_string(kernels.size()));
  }
  std::vector<FactorReport> reports(groups_.size());
  internal::ForEachTask(num_groups(), num_threads,
                        [&](int g) { reports[g] = groups_[g].SetKernel(kernels[g]); });
  return Merge(reports);
}

MultiOutputPrediction MultiOutputGp::Predict(const Eigen::Ref<const Eigen::MatrixXd>& Xs,
                                             PredictWhat what) const {
  const bool variance = what == PredictWhat::kMeanAndVariance;
  MultiOutputPrediction out;
  out.mean.resize(Xs.cols(), num_outputs_);
  if (variance) out.variance.resize(Xs.cols(), num_outputs_);
  for (int g = 0; g < num_groups(); ++g) {
    StoreGroupPrediction(normalizer_, options_.shared_kernel, g, groups_[g].Predict(Xs, what),
                         &out);
  }
  return out;
}

void StoreGroupPrediction(const OutputNormalizer& normalizer, bool shared_kernel, int g,
                          const GpPrediction& p, MultiOutputPrediction* out) {
  for (int c = 0; c < p.mean.cols(); ++c) {
    const int o = shared_kernel ? c : g;
    const double s = normalizer.scale(o);
    out->mean.col(o) = (p.mean.col(c).array() * s + normalizer.mean(o)).matrix();
    if (p.variance.size() > 0) out->variance.col(o) = p.variance * (s * s);
  }
}

Eigen::MatrixXd MultiOutputGp::NormalizedTargets() const {
  Eigen::MatrixXd Y(size(), num_outputs_);
  for (int o = 0; o < num_outputs_; ++o) {
    Y.col(o) = groups_[group_of(o)].targets().col(column_of(o));
  }
  return Y;
}

std::uint64_t MultiOutputGp::factor_version() const {
  std::uint64_t v = 0;
  for (const auto& g : groups_) v += g.factor_version();
  return v;
}

}  // namespace twincal::calib
