// SPDX-License-Identifier: MIT
// The hold-out test set of a run: random safe configurations and the paper's line along x,
// scored against the simulator's truth (never shown to the calibrator).
#pragma once

#include <string>
#include <vector>

#include "scenario.h"
#include "sim_source.h"
#include "twincal/calib/calibrator.h"

namespace twincal::app {

struct HoldOutSet {
  calib::TestSet set;
  int line_begin = 0;          ///< index of the first line point in set
  int line_count = 0;          ///< 0 without a line
  std::vector<double> line_s;  ///< signed distance of each line point from the centre (m)
  std::vector<Eigen::Vector3d> line_target;  ///< nominal tool position asked of the IK (m)
  int line_skipped_unsafe = 0;    ///< line points left out: unsafe on the distorted arm
  std::string line_first_unsafe;  ///< which, and why, for messages
  /// Test poses left out because the simulator had no settled truth there
  /// (calib::MeasurementFailed: a scored pose must have a truth), and the last message.
  int truth_failed = 0;
  std::string truth_last_failure;
};

/// Builds the test set: test_set.size Halton configurations (seeded by TestSetSeed, inside
/// the pool box, safe), then the line. Line points that are unsafe on the distorted arm are
/// left out (counted), as are test poses whose truth does not settle (truth_failed); throws
/// std::runtime_error when the line cannot be followed (IK does not converge, a point is out
/// of the limits), all of it is unsafe, or no test pose has a settled truth.
HoldOutSet BuildHoldOutSet(const Scenario& scenario, const kinematics::RobotModel& nominal,
                           SimulatedSource& source);

/// Position-only damped least-squares IK on `model` from q0; returns false when the
/// residual stays above tolerance (m) after max_iterations. q stays inside the limits.
bool SolvePositionIk(const kinematics::RobotModel& model, const Eigen::Vector3d& p_target,
                     Eigen::VectorXd* q, double tolerance = 1e-10, int max_iterations = 200);

}  // namespace twincal::app
