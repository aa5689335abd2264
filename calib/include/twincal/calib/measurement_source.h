// SPDX-License-Identifier: MIT
// Where measurements come from: the digital twin (adapted in app/) or a recorded log.
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>

#include "twincal/calib/measurement.h"

namespace twincal::calib {

/// Measure could not produce a measurement at q (the twin did not settle within its step
/// cap, or its simulation diverged): the pose is not a measurement. Calibrator::Run records
/// it (RunResult::failed_poses), skips it and goes on with another candidate.
class MeasurementFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A source of measurements at commanded configurations. The calibrator only ever calls
/// IsSafe on candidates and Measure on safe, in-limit configurations it chose.
class MeasurementSource {
 public:
  virtual ~MeasurementSource() = default;
  /// Commands q (size n, rad or m), waits for the arm, reads the sensor. Throws
  /// MeasurementFailed when the arm gives no measurement at q.
  virtual Measurement Measure(const Eigen::VectorXd& q) = 0;
  /// True if moving to q is safe (no self or environment collision). `why` (may be null)
  /// receives the reason when it is not.
  virtual bool IsSafe(const Eigen::VectorXd& q, std::string* why) const = 0;
};

}  // namespace twincal::calib
