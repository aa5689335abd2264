// SPDX-License-Identifier: MIT
#include "twincal/calib/candidate_pool.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace twincal::calib {
namespace {

constexpr int kPrimes[] = {2,  3,  5,  7,  11, 13, 17, 19, 23, 29,
                           31, 37, 41, 43, 47, 53, 59, 61, 67, 71};

double RadicalInverse(std::uint64_t i, int base) {
  double result = 0.0, f = 1.0 / base;
  while (i > 0) {
    result += f * static_cast<double>(i % base);
    i /= base;
    f /= base;
  }
  return result;
}

}  // namespace

Eigen::MatrixXd HaltonPoints(int dimension, int count, std::uint64_t seed, int skip) {
  if (dimension < 1 || dimension > static_cast<int>(std::size(kPrimes))) {
    throw std::invalid_argument("HaltonPoints: dimension must be in [1, 20], got " +
                                std::to_string(dimension));
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd shift(dimension);
  for (int k = 0; k < dimension; ++k) shift[k] = u(rng);
  Eigen::MatrixXd P(dimension, count);
  for (int i = 0; i < count; ++i) {
    for (int k = 0; k < dimension; ++k) {
      const double v = RadicalInverse(static_cast<std::uint64_t>(i + skip), kPrimes[k]) + shift[k];
      P(k, i) = v - std::floor(v);
    }
  }
  return P;
}

Eigen::MatrixXd PoolBox(const kinematics::RobotModel& model, double range_fraction) {
  Eigen::MatrixXd box(model.num_joints(), 2);
  for (int i = 0; i < model.num_joints(); ++i) {
    const auto& j = model.joints()[i];
    const double lo = std::isfinite(j.lower) ? j.lower : -M_PI;
    const double hi = std::isfinite(j.upper) ? j.upper : M_PI;
    const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo) * range_fraction;
    box(i, 0) = mid - half;
    box(i, 1) = mid + half;
  }
  return box;
}

bool PoolRefinementOptions::IsValid(std::string* why) const {
  std::string error;
  if (!enabled) return true;
  if (centers < 1 || per_center < 1) {
    error = "pool refinement: centers and per_center must be >= 1, got " + std::to_string(centers) +
            " and " + std::to_string(per_center);
  } else if (!(radius > 0.0 && radius <= 1.0)) {
    error =
        "pool refinement: radius must be in (0, 1] (a fraction of each joint's pool range), got " +
        std::to_string(radius);
  }
  if (error.empty()) return true;
  if (why) *why = error;
  return false;
}

bool CandidatePoolOptions::IsValid(std::string* why) const {
  std::string error;
  if (size < 1) {
    error = "CandidatePoolOptions: size must be >= 1, got " + std::to_string(size);
  } else if (!(range_fraction > 0.0 && range_fraction <= 1.0)) {
    error = "CandidatePoolOptions: range_fraction must be in (0, 1], got " +
            std::to_string(range_fraction);
  } else if (static_cast<long long>(size) * std::max(1, max_draws_factor) >
             std::numeric_limits<int>::max()) {
    error = "CandidatePoolOptions: size * max_draws_factor must fit an int, got " +
            std::to_string(size) + " * " + std::to_string(max_draws_factor);
  } else if (!refine.IsValid(&error)) {
    error = "CandidatePoolOptions: " + error;
  }
  if (error.empty()) return true;
  if (why) *why = error;
  return false;
}

CandidatePool MakeCandidatePool(const kinematics::RobotModel& model,
                                const CandidatePoolOptions& options,
                                const std::function<bool(const Eigen::VectorXd&)>& is_safe) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("MakeCandidatePool: " + why);
  const int n = model.num_joints();
  const Eigen::MatrixXd box = PoolBox(model, options.range_fraction);
  const int max_draws = options.size * std::max(1, options.max_draws_factor);
  CandidatePool pool;
  pool.q.resize(n, options.size);
  int kept = 0;
  constexpr int kChunk = 1024;
  while (kept < options.size && pool.drawn < max_draws) {
    const int count = std::min(kChunk, max_draws - pool.drawn);
    const Eigen::MatrixXd U = HaltonPoints(n, count, options.seed, 20 + pool.drawn);
    for (int c = 0; c < count && kept < options.size; ++c) {
      ++pool.drawn;
      const Eigen::VectorXd q = box.col(0) + (box.col(1) - box.col(0)).cwiseProduct(U.col(c));
      if (is_safe && !is_safe(q)) {
        ++pool.rejected_unsafe;
        continue;
      }
      pool.q.col(kept++) = q;
    }
  }
  pool.q.conservativeResize(n, kept);
  return pool;
}

}  // namespace twincal::calib
