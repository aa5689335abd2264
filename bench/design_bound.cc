// SPDX-License-Identifier: MIT
// How much better than random can any choice of measurement poses be for the parametric
// model? A bound in the linear-Gaussian approximation (issue 12, docs/reproduction.md).
//
// For a scenario and seed: the twin the scenario builds for that seed measures `fit` pool
// candidates, the parametric model of the scenario's calibrator (its priors and physical
// terms) is fitted to them, and its prediction Jacobians J(q) = d p_meas_marker / d theta
// (3 x k over the k estimated entries, m per unit of each entry) at that estimate stand for
// the arm's. A design D of n poses then leaves the posterior covariance
//     Sigma_D = (Sigma_0^-1 + sum_{x in D} J_x^T J_x / sigma^2)^-1
// (Sigma_0 the calibrator's prior, diagonal; sigma the sensor's position sigma, m), and an
// expected hold-out position RMS of
//     e(D) = sqrt( (1/T) sum_t tr(J_t Sigma_D J_t^T) )   (m)
// over the scenario's T test poses (the twin's noise-free truth is what scoring compares
// against, so there is no noise term). Two designs are compared from the same pool:
//   random  the pool in an order drawn from the seed;
//   greedy  each pose the candidate that most lowers e(D)^2 on the test poses themselves,
//           tr(S_x^-1 J_x Sigma A Sigma J_x^T) with S_x = J_x Sigma J_x^T + sigma^2 I and
//           A = sum_t J_t^T J_t: the greedy I-optimal design, told the test set. No
//           selection that does not know the test poses does better than it in this model,
//           to the greedy's own gap from the optimum. With --reference pool it is told
//           256 pool candidates instead (ones the random design does not take), as ivr's
//           default reference set: what an I-optimal selection that knows only the pool box
//           reaches.
// Both curves are exact for the linearised model; the measured runs add what it leaves out
// (the fit's basins, the backlash side switching at a few test poses).
//
// Usage: design_bound SCENARIO [--seeds 10] [--first-seed 1] [--budget B] [--fit 300]
//                     [--reference test|pool]
// Prints, per seed and as medians, e at 25/50/75/100% of the budget for both designs and the
// measurements each needs to reach 2, 1.5 and 1.1 e*, e* = the greedy design's median e at
// the budget.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "scenario.h"
#include "sim_source.h"
#include "test_set.h"
#include "twincal/calib/calibrator.h"
#include "twincal/calib/candidate_pool.h"
#include "twincal/kinematics/robot_io.h"

namespace {

constexpr int kPoolReference = 256;  // R of --reference pool, as ivr's default reference_size

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using twincal::app::Scenario;

// The linear-Gaussian model of one seed: k estimated entries, Jacobians over them.
struct LinearModel {
  VectorXd prior_precision;  // k, 1 / sigma_0^2 (0: no prior)
  MatrixXd J_pool;           // 3 M x k
  MatrixXd J_test;           // 3 T x k
  double sigma = 0.0;        // m, per position axis
  Index line_begin = 0;      // test poses [line_begin, end) are the test line (none: end)
};

// Sigma = Lambda^-1 through the Jacobi-scaled Cholesky factor (Lambda spans 1e-2 to 1e12).
MatrixXd Inverse(const MatrixXd& Lambda) {
  const VectorXd d = Lambda.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const MatrixXd scaled = d.asDiagonal() * Lambda * d.asDiagonal();
  const Eigen::LLT<MatrixXd> llt(scaled);
  if (llt.info() != Eigen::Success) throw std::runtime_error("information matrix not SPD");
  return d.asDiagonal() * llt.solve(MatrixXd::Identity(Lambda.rows(), Lambda.cols())) *
         d.asDiagonal();
}

// Expected position RMS (m) over test poses [first, first + count) of the posterior with
// information Lambda (count -1: to the end).
double ExpectedRms(const LinearModel& lm, const MatrixXd& Lambda, Index first = 0,
                   Index count = -1) {
  if (count < 0) count = lm.J_test.rows() / 3 - first;
  if (count == 0) return 0.0;
  const MatrixXd Sigma = Inverse(Lambda);
  const auto J = lm.J_test.middleRows(3 * first, 3 * count);
  const double total = (J * Sigma).cwiseProduct(J).sum();
  return std::sqrt(std::max(0.0, total) / static_cast<double>(count));
}

// Information after the poses of `order`.
MatrixXd Information(const LinearModel& lm, const std::vector<int>& order) {
  MatrixXd Lambda = lm.prior_precision.asDiagonal();
  for (int j : order) {
    const auto Jx = lm.J_pool.middleRows(3 * j, 3);
    Lambda.noalias() += Jx.transpose() * Jx / (lm.sigma * lm.sigma);
  }
  return Lambda;
}

// e after each of the first `budget` poses of `order` (m).
std::vector<double> Curve(const LinearModel& lm, const std::vector<int>& order) {
  MatrixXd Lambda = lm.prior_precision.asDiagonal();
  std::vector<double> e;
  for (int j : order) {
    const auto Jx = lm.J_pool.middleRows(3 * j, 3);
    Lambda.noalias() += Jx.transpose() * Jx / (lm.sigma * lm.sigma);
    e.push_back(ExpectedRms(lm, Lambda));
  }
  return e;
}

// reference: 3 R x k Jacobians of the configurations whose e^2 the picks lower.
std::vector<int> GreedyOrder(const LinearModel& lm, const MatrixXd& reference, int budget) {
  const Index M = lm.J_pool.rows() / 3;
  const MatrixXd A = reference.transpose() * reference;
  MatrixXd Lambda = lm.prior_precision.asDiagonal();
  std::vector<bool> taken(static_cast<size_t>(M), false);
  std::vector<int> order;
  const double s2 = lm.sigma * lm.sigma;
  for (int n = 0; n < budget; ++n) {
    const MatrixXd Sigma = Inverse(Lambda);
    const MatrixXd G = Sigma * A * Sigma;
    const MatrixXd B = lm.J_pool * Sigma;  // 3 M x k
    const MatrixXd C = lm.J_pool * G;      // 3 M x k
    double best = -1.0;
    int pick = -1;
    for (Index j = 0; j < M; ++j) {
      if (taken[static_cast<size_t>(j)]) continue;
      const auto Jx = lm.J_pool.middleRows(3 * j, 3);
      Eigen::Matrix3d S = B.middleRows(3 * j, 3) * Jx.transpose();
      S.diagonal().array() += s2;
      const Eigen::Matrix3d Cx = C.middleRows(3 * j, 3) * Jx.transpose();
      const double reduction = S.ldlt().solve(Cx).trace();
      if (reduction > best) {
        best = reduction;
        pick = static_cast<int>(j);
      }
    }
    taken[static_cast<size_t>(pick)] = true;
    order.push_back(pick);
    const auto Jx = lm.J_pool.middleRows(3 * pick, 3);
    Lambda.noalias() += Jx.transpose() * Jx / s2;
  }
  return order;
}

LinearModel BuildModel(const Scenario& s, int fit, MatrixXd* pool_q) {
  namespace calib = twincal::calib;
  const twincal::kinematics::RobotModel nominal =
      twincal::kinematics::LoadRobot(s.robot_file, s.load);
  std::unique_ptr<twincal::app::SimulatedSource> source = twincal::app::MakeSource(s, nominal);
  const twincal::app::HoldOutSet holdout = twincal::app::BuildHoldOutSet(s, nominal, *source);
  const calib::CandidatePool pool = calib::MakeCandidatePool(
      nominal, s.calibrator.pool, [&](const VectorXd& q) { return source->IsSafe(q, nullptr); });
  const Index M = pool.q.cols();
  if (fit > M) throw std::runtime_error("--fit exceeds the pool");
  // The linearisation point: the model fitted to the last `fit` candidates, measured.
  std::vector<calib::Measurement> measured;
  for (int j = 0; j < fit; ++j) measured.push_back(source->Measure(pool.q.col(M - 1 - j)));
  calib::CalibratorOptions co = s.calibrator;
  co.model = calib::ModelKind::kParametric;
  calib::Calibrator calibrator(nominal, co);
  calibrator.FitOffline(measured);
  const calib::ParametricEstimate& est = calibrator.estimate();
  if (est.all_values.size() == 0) throw std::runtime_error("the parametric fit gave no estimate");

  std::vector<Index> estimated;
  for (Index i = 0; i < est.all_values.size(); ++i)
    if (est.covariance(i, i) > 0.0) estimated.push_back(i);
  const auto keep = [&](const MatrixXd& J) -> MatrixXd { return J(Eigen::all, estimated); };
  LinearModel lm;
  lm.sigma = measured.front().sigma_position;
  if (!(lm.sigma > 0.0)) throw std::runtime_error("the sensor has no position sigma");
  lm.prior_precision.resize(static_cast<Index>(estimated.size()));
  for (size_t c = 0; c < estimated.size(); ++c) {
    const double sd = est.prior_stddev.size() > 0 ? est.prior_stddev(estimated[c]) : INFINITY;
    lm.prior_precision(static_cast<Index>(c)) = std::isfinite(sd) && sd > 0 ? 1.0 / (sd * sd) : 0.0;
  }
  *pool_q = pool.q.leftCols(M - fit);  // the candidates the designs choose from
  lm.J_pool = keep(est.PredictionJacobians(*pool_q, true));
  MatrixXd Qt(nominal.num_joints(), static_cast<Index>(holdout.set.q.size()));
  for (size_t t = 0; t < holdout.set.q.size(); ++t)
    Qt.col(static_cast<Index>(t)) = holdout.set.q[t];
  lm.J_test = keep(est.PredictionJacobians(Qt, true));
  lm.line_begin = holdout.line_count > 0 ? holdout.line_begin : Qt.cols();
  std::fprintf(stderr, "  %zu estimated entries, %lld candidates, %lld test poses, sigma %.3g m\n",
               estimated.size(), static_cast<long long>(pool_q->cols()),
               static_cast<long long>(Qt.cols()), lm.sigma);
  return lm;
}

// First n (1-based) with curve[n-1] <= level, or 0 when never.
int MeasurementsTo(const std::vector<double>& curve, double level) {
  for (size_t n = 0; n < curve.size(); ++n)
    if (curve[n] <= level) return static_cast<int>(n + 1);
  return 0;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: design_bound SCENARIO [--seeds 10] [--first-seed 1] [--budget B] "
                 "[--fit 300] [--reference test|pool]\n");
    return 2;
  }
  int seeds = 10, first = 1, budget = 0, fit = 300;
  bool told_test_set = true;
  for (int i = 2; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (i + 1 == argc) {
      std::fprintf(stderr, "design_bound: %s: expected a value after it\n", flag.c_str());
      return 2;
    }
    if (flag == "--reference") {
      const std::string v = argv[i + 1];
      if (v != "test" && v != "pool") {
        std::fprintf(stderr, "design_bound: --reference: expected test or pool, got '%s'\n",
                     v.c_str());
        return 2;
      }
      told_test_set = v == "test";
      continue;
    }
    char* end = nullptr;
    const long parsed = std::strtol(argv[i + 1], &end, 10);
    const int value = *end == '\0' && parsed <= 1000000 ? static_cast<int>(parsed) : 0;
    if (value < 1) {
      std::fprintf(stderr, "design_bound: %s: expected an integer in 1..1000000, got '%s'\n",
                   flag.c_str(), argv[i + 1]);
      return 2;
    }
    if (flag == "--seeds")
      seeds = value;
    else if (flag == "--first-seed")
      first = value;
    else if (flag == "--budget")
      budget = value;
    else if (flag == "--fit")
      fit = value;
    else {
      std::fprintf(stderr, "design_bound: unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  try {
    std::vector<std::vector<double>> random_curves, greedy_curves;
    for (int seed = first; seed < first + seeds; ++seed) {
      Scenario s = twincal::app::LoadScenario(argv[1]);
      s.seed = static_cast<std::uint64_t>(seed);
      s.ApplySeeds();
      const int n = budget > 0 ? budget : s.calibrator.budget;
      if (n < 4) throw std::runtime_error("the budget must be >= 4, got " + std::to_string(n));
      std::fprintf(stderr, "seed %d\n", seed);
      MatrixXd pool_q;
      const LinearModel lm = BuildModel(s, fit, &pool_q);
      std::vector<int> order(static_cast<size_t>(pool_q.cols()));
      std::iota(order.begin(), order.end(), 0);
      std::mt19937_64 rng(s.StrategySeed());
      std::shuffle(order.begin(), order.end(), rng);
      MatrixXd reference = lm.J_test;
      if (!told_test_set) {  // R candidates of the pool that the random design does not take
        if (order.size() < static_cast<size_t>(n + kPoolReference))
          throw std::runtime_error("the pool is too small for --reference pool");
        reference.resize(3 * kPoolReference, lm.J_test.cols());
        for (int r = 0; r < kPoolReference; ++r)
          reference.middleRows(3 * r, 3) =
              lm.J_pool.middleRows(3 * order[static_cast<size_t>(n + r)], 3);
      }
      const std::vector<int> greedy = GreedyOrder(lm, reference, n);
      order.resize(static_cast<size_t>(n));
      random_curves.push_back(Curve(lm, order));
      greedy_curves.push_back(Curve(lm, greedy));
      const MatrixXd Lr = Information(lm, order), Lg = Information(lm, greedy);
      const Index lb = lm.line_begin, nl = lm.J_test.rows() / 3 - lb;
      std::printf(
          "seed %d at n: random design %.2f um on the random test poses, %.2f on the "
          "line (%lld); greedy %.2f, %.2f\n",
          seed, 1e6 * ExpectedRms(lm, Lr, 0, lb), 1e6 * ExpectedRms(lm, Lr, lb, nl),
          static_cast<long long>(nl), 1e6 * ExpectedRms(lm, Lg, 0, lb),
          1e6 * ExpectedRms(lm, Lg, lb, nl));
      const auto& r = random_curves.back();
      const auto& g = greedy_curves.back();
      std::printf(
          "seed %d: e (um) at n/4, n/2, 3n/4, n: random %.2f %.2f %.2f %.2f  greedy %.2f "
          "%.2f %.2f %.2f  greedy/random at n %.3f; greedy reaches random's e(n) at %d\n",
          seed, 1e6 * r[n / 4 - 1], 1e6 * r[n / 2 - 1], 1e6 * r[3 * n / 4 - 1], 1e6 * r[n - 1],
          1e6 * g[n / 4 - 1], 1e6 * g[n / 2 - 1], 1e6 * g[3 * n / 4 - 1], 1e6 * g[n - 1],
          g[n - 1] / r[n - 1], MeasurementsTo(g, r[n - 1]));
      std::fflush(stdout);
    }
    const size_t n = random_curves.front().size();
    std::vector<double> med_r(n), med_g(n);
    for (size_t k = 0; k < n; ++k) {
      std::vector<double> a, b;
      for (size_t s = 0; s < random_curves.size(); ++s) {
        a.push_back(random_curves[s][k]);
        b.push_back(greedy_curves[s][k]);
      }
      med_r[k] = Median(a);
      med_g[k] = Median(b);
    }
    const double e_star = med_g.back();
    double worst_r = 0.0, worst_g = 0.0;
    for (size_t s = 0; s < random_curves.size(); ++s) {
      worst_r = std::max(worst_r, random_curves[s].back());
      worst_g = std::max(worst_g, greedy_curves[s].back());
    }
    std::printf(
        "\nmedians over %zu seeds, budget %zu: random %.2f um (worst seed %.2f), greedy %.2f um "
        "(worst seed %.2f; %.3f x random)\n",
        random_curves.size(), n, 1e6 * med_r.back(), 1e6 * worst_r, 1e6 * e_star, 1e6 * worst_g,
        e_star / med_r.back());
    std::printf("| level | random | greedy | ratio |\n| --- | --- | --- | --- |\n");
    for (double f : {2.0, 1.5, 1.1}) {
      const int nr = MeasurementsTo(med_r, f * e_star), ng = MeasurementsTo(med_g, f * e_star);
      std::printf(
          "| %.1f e* (%.2f um) | %s | %s | %s |\n", f, 1e6 * f * e_star,
          nr ? std::to_string(nr).c_str() : "> budget",
          ng ? std::to_string(ng).c_str() : "> budget",
          nr && ng ? std::to_string(static_cast<double>(ng) / nr).substr(0, 5).c_str() : "-");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "design_bound: %s\n", e.what());
    return 1;
  }
  return 0;
}
