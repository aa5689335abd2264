// SPDX-License-Identifier: MIT
// Where measurements come from: the digital twin (adapted in app/) or a recorded log.
#pragma once

#include <Eigen/Core>
#include <string>

#include "twincal/calib/measurement.h"

namespace twincal::calib {

/// A source of measurements at commanded configurations. The calibrator only ever calls
/// IsSafe on candidates and Measure on safe, in-limit configurations it chose.
class MeasurementSource {
 public:
  virtual ~MeasurementSource() = default;
  /// Commands q (size n, rad or m), waits for the arm, reads the sensor.
  virtual Measurement Measure(const Eigen::VectorXd& q) = 0;
  /// True if moving to q is safe (no self or environment collision). `why` (may be null)
  /// receives the reason when it is not.
  virtual bool IsSafe(const Eigen::VectorXd& q, std::string* why) const = 0;
};

}  // namespace twincal::calib
