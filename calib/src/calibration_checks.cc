// SPDX-License-Identifier: MIT
#include "calibration_checks.h"

#include <sstream>
#include <stdexcept>

namespace twincal::calib::internal {

void CheckMeasurements(const kinematics::RobotModel& model,
                       const std::vector<Measurement>& measurements, const char* who) {
  if (measurements.empty()) {
    throw std::invalid_argument(std::string(who) + ": no measurements");
  }
  for (size_t k = 0; k < measurements.size(); ++k) {
    const Measurement& m = measurements[k];
    if (m.q.size() != model.num_joints() || !m.q.allFinite() ||
        !m.X_meas_tool.matrix().allFinite() || m.sigma_position < 0 || m.sigma_rotation < 0) {
      std::ostringstream os;
      os << who << ": measurement " << k << ": expected " << model.num_joints()
         << " finite joint values, a finite pose and sigmas >= 0; got q of size " << m.q.size()
         << ", sigma_position " << m.sigma_position << ", sigma_rotation " << m.sigma_rotation;
      throw std::invalid_argument(os.str());
    }
  }
}

std::vector<bool> CheckMask(const std::vector<bool>& mask, int size, const char* who) {
  if (mask.empty()) return std::vector<bool>(size, true);
  if (static_cast<int>(mask.size()) != size) {
    std::ostringstream os;
    os << who << ": mask has " << mask.size() << " entries, the parameter vector " << size;
    throw std::invalid_argument(os.str());
  }
  return mask;
}

ParameterBounds CheckBounds(const ParameterBounds& bounds, int size, const char* who) {
  if (bounds.size() == 0 && bounds.upper_delta.size() == 0) return ParameterBounds::Unbounded(size);
  std::string error;
  if (bounds.size() != size || !bounds.IsValid(&error)) {
    std::ostringstream os;
    os << who << ": bounds for " << bounds.size() << " entries, the parameter vector has " << size
       << (error.empty() ? "" : "; " + error);
    throw std::invalid_argument(os.str());
  }
  return bounds;
}

std::vector<std::string> Subset(const std::vector<std::string>& names,
                                const std::vector<int>& idx) {
  std::vector<std::string> out;
  for (const int i : idx) out.push_back(names[i]);
  return out;
}

}  // namespace twincal::calib::internal
