// SPDX-License-Identifier: MIT
#include "twincal/calib/candidate_refinement.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include "twincal/kinematics/seed_mixing.h"

namespace twincal::calib {
namespace {

constexpr std::uint64_t kRefineStream = 0x7265666e65ULL;  // "refne": apart from the Halton shift

}  // namespace

void CheckRefinementOptions(const PoolRefinementOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
}

std::vector<int> BestUntaken(const Eigen::VectorXd& score, const std::vector<bool>& taken, int k) {
  if (static_cast<Eigen::Index>(taken.size()) != score.size()) {
    throw std::invalid_argument("BestUntaken: " + std::to_string(score.size()) + " scores for " +
                                std::to_string(taken.size()) + " candidates");
  }
  std::vector<int> free;
  for (int i = 0; i < static_cast<int>(taken.size()); ++i) {
    if (!taken[i] && std::isfinite(score[i])) free.push_back(i);
  }
  const auto better = [&](int a, int b) {
    return score[a] > score[b] || (score[a] == score[b] && a < b);
  };
  const size_t kk = std::min(free.size(), static_cast<size_t>(std::max(k, 0)));
  std::partial_sort(free.begin(), free.begin() + kk, free.end(), better);
  free.resize(kk);
  return free;
}

RefinedCandidates RefineCandidates(const Eigen::MatrixXd& pool, const Eigen::VectorXd& score,
                                   const std::vector<bool>& taken, const Eigen::MatrixXd& box,
                                   const PoolRefinementOptions& options, std::uint64_t seed,
                                   int round,
                                   const std::function<bool(const Eigen::VectorXd&)>& is_safe) {
  PoolRefinementOptions o = options;
  o.enabled = true;
  CheckRefinementOptions(o);
  const Eigen::Index n = pool.rows();
  if (box.rows() != n || box.cols() != 2 || score.size() != pool.cols()) {
    throw std::invalid_argument("RefineCandidates: pool " + std::to_string(n) + " x " +
                                std::to_string(pool.cols()) + ", box " +
                                std::to_string(box.rows()) + " x " + std::to_string(box.cols()) +
                                ", " + std::to_string(score.size()) + " scores");
  }
  RefinedCandidates out;
  out.centers = BestUntaken(score, taken, o.centers);
  const Eigen::VectorXd sigma = o.radius * (box.col(1) - box.col(0));
  std::mt19937_64 rng(kinematics::MixSeed(kinematics::MixSeed(seed ^ kRefineStream) +
                                          static_cast<std::uint64_t>(round)));
  std::normal_distribution<double> normal(0.0, 1.0);
  out.q.resize(n, static_cast<Eigen::Index>(out.centers.size()) * o.per_center);
  Eigen::Index kept = 0;
  Eigen::VectorXd q(n);
  for (int c : out.centers) {
    for (int k = 0; k < o.per_center; ++k) {
      ++out.drawn;
      for (Eigen::Index i = 0; i < n; ++i) q[i] = pool(i, c) + sigma[i] * normal(rng);
      if ((q.array() < box.col(0).array()).any() || (q.array() > box.col(1).array()).any()) {
        ++out.rejected_out_of_box;
        continue;
      }
      if (is_safe && !is_safe(q)) {
        ++out.rejected_unsafe;
        continue;
      }
      out.q.col(kept++) = q;
    }
  }
  out.q.conservativeResize(n, kept);
  return out;
}

}  // namespace twincal::calib
