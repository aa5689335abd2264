// SPDX-License-Identifier: MIT
#include "twincal/calib/hyperparameter_fit.h"

#include <LBFGSB.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "parallel_tasks.h"
#include "twincal/calib/dense_cholesky.h"
#include "twincal/calib/inducing_gp.h"

namespace twincal::calib {
namespace {

// Value returned for hyperparameters where even the jittered factorisation fails: large
// enough that the line search backs off, finite so that L-BFGS-B arithmetic stays defined.
constexpr double kFailedNlml = 1e30;

std::string Size(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

void Bounds(const Kernel& k, const HyperparameterBounds& b, Eigen::VectorXd* lo,
            Eigen::VectorXd* hi) {
  lo->resize(k.num_params());
  hi->resize(k.num_params());
  lo->head(k.num_lengthscales()).setConstant(std::log(b.lengthscale_min));
  hi->head(k.num_lengthscales()).setConstant(std::log(b.lengthscale_max));
  (*lo)(k.signal_index()) = std::log(b.signal_std_min);
  (*hi)(k.signal_index()) = std::log(b.signal_std_max);
  (*lo)(k.noise_index()) = std::log(b.noise_std_min);
  (*hi)(k.noise_index()) = std::log(b.noise_std_max);
}

// The objective LBFGS++ calls; remembers the best point it has seen.
class Objective {
 public:
  Objective(const Kernel& kernel, const Eigen::Ref<const Eigen::MatrixXd>& X,
            const Eigen::Ref<const Eigen::MatrixXd>& Y, const GpOptions& gp,
            NlmlWorkspace* workspace)
      : kernel_(kernel), X_(X), Y_(Y), gp_(gp), workspace_(workspace) {}

  double operator()(const Eigen::VectorXd& theta, Eigen::VectorXd& grad) {
    ++evaluations_;
    kernel_.set_log_params(theta);
    const NlmlEvaluation e = EvaluateNlml(kernel_, X_, Y_, true, gp_, workspace_);
    if (!e.ok || !std::isfinite(e.value) || !e.gradient.allFinite()) {
      grad.setZero(theta.size());
      return kFailedNlml;
    }
    grad = e.gradient;
    if (e.value < best_value_) {
      best_value_ = e.value;
      best_theta_ = theta;
    }
    return e.value;
  }

  int evaluations() const { return evaluations_; }
  double best_value() const { return best_value_; }
  const Eigen::VectorXd& best_theta() const { return best_theta_; }

 private:
  Kernel kernel_;
  const Eigen::Ref<const Eigen::MatrixXd>& X_;
  const Eigen::Ref<const Eigen::MatrixXd>& Y_;
  GpOptions gp_;
  NlmlWorkspace* workspace_;
  int evaluations_ = 0;
  double best_value_ = std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_theta_;
};

}  // namespace

NlmlEvaluation EvaluateNlml(const Kernel& kernel, const Eigen::Ref<const Eigen::MatrixXd>& X,
                            const Eigen::Ref<const Eigen::MatrixXd>& Y, bool with_gradient,
                            const GpOptions& options, NlmlWorkspace* workspace) {
  if (X.rows() != kernel.input_dim() || Y.rows() != X.cols() || Y.cols() < 1) {
    throw std::invalid_argument("EvaluateNlml: expected X " + std::to_string(kernel.input_dim()) +
                                " x N and Y N x P, got X " + Size(X.rows(), X.cols()) + " and Y " +
                                Size(Y.rows(), Y.cols()));
  }
  NlmlEvaluation out;
  const Eigen::Index n = X.cols();
  const double p = static_cast<double>(Y.cols());
  const double scale = kernel.signal_variance() + kernel.noise_variance();
  NlmlWorkspace local;
  NlmlWorkspace& ws = workspace != nullptr ? *workspace : local;
  kernel.GramLowerInto(X, &ws.gram);  // lower triangle; JitteredCholesky reads no more
  Eigen::MatrixXd& A = ws.factor;     // its lower triangle: the factor L, then A^-1, then W
  double jitter = 0.0;
  int attempts = 0;
  if (!JitteredCholesky(ws.gram, scale, options, &A, &jitter, &attempts)) return out;
  out.jitter = jitter;
  Eigen::MatrixXd& alpha = ws.alpha;
  alpha = Y;
  A.triangularView<Eigen::Lower>().solveInPlace(alpha);
  A.transpose().triangularView<Eigen::Upper>().solveInPlace(alpha);
  const double log_det = 2.0 * A.diagonal().array().log().sum();
  out.value = 0.5 * (Y.array() * alpha.array()).sum() + 0.5 * p * log_det +
              0.5 * p * static_cast<double>(n) * std::log(2.0 * std::numbers::pi);
  out.ok = std::isfinite(out.value);
  if (!with_gradient || !out.ok) return out;
  // W = P A^-1 - alpha alpha^T, so that dNLML/dtheta_j = 1/2 sum_ij W_ij dA_ij/dtheta_j; the
  // contraction reads W's lower triangle only.
  if (!InverseFromCholeskyInPlace(A)) {
    out.ok = false;
    return out;
  }
  Eigen::MatrixXd& W = A;
  W.triangularView<Eigen::Lower>() *= p;
  W.selfadjointView<Eigen::Lower>().rankUpdate(alpha, -1.0);
  out.gradient = 0.5 * kernel.ContractGramGradients(X, W, &ws.gram);
  return out;
}

bool HyperparameterFitOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (num_starts < 1) return fail("num_starts must be >= 1, got " + std::to_string(num_starts));
  if (max_iterations < 1) {
    return fail("max_iterations must be >= 1, got " + std::to_string(max_iterations));
  }
  if (num_threads < 1) return fail("num_threads must be >= 1, got " + std::to_string(num_threads));
  if (coarse_rows < 0) return fail("coarse_rows must be >= 0, got " + std::to_string(coarse_rows));
  const HyperparameterBounds& b = bounds;
  if (!(0.0 < b.lengthscale_min && b.lengthscale_min <= b.lengthscale_max) ||
      !(0.0 < b.signal_std_min && b.signal_std_min <= b.signal_std_max) ||
      !(0.0 < b.noise_std_min && b.noise_std_min <= b.noise_std_max)) {
    return fail("bounds must satisfy 0 < min <= max for lengthscale, signal_std and noise_std");
  }
  if (!(gradient_tolerance > 0.0)) return fail("gradient_tolerance must be > 0");
  return true;
}

HyperparameterFitResult FitHyperparameters(const Kernel& initial,
                                           const Eigen::Ref<const Eigen::MatrixXd>& X,
                                           const Eigen::Ref<const Eigen::MatrixXd>& Y,
                                           const HyperparameterFitOptions& options,
                                           std::uint64_t stream) {
  std::string error;
  if (!options.IsValid(&error)) {
    throw std::invalid_argument("FitHyperparameters: " + error);
  }
  if (X.rows() != initial.input_dim() || Y.rows() != X.cols() || Y.cols() < 1) {
    throw std::invalid_argument("FitHyperparameters: expected X " +
                                std::to_string(initial.input_dim()) + " x N and Y N x P, got X " +
                                Size(X.rows(), X.cols()) + " and Y " + Size(Y.rows(), Y.cols()));
  }
  HyperparameterFitResult result{initial, false, 0.0, 0.0, -1, 0, 0, 0, {}};
  Eigen::VectorXd lo, hi;
  Bounds(initial, options.bounds, &lo, &hi);

  LBFGSpp::LBFGSBParam<double> param;
  param.m = 8;
  param.epsilon = options.gradient_tolerance;
  param.epsilon_rel = 0.0;
  param.past = 1;
  param.delta = options.relative_decrease;
  param.max_iterations = options.max_iterations;
  param.max_linesearch = 30;
  LBFGSpp::LBFGSBSolver<double> solver(param);

  std::mt19937_64 rng(options.seed ^ (0x9e3779b97f4a7c15ULL * (stream + 1)));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = static_cast<int>(X.cols());
  const bool coarse = options.coarse_rows > 0 && n >= 3 * options.coarse_rows;
  Eigen::MatrixXd X_coarse, Y_coarse;
  if (coarse) {
    const std::vector<int> rows = StridedRows(n, options.coarse_rows);
    X_coarse = X(Eigen::all, rows);
    Y_coarse = Y(rows, Eigen::all);
  }
  // One minimisation from theta on (Xs, Ys); theta becomes the best point it saw. Returns the
  // best value (infinite when no evaluation was finite).
  auto minimise = [&](const Eigen::Ref<const Eigen::MatrixXd>& Xs,
                      const Eigen::Ref<const Eigen::MatrixXd>& Ys, NlmlWorkspace* workspace,
                      int s, Eigen::VectorXd* theta, int* evaluations) {
    Objective objective(initial, Xs, Ys, options.gp, workspace);
    double fx = 0.0;
    Eigen::VectorXd x = *theta;
    try {
      result.iterations += solver.minimize(objective, x, fx, lo, hi);
    } catch (const std::exception& e) {
      ++result.failed_starts;
      if (result.message.empty())
        result.message = std::string("start ") + std::to_string(s) + ": " + e.what();
    }
    *evaluations += objective.evaluations();
    if (std::isfinite(objective.best_value())) *theta = objective.best_theta();
    return objective.best_value();
  };
  double best = std::numeric_limits<double>::infinity();
  NlmlWorkspace workspace, coarse_workspace;  // shared by the starts (run one after the other)
  for (int s = 0; s < options.num_starts; ++s) {
    Eigen::VectorXd theta(initial.num_params());
    if (s == 0) {
      theta = initial.log_params().cwiseMax(lo).cwiseMin(hi);
    } else {
      for (int j = 0; j < theta.size(); ++j) theta(j) = lo(j) + (hi(j) - lo(j)) * unit(rng);
    }
    if (coarse)
      minimise(X_coarse, Y_coarse, &coarse_workspace, s, &theta, &result.coarse_evaluations);
    const double value = minimise(X, Y, &workspace, s, &theta, &result.evaluations);
    if (s == 0) {
      Kernel k0 = initial;
      k0.set_log_params(initial.log_params().cwiseMax(lo).cwiseMin(hi));
      const NlmlEvaluation e0 = EvaluateNlml(k0, X, Y, false, options.gp, &workspace);
      result.initial_nlml = e0.ok ? e0.value : std::numeric_limits<double>::infinity();
    }
    if (value < best) {
      best = value;
      result.best_start = s;
      result.kernel.set_log_params(theta);
    }
  }
  result.ok = std::isfinite(best);
  result.nlml = best;
  if (!result.ok) result.message = "no start gave a finite NLML; " + result.message;
  return result;
}

std::vector<HyperparameterFitResult> FitGroupHyperparameters(const MultiOutputGp& gp,
                                                             const HyperparameterFitOptions& options,
                                                             const std::vector<bool>& which) {
  std::string error;
  if (!options.IsValid(&error)) {
    throw std::invalid_argument("FitHyperparameters: " + error);
  }
  const int groups = gp.num_groups();
  if (!which.empty() && static_cast<int>(which.size()) != groups) {
    throw std::invalid_argument("FitHyperparameters: `which` must have " + std::to_string(groups) +
                                " entries, got " + std::to_string(which.size()));
  }
  std::vector<HyperparameterFitResult> results(
      groups, HyperparameterFitResult{gp.group(0).kernel(), false, 0.0, 0.0, -1, 0, 0, 0, {}});
  internal::ForEachTask(groups, options.num_threads, [&](int g) {
    const GaussianProcess& group = gp.group(g);
    if (!which.empty() && !which[g]) {
      results[g] =
          HyperparameterFitResult{group.kernel(), true, 0.0, 0.0, -1, 0, 0, 0, "not refitted"};
      return;
    }
    const Eigen::MatrixXd X = group.inputs();
    const Eigen::MatrixXd Y = group.targets();
    results[g] = FitHyperparameters(group.kernel(), X, Y, options, g);
  });
  return results;
}

std::vector<HyperparameterFitResult> FitHyperparameters(MultiOutputGp& gp,
                                                        const HyperparameterFitOptions& options,
                                                        FactorReport* report,
                                                        const std::vector<bool>& which) {
  std::vector<HyperparameterFitResult> results = FitGroupHyperparameters(gp, options, which);
  std::vector<Kernel> kernels;
  for (const auto& r : results) kernels.push_back(r.kernel);
  const FactorReport r = gp.SetKernels(kernels, options.num_threads);
  if (report != nullptr) *report = r;
  return results;
}

}  // namespace twincal::calib
