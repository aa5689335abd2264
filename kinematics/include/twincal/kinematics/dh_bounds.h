// SPDX-License-Identifier: MIT
// The one reader of the DH uncertainty files (urdf/<arm>.bounds.yaml, the paper's Table I),
// used by the twin's draw and the calibrator's box bounds alike. Format:
//
//   robot: wam7                         # optional; must equal model.name() when given
//   source: "Das and Burdick, Table I"  # optional, free text
//   units: {d: m, a: m, alpha: rad}     # optional; when given, exactly these units
//   joints:                             # one entry per joint of the model, any order
//     - {name: j1, d: 0.01, a: 0.01, alpha: 0.2, theta: 0.05}
//
// d, a (m) and alpha (rad) are required non-negative half-widths; theta (rad) is optional
// (unbounded when absent).
#pragma once

#include <Eigen/Core>
#include <string>

#include "twincal/kinematics/robot_model.h"

namespace twincal::kinematics {

/// Half-widths of `model`'s DH parameters, 4 per joint in the layout of
/// RobotModel::DhParameters ([d a alpha theta_offset], m and rad), joints matched by name;
/// +infinity for a theta the file does not give. `model` must have a DH table
/// (std::invalid_argument otherwise). Throws YamlErrors (a ModelError) listing every
/// "file:line: field: message" (unknown field or joint, missing joint, negative or
/// non-numeric bound).
Eigen::VectorXd LoadDhHalfWidths(const std::string& path, const RobotModel& model);
/// Same, from YAML text; `source_name` names it in errors.
Eigen::VectorXd LoadDhHalfWidthsString(const std::string& yaml, const RobotModel& model,
                                       const std::string& source_name = "<string>");

}  // namespace twincal::kinematics
