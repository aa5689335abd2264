// SPDX-License-Identifier: MIT
#include "twincal/calib/calibration_summary.h"

#include <sstream>

namespace twincal::calib {

const char* ToString(TerminationType type) {
  switch (type) {
    case TerminationType::kConvergence:
      return "CONVERGENCE";
    case TerminationType::kNoConvergence:
      return "NO_CONVERGENCE";
    case TerminationType::kFailure:
      return "FAILURE";
  }
  return "?";
}

std::string CalibrationSummary::BriefReport() const {
  std::ostringstream os;
  os << ToString(termination_type) << " after " << iterations << " iterations (" << message << "); "
     << num_measurements << " measurements, " << num_residuals << " residuals, " << num_estimated
     << " parameters estimated; cost " << initial_cost << " -> " << final_cost << "; RMS position "
     << rms_position << " m (max " << max_position << " m), rotation " << rms_rotation << " rad\n"
     << identifiability.Report();
  return os.str();
}

}  // namespace twincal::calib
