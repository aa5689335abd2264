// SPDX-License-Identifier: MIT
#include "twincal/calib/parameter_bounds.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "twincal/kinematics/dh_bounds.h"

namespace twincal::calib {

using kinematics::RobotModel;

ParameterBounds ParameterBounds::Unbounded(int size) {
  const double inf = std::numeric_limits<double>::infinity();
  return {Eigen::VectorXd::Constant(size, -inf), Eigen::VectorXd::Constant(size, inf)};
}

ParameterBounds ParameterBounds::Symmetric(const Eigen::VectorXd& bound) { return {-bound, bound}; }

bool ParameterBounds::IsValid(std::string* error) const {
  std::ostringstream os;
  if (lower_delta.size() != upper_delta.size()) {
    os << "lower_delta has " << lower_delta.size() << " entries, upper_delta "
       << upper_delta.size();
  } else {
    for (Eigen::Index i = 0; i < lower_delta.size(); ++i) {
      if (std::isnan(lower_delta[i]) || std::isnan(upper_delta[i]) || lower_delta[i] > 0 ||
          upper_delta[i] < 0) {
        os << "entry " << i << ": expected lower_delta <= 0 <= upper_delta, got [" << lower_delta[i]
           << ", " << upper_delta[i] << "]";
        break;
      }
    }
  }
  if (os.str().empty()) return true;
  if (error) *error = os.str();
  return false;
}

ParameterBounds LoadDhBoundsString(const std::string& yaml, const RobotModel& model,
                                   const std::string& source_name) {
  return ParameterBounds::Symmetric(kinematics::LoadDhHalfWidthsString(yaml, model, source_name));
}

ParameterBounds LoadDhBounds(const std::string& path, const RobotModel& model) {
  return ParameterBounds::Symmetric(kinematics::LoadDhHalfWidths(path, model));
}

}  // namespace twincal::calib
