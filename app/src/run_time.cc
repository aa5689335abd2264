// SPDX-License-Identifier: MIT
#include "run_time.h"

#include <algorithm>
#include <cstdio>
#include <regex>
#include <stdexcept>
#include <utility>
#include <vector>

#include "twincal/calib/geometric_parameters.h"
#include "twincal/calib/pool_posterior.h"
#include "twincal/calib/residual_model.h"

namespace twincal::app {
namespace {

// Seconds per unit of work of each term in run_time.h, fitted on the development machine
// (2 cores) to the `timings.phases` of scenarios/wam7.yaml at 300, oceanwaters6.yaml at 600
// and wam7_real.yaml at 100 (docs/performance.md, "Time estimate").
constexpr double kPoolRate = 1.6e-9;           // s per G M N^2 / 2 (V is read once a step)
constexpr double kFitRate = 3.5e-9;            // s per G S k^3 of a marginal-likelihood fit
constexpr double kRebuildRate = 1.5e-10;       // s per G k^2 M of a pool rebuild
constexpr double kScoreRate = 7e-9;            // s per G T N^2 / 2
constexpr double kParametricRate = 7e-7;       // s per k (P + 10)^2 of a MAP solve
constexpr double kPoolJacobianRate = 3.5e-6;   // s per M (P + 10) of the pool's J Sigma J^T
constexpr double kSettleRate = 3e-4;           // s per twin Measure per joint
constexpr double kSolvesPerRefresh = 3.0;      // the load fixed point: max_load_passes + 1

// Geometric unknowns (DH: 4 per joint, origins: 7 per joint + 6) plus frame and marker and
// the physical terms switched on.
double ParametricUnknowns(const Scenario& s, const kinematics::RobotModel& nominal) {
  const auto& p = s.calibrator.parametric;
  const double d = nominal.num_joints();
  double P = calib::NumGeometricParameters(nominal, calib::ParameterSet::kAuto);
  if (p.estimate_X_meas_base) P += 6;
  if (p.estimate_p_tool_marker) P += 3;
  if (p.physics.joint_compliance) P += d;
  if (p.physics.link_bending) P += 2.0 * d;
  if (p.physics.payload) P += 4;
  if (p.physics.backlash) P += d;
  return P;
}

}  // namespace

RunTimeEstimate EstimateRunTime(const Scenario& s, const kinematics::RobotModel& nominal) {
  const int num_joints = nominal.num_joints();
  const auto& c = s.calibrator;
  const double N = c.budget;
  const double M = static_cast<double>(c.pool.size) * (c.pool.refine.enabled ? 2.0 : 1.0);
  const double d = num_joints;
  const double T = static_cast<double>(s.test_set.random_size) +
                   (s.test_set.line.enabled ? s.test_set.line.points : 0);
  const bool gp = c.model != calib::ModelKind::kParametric;
  const double G = c.residual.gp.shared_kernel ? 1.0 : calib::NumOutputs(c.residual.outputs);
  const double S = std::max(1, c.residual.fit.num_starts);
  RunTimeEstimate e;
  if (gp) {
    // The update is bandwidth bound: its time scales with the bytes of V it reads.
    const double storage = static_cast<double>(calib::BytesPerEntry(c.pool_storage)) /
                           static_cast<double>(calib::BytesPerEntry(calib::PoolStorage::kFloat64));
    e.pool_seconds = storage * kPoolRate * G * M * (N * N / 2 + 10 * N * d);
    e.score_seconds = kScoreRate * G * T * N * N / 2;
    if (c.refit_every > 0) {
      for (double k = c.refit_every; k <= std::min<double>(N, c.refit_until); k += c.refit_every)
        e.refit_seconds += G * (kFitRate * S * k * k * k + kRebuildRate * k * k * M);
    }
  }
  if (c.model != calib::ModelKind::kNonparametric) {
    const double P = ParametricUnknowns(s, nominal) + 10;
    const int every = std::max(1, c.parametric_every);
    // gp-ucb and ei rank the pool on the whole posterior: the pool's prediction Jacobians
    // at every refresh (parametric_posterior.h).
    const bool pool_jacobians = c.select_on_full_posterior &&
                                (s.strategy.name == "gp-ucb" || s.strategy.name == "ei");
    for (double k = 1; k <= N; ++k) {
      if (k > every && static_cast<long long>(k) % every != 0) continue;
      e.parametric_seconds += kParametricRate * kSolvesPerRefresh * k * P * P;
      if (pool_jacobians) e.parametric_seconds += kPoolJacobianRate * M * P;
    }
  }
  // The hold-out truth is measured twice a pose (approached from below), the loop's once.
  if (s.simulator == "bullet") e.simulation_seconds = kSettleRate * (N + 2 * T) * d;
  return e;
}

void CheckRunFitsInTime(const Scenario& s, const kinematics::RobotModel& nominal,
                        double limit_seconds, const std::string& what_limit) {
  if (limit_seconds <= 0) return;
  const RunTimeEstimate e = EstimateRunTime(s, nominal);
  if (e.total() <= limit_seconds) return;
  std::vector<std::pair<double, std::string>> parts = {
      {e.pool_seconds, "pool posterior (budget^2 x calibrator.pool.size)"},
      {e.refit_seconds, "hyperparameter refits (refit_every, refit_until)"},
      {e.score_seconds, "hold-out scoring (test_set.size x budget^2)"},
      {e.parametric_seconds, "parametric identification (parametric_every, physics)"},
      {e.simulation_seconds, "twin simulation"}};
  std::sort(parts.begin(), parts.end(), [](const auto& a, const auto& b) { return a > b; });
  std::string detail;
  for (const auto& [seconds, what] : parts) {
    if (seconds < 0.05 * e.total()) break;
    detail += (detail.empty() ? "" : ", ") + what + " " + FormatDuration(seconds);
  }
  throw std::invalid_argument(s.path + ": the run would take about " + FormatDuration(e.total()) +
                              " (" + detail + "), more than " + what_limit + " (" +
                              FormatDuration(limit_seconds) +
                              "); lower budget, calibrator.pool.size or test_set.size, or give "
                              "more time");
}

double ParseDuration(const std::string& text, const std::string& flag) {
  static const std::regex kForm(
      R"(^(?:(\d{1,9})-(\d{1,9})(?::(\d{1,9})(?::(\d{1,9}))?)?|(\d{1,9})(?::(\d{1,9})(?::(\d{1,9}))?)?)$)");
  std::smatch m;
  const std::string forms =
      " (expected minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS, e.g. 30 or 2:00:00)";
  if (!std::regex_match(text, m, kForm))
    throw std::invalid_argument(flag + ": '" + text.substr(0, 64) + "' is not a duration" + forms);
  auto num = [&](int i) { return m[i].matched ? std::stod(m[i].str()) : 0.0; };
  double total = 0;  // seconds
  if (m[1].matched) {
    const double days = num(1), h = num(2), mi = num(3), sec = num(4);
    if (h >= 24 || mi >= 60 || sec >= 60)
      throw std::invalid_argument(flag + ": '" + text + "': hours must be below 24 and minutes " +
                                  "and seconds below 60 after a day count" + forms);
    total = ((days * 24 + h) * 60 + mi) * 60 + sec;
  } else if (m[7].matched) {  // HH:MM:SS
    if (num(6) >= 60 || num(7) >= 60)
      throw std::invalid_argument(flag + ": '" + text + "': minutes and seconds must be below 60" +
                                  forms);
    total = (num(5) * 60 + num(6)) * 60 + num(7);
  } else {  // MM or MM:SS
    if (m[6].matched && num(6) >= 60)
      throw std::invalid_argument(flag + ": '" + text + "': seconds must be below 60" + forms);
    total = num(5) * 60 + num(6);
  }
  if (total <= 0) throw std::invalid_argument(flag + ": '" + text + "' is zero" + forms);
  return total;
}

std::string FormatDuration(double seconds) {
  char buf[48];
  if (seconds < 120) {
    std::snprintf(buf, sizeof buf, "%.3g s", seconds);
  } else if (seconds < 7200) {
    std::snprintf(buf, sizeof buf, "%.3g min", seconds / 60);
  } else if (seconds < 2 * 86400) {
    std::snprintf(buf, sizeof buf, "%.3g h", seconds / 3600);
  } else {
    std::snprintf(buf, sizeof buf, "%.3g days", seconds / 86400);
  }
  return buf;
}

}  // namespace twincal::app
