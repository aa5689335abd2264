// SPDX-License-Identifier: MIT
// A serial kinematic chain from a base link to a tool link, with inertials and geometry.
//
// The chain has n movable joints (revolute, continuous, prismatic) and n + 1 bodies. Body 0 is
// the base; body i (1..n) is the child of joint i. A body frame is the frame of the joint that
// moves it (URDF convention). Fixed joints are folded: their transforms go into the next
// movable joint's origin (or the tool transform), their inertials and geometry into the body
// they are rigidly attached to. The pose of the tool in the base frame is
//
//   X_base_tool(q) = prod_i [ X_{i-1}_Ji * M_i(q_i + offset_i) ] * X_n_tool,
//
// with X_{i-1}_Ji the joint origin (xyz in m, rpy in rad, parent body frame), M_i a rotation
// about (revolute) or a translation along (prismatic) the unit axis given in the joint frame,
// and offset_i a constant added to the command (rad or m; an encoder offset).
//
// A model loaded from a DH table (LoadDhYamlFile, robot_io.h) keeps its table: its joint
// origins are derived from it (standard DH, the paper's first equation), so that both
// parameterisations stay consistent.
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "twincal/kinematics/pose.h"

namespace twincal::kinematics {

enum class JointType { kRevolute, kContinuous, kPrismatic };

/// Mass properties of a body: mass (kg), centre of mass p_body_com (m, body frame) and the
/// inertia tensor about the centre of mass, expressed in body axes (kg m^2).
struct Inertial {
  double mass = 0.0;
  Eigen::Vector3d p_body_com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d I_com_body = Eigen::Matrix3d::Zero();
};

enum class GeometryType { kBox, kCylinder, kSphere, kMesh };

/// A collision or visual shape rigidly attached to a body.
struct Geometry {
  GeometryType type = GeometryType::kBox;
  /// Box: full extents x, y, z (m). Cylinder: radius, length along its z axis (m), 0.
  /// Sphere: radius, 0, 0. Mesh: unused.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  std::string mesh_uri;      ///< as written in the URDF (package://, file:// or a path)
  std::string mesh_path;     ///< resolved absolute path, empty when it could not be resolved
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();  ///< URDF <mesh scale>
  Eigen::Isometry3d X_body_geometry = Eigen::Isometry3d::Identity();
  std::string link;          ///< URDF link it came from (a folded link keeps its name)
};

struct Body {
  std::string name;  ///< the URDF link moved by the joint (or the base link)
  Inertial inertial;  ///< including every link folded into it
  std::vector<Geometry> collisions;
  std::vector<Geometry> visuals;
};

struct Joint {
  std::string name;
  JointType type = JointType::kRevolute;
  Eigen::Vector3d origin_xyz = Eigen::Vector3d::Zero();  ///< m, parent body frame
  Eigen::Vector3d origin_rpy = Eigen::Vector3d::Zero();  ///< rad
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();       ///< unit, joint frame
  double lower = -std::numeric_limits<double>::infinity();  ///< rad or m
  double upper = std::numeric_limits<double>::infinity();   ///< rad or m
  double velocity_limit = 0.0;  ///< rad/s or m/s, 0 when not given
  double effort_limit = 0.0;    ///< N m or N, 0 when not given
  double offset = 0.0;          ///< added to the command: rad or m

  Eigen::Isometry3d Origin() const { return IsometryFromXyzRpy(origin_xyz, origin_rpy); }
};

/// One row of a standard DH table (paper eq. 1): T = Rz(theta) Tz(d) Tx(a) Rx(alpha).
/// Revolute: theta = q + theta_offset. Prismatic: d_total = d + q, theta = theta_offset.
struct DhRow {
  std::string name;
  JointType type = JointType::kRevolute;
  double d = 0.0;             ///< m
  double a = 0.0;             ///< m
  double alpha = 0.0;         ///< rad
  double theta_offset = 0.0;  ///< rad
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  double velocity_limit = 0.0;
  double effort_limit = 0.0;
};

/// A DH table with a fixed base transform before frame 0 and a tool transform after frame n.
struct DhTable {
  std::vector<DhRow> rows;
  Eigen::Isometry3d X_base_frame0 = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_framen_tool = Eigen::Isometry3d::Identity();
  std::string tool_link = "tool";
};

/// A URDF link folded into a body: its pose in the body frame is fixed.
struct LinkFrame {
  std::string name;
  int body = 0;
  Eigen::Isometry3d X_body_link = Eigen::Isometry3d::Identity();
};

class RobotModel {
 public:
  RobotModel() = default;

  /// Builds a model from its parts. Sizes: bodies.size() == joints.size() + 1.
  /// `folded_links` lists URDF links folded into bodies (body names and the tool link are
  /// added automatically). Throws std::invalid_argument on inconsistent sizes or a
  /// non-unit axis.
  RobotModel(std::string name, std::vector<Body> bodies, std::vector<Joint> joints,
             Eigen::Vector3d tool_xyz, Eigen::Vector3d tool_rpy, std::string tool_link,
             std::vector<LinkFrame> folded_links = {});

  /// A model whose joint origins follow the DH table (see DhRow). Bodies carry no geometry
  /// unless given (bodies.size() must then be rows.size() + 1).
  static RobotModel FromDh(std::string name, DhTable table, std::vector<Body> bodies = {});

  const std::string& name() const { return name_; }
  int num_joints() const { return static_cast<int>(joints_.size()); }
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<Body>& bodies() const { return bodies_; }
  const std::string& base_link() const { return bodies_.front().name; }
  const std::string& tool_link() const { return tool_link_; }
  const Eigen::Vector3d& tool_xyz() const { return tool_xyz_; }
  const Eigen::Vector3d& tool_rpy() const { return tool_rpy_; }
  Eigen::Isometry3d X_last_tool() const { return X_last_tool_; }
  const std::optional<DhTable>& dh() const { return dh_; }
  const std::vector<LinkFrame>& links() const { return links_; }

  /// Joint limits as vectors of size n (rad or m; +-inf for continuous joints).
  Eigen::VectorXd LowerLimits() const;
  Eigen::VectorXd UpperLimits() const;
  /// Empty string when q is inside the limits, else "joint 'NAME': q = V outside [lo, hi]".
  std::string CheckLimits(const Eigen::Ref<const Eigen::VectorXd>& q) const;

  /// X_base_tool(q). \param[in] q joint commands (size n, rad or m). No heap allocation.
  Eigen::Isometry3d ToolPose(const Eigen::Ref<const Eigen::VectorXd>& q) const;

  /// Poses of every body frame (size n + 1, body 0 = base = identity) and of the tool (last,
  /// index n + 1) in the base frame. *X_base_frames is resized to n + 2.
  void FramePoses(const Eigen::Ref<const Eigen::VectorXd>& q,
                  std::vector<Eigen::Isometry3d>* X_base_frames) const;

  /// Pose of the URDF link `link` in the base frame, including links folded into a body.
  /// Throws std::invalid_argument if the chain has no such link.
  Eigen::Isometry3d LinkPose(const Eigen::Ref<const Eigen::VectorXd>& q,
                             const std::string& link) const;
  /// Body index and fixed pose X_body_link of a URDF link of the chain.
  std::pair<int, Eigen::Isometry3d> FindLink(const std::string& link) const;

  /// Geometric Jacobian J (6 x n) at the tool point, base frame: [v; w] = J dq with v the
  /// tool-point velocity (m/s) and w the angular velocity (rad/s).
  Eigen::Matrix<double, 6, Eigen::Dynamic> GeometricJacobian(
      const Eigen::Ref<const Eigen::VectorXd>& q) const;

  // ---- Geometric parameters -------------------------------------------------------------
  // Origin parameters, size 7 n + 6: for each joint i, [x y z roll pitch yaw offset] of its
  // origin (m, rad) and its offset (rad or m); then [x y z roll pitch yaw] of the tool
  // transform.

  static constexpr int kParamsPerJoint = 7;
  int num_origin_parameters() const { return kParamsPerJoint * num_joints() + 6; }
  Eigen::VectorXd OriginParameters() const;
  /// Names such as "j3.x", "j3.yaw", "j3.offset", "tool.z", in the order above.
  std::vector<std::string> OriginParameterNames() const;
  /// Sets every origin parameter. A DH model loses its DH table (the origins no longer
  /// follow a DH form in general).
  void SetOriginParameters(const Eigen::Ref<const Eigen::VectorXd>& params);

  /// d PoseError(X_base_tool(params + dp), X_base_tool(params)) / d dp, 6 x (7 n + 6).
  Eigen::MatrixXd OriginParameterJacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// The same for a deflected chain: X_deflection (size n) holds, per joint i, a transform
  /// applied right after joint i's motion and before joint i + 1's origin (or the tool
  /// transform), constant in the parameters (a link bent by a load that is held fixed):
  ///   X_base_tool = prod_i [X_origin_i(p) M_i(q_i + offset_i(p)) X_deflection_i] X_last_tool(p).
  /// An empty X_deflection is the rigid chain (the overload above, bit for bit).
  Eigen::MatrixXd OriginParameterJacobian(const Eigen::Ref<const Eigen::VectorXd>& q,
                                          const std::vector<Eigen::Isometry3d>& X_deflection) const;

  // DH parameters (only for a model with a DH table), size 4 n: for each joint
  // [d a alpha theta_offset] (m, m, rad, rad).
  static constexpr int kDhParamsPerJoint = 4;
  Eigen::VectorXd DhParameters() const;
  std::vector<std::string> DhParameterNames() const;
  void SetDhParameters(const Eigen::Ref<const Eigen::VectorXd>& params);
  /// d PoseError / d DH parameters, 6 x 4 n. Throws std::logic_error without a DH table.
  Eigen::MatrixXd DhParameterJacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// The same for a deflected chain (X_deflection as in OriginParameterJacobian): row i's
  /// theta_offset turns joint i (before link i's deflection), its d, a, alpha make joint
  /// i + 1's origin (after it).
  Eigen::MatrixXd DhParameterJacobian(const Eigen::Ref<const Eigen::VectorXd>& q,
                                      const std::vector<Eigen::Isometry3d>& X_deflection) const;

 private:
  void UpdateCache();
  void ApplyDh();
  // Frames of the (possibly deflected) chain: (*X_joint)[i + 1] after joint i's motion,
  // (*X_parent)[i] the frame joint i's origin is taken in ((*X_parent)[n]: the tool
  // transform's), both size n + 1 with index 0 the base; returns the tool's position.
  Eigen::Vector3d ChainFrames(const Eigen::Ref<const Eigen::VectorXd>& q,
                              const std::vector<Eigen::Isometry3d>& X_deflection,
                              std::vector<Eigen::Isometry3d>* X_joint,
                              std::vector<Eigen::Isometry3d>* X_parent) const;

  std::string name_;
  std::vector<Body> bodies_;
  std::vector<Joint> joints_;
  Eigen::Vector3d tool_xyz_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d tool_rpy_ = Eigen::Vector3d::Zero();
  std::string tool_link_;
  std::optional<DhTable> dh_;
  std::vector<LinkFrame> links_;  // every URDF link of the chain (folded ones included)
  std::vector<Eigen::Isometry3d> X_parent_joint_;  // cached origins
  Eigen::Isometry3d X_last_tool_ = Eigen::Isometry3d::Identity();
};

}  // namespace twincal::kinematics
