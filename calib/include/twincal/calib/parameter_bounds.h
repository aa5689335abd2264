// SPDX-License-Identifier: MIT
// Box bounds on geometric parameters, as deltas around the nominal values, and the loader of
// the shipped uncertainty files (urdf/<arm>.bounds.yaml, the paper's Table I).
#pragma once

#include <Eigen/Core>
#include <string>

#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// nominal + lower_delta <= parameter <= nominal + upper_delta, entry by entry, in the layout
/// of the parameter vector they bound (ParameterSet). Units of the parameters (m, rad).
/// +-infinity leaves an entry unbounded; lower_delta <= 0 <= upper_delta so that the nominal
/// is feasible.
struct ParameterBounds {
  Eigen::VectorXd lower_delta;
  Eigen::VectorXd upper_delta;

  /// size entries, all unbounded.
  static ParameterBounds Unbounded(int size);
  /// Symmetric bounds +-bound (bound >= 0, entries may be +inf).
  static ParameterBounds Symmetric(const Eigen::VectorXd& bound);

  int size() const { return static_cast<int>(lower_delta.size()); }
  /// False (and *error set) on size mismatch, NaN, or a bound excluding the nominal.
  bool IsValid(std::string* error) const;
};

/// The DH bounds of `model` from a urdf/<arm>.bounds.yaml file (kinematics/dh_bounds.h: format,
/// errors), symmetric, in the DH layout [d a alpha theta] per joint; a theta the file does not
/// give is unbounded.
ParameterBounds LoadDhBounds(const std::string& path, const kinematics::RobotModel& model);
/// Same, from YAML text; `source_name` names it in errors.
ParameterBounds LoadDhBoundsString(const std::string& yaml, const kinematics::RobotModel& model,
                                   const std::string& source_name = "<string>");

}  // namespace twincal::calib
