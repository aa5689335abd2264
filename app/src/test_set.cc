// SPDX-License-Identifier: MIT
#include "test_set.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "twincal/calib/candidate_pool.h"

namespace twincal::app {

bool SolvePositionIk(const kinematics::RobotModel& model, const Eigen::Vector3d& p_target,
                     Eigen::VectorXd* q, double tolerance, int max_iterations) {
  const Eigen::VectorXd lo = model.LowerLimits(), hi = model.UpperLimits();
  constexpr double kDamping = 1e-3;
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::Vector3d e = p_target - model.ToolPose(*q).translation();
    if (e.norm() < tolerance) return true;
    const Eigen::MatrixXd J = model.GeometricJacobian(*q).topRows<3>();
    const Eigen::Matrix3d A = J * J.transpose() + kDamping * kDamping * Eigen::Matrix3d::Identity();
    Eigen::VectorXd dq = J.transpose() * A.ldlt().solve(e);
    const double step = dq.cwiseAbs().maxCoeff();
    if (step > 0.2) dq *= 0.2 / step;
    *q = (*q + dq).cwiseMax(lo).cwiseMin(hi);
  }
  return (p_target - model.ToolPose(*q).translation()).norm() < tolerance;
}

namespace {

// The truth of every test pose; a pose without one (it does not settle) is left out of the
// set, and out of the line's lists when it is a line point.
void ScoreTruths(SimulatedSource& source, HoldOutSet* out) {
  HoldOutSet kept = *out;
  kept.set.q.clear();
  kept.line_s.clear();
  kept.line_target.clear();
  for (size_t i = 0; i < out->set.q.size(); ++i) {
    const bool line = static_cast<int>(i) >= out->line_begin;
    try {
      kept.set.X_meas_tool_true.push_back(source.TruePose(out->set.q[i]));
    } catch (const calib::MeasurementFailed& e) {
      ++kept.truth_failed;
      kept.truth_last_failure = e.what();
      if (!line) --kept.line_begin;
      continue;
    }
    kept.set.q.push_back(out->set.q[i]);
    if (line) {
      kept.line_s.push_back(out->line_s[i - out->line_begin]);
      kept.line_target.push_back(out->line_target[i - out->line_begin]);
    }
  }
  kept.line_count = static_cast<int>(kept.line_s.size());
  *out = std::move(kept);
}

}  // namespace

HoldOutSet BuildHoldOutSet(const Scenario& s, const kinematics::RobotModel& nominal,
                           SimulatedSource& source) {
  HoldOutSet out;
  const int n = nominal.num_joints();
  if (s.test_set.random_size > 0) {
    const Eigen::MatrixXd box = calib::PoolBox(nominal, s.calibrator.pool.range_fraction);
    const int want = s.test_set.random_size;
    int drawn = 0;
    for (int batch = 0; static_cast<int>(out.set.q.size()) < want && batch < 20; ++batch) {
      const int count = 2 * want;
      const Eigen::MatrixXd u = calib::HaltonPoints(n, count, s.TestSetSeed(), 20 + drawn);
      drawn += count;
      for (int j = 0; j < count && static_cast<int>(out.set.q.size()) < want; ++j) {
        Eigen::VectorXd q = box.col(0) + (box.col(1) - box.col(0)).cwiseProduct(u.col(j));
        if (!source.IsSafe(q, nullptr)) continue;
        out.set.q.push_back(q);
      }
    }
    if (static_cast<int>(out.set.q.size()) < want)
      throw std::runtime_error(s.path + ": test_set.size: only " +
                               std::to_string(out.set.q.size()) + " of " + std::to_string(want) +
                               " random test configurations are safe");
  }
  out.line_begin = static_cast<int>(out.set.q.size());
  if (s.test_set.line.enabled) {
    const auto& l = s.test_set.line;
    Eigen::VectorXd q(n);
    if (!l.center_q.empty()) {
      q = Eigen::Map<const Eigen::VectorXd>(l.center_q.data(), n);
    } else {
      const Eigen::MatrixXd box = calib::PoolBox(nominal, 1.0);
      q = 0.5 * (box.col(0) + box.col(1));
    }
    const Eigen::Vector3d p_center = nominal.ToolPose(q).translation();
    for (int k = 0; k < l.points; ++k) {
      const double sk = -0.5 * l.length + l.length * k / (l.points - 1);
      const Eigen::Vector3d target = p_center + sk * l.direction;
      if (!SolvePositionIk(nominal, target, &q)) {
        std::ostringstream os;
        os << s.path << ": test_set.line: point " << k << " (tool at [" << target.transpose()
           << "] m) is out of reach of the nominal arm from center_q; shorten the line or "
              "move center_q";
        throw std::runtime_error(os.str());
      }
      // A line point the (distorted) arm cannot reach safely is left out of the score.
      std::string why;
      if (!source.IsSafe(q, &why)) {
        ++out.line_skipped_unsafe;
        if (out.line_first_unsafe.empty()) {
          out.line_first_unsafe = "point " + std::to_string(k) + ": " + why;
        }
        continue;
      }
      out.set.q.push_back(q);
      out.line_s.push_back(sk);
      out.line_target.push_back(target);
    }
    out.line_count = static_cast<int>(out.line_s.size());
    if (out.line_count == 0) {
      throw std::runtime_error(s.path +
                               ": test_set.line: " + std::to_string(out.line_skipped_unsafe) +
                               " of " + std::to_string(l.points) + " points are unsafe (first, " +
                               out.line_first_unsafe + "); move test_set.line.center_q");
    }
  }
  ScoreTruths(source, &out);
  if (out.set.q.empty() && out.truth_failed > 0)
    throw std::runtime_error(s.path + ": no test pose has a settled truth (" +
                             std::to_string(out.truth_failed) +
                             " failed, the last: " + out.truth_last_failure + ")");
  return out;
}

}  // namespace twincal::app
