// SPDX-License-Identifier: MIT
#include "twincal/calib/parametric_refresh.h"

namespace twincal::calib {

kinematics::RobotModel IdentifyParametric(const kinematics::RobotModel& /*nominal*/,
                                          const kinematics::RobotModel& current,
                                          const std::vector<Measurement>& /*measurements*/,
                                          ResidualOutputs /*outputs*/) {
  return current;  // wired to the parametric calibration in the next step
}

}  // namespace twincal::calib
