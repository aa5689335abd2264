// SPDX-License-Identifier: MIT
// Internal to kinematics/: the TinyXML pass over a URDF text before urdfdom reads it. It
// finds the line of every link and joint (for messages) and makes the checks urdfdom does
// not: finite numbers in every attribute, origins within 1e4 m, positive-definite inertias,
// non-zero axes, lower <= upper limits, names defined once, a tree (one parent per link, no
// cycle), at most 10000 elements. docs/robot_formats.md lists them.
#pragma once

#include <map>
#include <string>

namespace twincal::kinematics::internal {

/// Line numbers (1-based) of links and joints by name.
struct XmlIndex {
  std::map<std::string, int> link_line;
  std::map<std::string, int> joint_line;
};

/// Checks the URDF text `xml`; throws ModelError naming `source`, the line and the element
/// on the first problem.
XmlIndex CheckUrdfXml(const std::string& xml, const std::string& source);

}  // namespace twincal::kinematics::internal
