// SPDX-License-Identifier: MIT
// Loading robots from URDF (urdfdom) or DH YAML files, and exporting any model to URDF.
//
// DH YAML format (docs/robot_formats.md has the full reference):
//
//   name: wam7                 # required
//   convention: standard_dh    # the only value accepted
//   base_link: base            # optional, default "base"
//   tool_link: tool            # optional, default "tool"
//   base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}   # optional X_base_frame0 (m, rad)
//   tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}   # optional X_framen_tool (m, rad)
//   geometry: wam7.urdf        # optional: collision/visual shapes of an equivalent URDF
//                              # (same body names), relative to this file
//   joints:                    # one entry per joint, base to tool
//     - name: j1               # required, unique
//       type: revolute         # revolute | prismatic | continuous
//       d: 0.0                 # m, required
//       a: 0.0                 # m, required
//       alpha: -1.5707963      # rad, required
//       theta: 0.0             # rad, joint-angle offset, default 0
//       lower: -2.6            # rad or m, required unless continuous
//       upper: 2.6
//       velocity: 1.0          # optional, rad/s or m/s
//       effort: 10.0           # optional, N m or N
//       link: link1            # optional name of the body moved, default "<name>_link"
//       mass: 1.2              # optional, kg (body of this joint)
//       com: [0, 0, 0]         # optional, m, in the body frame (the joint frame: DH frame
//                              # i-1 rotated by theta_i, as the URDF link frame)
//       inertia: [ixx, iyy, izz, ixy, ixz, iyz]   # optional, kg m^2 about the COM
//       radius: 0.04           # optional, m: a cylinder collider along the link offsets
#pragma once

#include <string>
#include <vector>

#include "twincal/kinematics/robot_model.h"

namespace twincal::kinematics {

struct LoadOptions {
  std::string base_link;  ///< empty: the URDF root link
  std::string tool_link;  ///< empty: the single leaf below the base (error if several)
  /// Folders searched for package://NAME/... URIs (DIR/NAME/...), before ROS_PACKAGE_PATH.
  std::vector<std::string> package_path;
  /// If true, an unresolvable mesh URI is an error (the twin needs meshes); kinematics
  /// alone leaves Geometry::mesh_path empty instead.
  bool require_meshes = false;
};

/// Loads a URDF file. Throws ModelError naming the file, line, link or joint on bad input.
RobotModel LoadUrdfFile(const std::string& path, const LoadOptions& options = {});

/// Loads URDF text. `source_name` names it in errors; relative mesh paths and the
/// package ancestor search start at `base_dir` (may be empty).
RobotModel LoadUrdfString(const std::string& xml, const LoadOptions& options = {},
                          const std::string& source_name = "<string>",
                          const std::string& base_dir = "");

/// Loads a DH YAML robot (format above). Throws ModelError with file:line: field.
RobotModel LoadDhYamlFile(const std::string& path, const LoadOptions& options = {});
RobotModel LoadDhYamlString(const std::string& yaml, const LoadOptions& options = {},
                            const std::string& source_name = "<string>");

/// Loads a URDF (.urdf, .xml) or a DH YAML (.yaml, .yml) file by its extension.
RobotModel LoadRobot(const std::string& path, const LoadOptions& options = {});

/// URDF text of the model: one link per body, one joint per movable joint with its origin
/// (offsets folded into the origin), a fixed joint to the tool link, inertials and
/// geometry. The FK of the export equals the model's to rounding (1e-12).
std::string ExportUrdf(const RobotModel& model);

/// Resolves a mesh URI the ROS way. package://NAME/rest: DIR/NAME/rest for each DIR of
/// `package_path`, then of ROS_PACKAGE_PATH (colon-separated), then an ancestor folder of
/// `base_dir` named NAME. file:///abs and plain paths (relative to base_dir).
/// Returns the absolute path of an existing file, or an empty string.
std::string ResolveMeshUri(const std::string& uri, const std::string& base_dir,
                           const std::vector<std::string>& package_path);

/// The folders ResolveMeshUri searches for package URIs, for error messages.
std::vector<std::string> EffectivePackagePath(const std::vector<std::string>& package_path);

}  // namespace twincal::kinematics
