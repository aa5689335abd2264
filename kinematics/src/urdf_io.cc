// SPDX-License-Identifier: MIT
// URDF loading: urdf_checker.h's TinyXML pass (line numbers, the numeric checks urdfdom
// does not make), then urdfdom for the model, folded into a serial RobotModel. The export is
// in urdf_export.cc.
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"
#include "urdf_checker.h"

namespace twincal::kinematics {
namespace fs = std::filesystem;
namespace {

std::string ReadFileOrThrow(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError(path, 0, "", "cannot open the file for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Eigen::Isometry3d ToIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return X;
}

void OriginOf(const urdf::Pose& p, Eigen::Vector3d* xyz, Eigen::Vector3d* rpy) {
  *xyz = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  double r, pi, y;
  p.rotation.getRPY(r, pi, y);
  *rpy = Eigen::Vector3d(r, pi, y);
}

// Adds the inertial of `link`, whose frame is X_body_link in the body frame, to *body.
void AddInertial(const urdf::Link& link, const Eigen::Isometry3d& X_body_link, Inertial* body) {
  if (!link.inertial || link.inertial->mass <= 0.0) return;
  const urdf::Inertial& in = *link.inertial;
  const Eigen::Isometry3d X_body_inertial = X_body_link * ToIsometry(in.origin);
  Eigen::Matrix3d I_local;
  I_local << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const Eigen::Matrix3d& R = X_body_inertial.linear();
  const Eigen::Matrix3d I_b = R * I_local * R.transpose();
  const Eigen::Vector3d c_b = X_body_inertial.translation();
  const double m1 = body->mass, m2 = in.mass, m = m1 + m2;
  const Eigen::Vector3d com = (m1 * body->p_body_com + m2 * c_b) / m;
  auto shift = [](double mass, const Eigen::Vector3d& d) {
    return mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  };
  body->I_com_body =
      body->I_com_body + shift(m1, body->p_body_com - com) + I_b + shift(m2, c_b - com);
  body->p_body_com = com;
  body->mass = m;
}

struct GeometryContext {
  std::string source;
  std::string base_dir;
  const LoadOptions* options;
  const internal::XmlIndex* index;
};

void AddGeometry(const urdf::Link& link, const Eigen::Isometry3d& X_body_link,
                 const GeometryContext& ctx, Body* body) {
  auto convert = [&](const urdf::GeometrySharedPtr& g, const urdf::Pose& origin,
                     std::vector<Geometry>* out) {
    if (!g) return;
    Geometry geo;
    geo.link = link.name;
    geo.X_body_geometry = X_body_link * ToIsometry(origin);
    switch (g->type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(*g);
        geo.type = GeometryType::kBox;
        geo.size = {b.dim.x, b.dim.y, b.dim.z};
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<const urdf::Cylinder&>(*g);
        geo.type = GeometryType::kCylinder;
        geo.size = {c.radius, c.length, 0.0};
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto& s = static_cast<const urdf::Sphere&>(*g);
        geo.type = GeometryType::kSphere;
        geo.size = {s.radius, 0.0, 0.0};
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& m = static_cast<const urdf::Mesh&>(*g);
        geo.type = GeometryType::kMesh;
        geo.mesh_uri = m.filename;
        geo.mesh_scale = {m.scale.x, m.scale.y, m.scale.z};
        geo.mesh_path = ResolveMeshUri(m.filename, ctx.base_dir, ctx.options->package_path);
        if (geo.mesh_path.empty() && ctx.options->require_meshes) {
          std::string dirs;
          for (const auto& d : EffectivePackagePath(ctx.options->package_path)) {
            dirs += (dirs.empty() ? "" : ":") + d;
          }
          const auto it = ctx.index->link_line.find(link.name);
          throw ModelError(ctx.source, it == ctx.index->link_line.end() ? 0 : it->second,
                           "link '" + link.name + "'",
                           "cannot resolve mesh '" + m.filename + "' (package path: \"" + dirs +
                               "\", then ancestors of \"" + ctx.base_dir +
                               "\"); pass --package-path or set ROS_PACKAGE_PATH");
        }
        break;
      }
    }
    out->push_back(std::move(geo));
  };
  for (const auto& c : link.collision_array) convert(c->geometry, c->origin, &body->collisions);
  for (const auto& v : link.visual_array) convert(v->geometry, v->origin, &body->visuals);
}

bool IsMovable(int type) {
  return type == urdf::Joint::REVOLUTE || type == urdf::Joint::CONTINUOUS ||
         type == urdf::Joint::PRISMATIC;
}

// The line of link `name` in the file (0 when unknown).
int LinkLine(const internal::XmlIndex& index, const std::string& name) {
  const auto it = index.link_line.find(name);
  return it == index.link_line.end() ? 0 : it->second;
}

// The single leaf link below the base, the tool when none is named.
std::string SingleLeaf(const urdf::LinkConstSharedPtr& base_link, const std::string& source_name,
                       const internal::XmlIndex& index) {
  std::vector<std::string> leaves;
  std::vector<urdf::LinkConstSharedPtr> stack = {base_link};  // iterative: no recursion
  while (!stack.empty()) {
    const urdf::LinkConstSharedPtr l = stack.back();
    stack.pop_back();
    if (l->child_links.empty()) leaves.push_back(l->name);
    for (const auto& c : l->child_links) stack.push_back(c);
  }
  if (leaves.size() != 1) {
    std::string list;
    for (const auto& l : leaves) list += (list.empty() ? "" : ", ") + l;
    throw ModelError(source_name, LinkLine(index, base_link->name),
                     "base link '" + base_link->name + "'",
                     "expected a single leaf link below it to use as the tool, found " +
                         std::to_string(leaves.size()) + " (" + list + "); choose one with --tool");
  }
  return leaves.front();
}

// The joints from the base down to the tool, in order.
std::vector<urdf::JointConstSharedPtr> SerialPath(const urdf::ModelInterface& urdf,
                                                  const std::string& base,
                                                  const urdf::LinkConstSharedPtr& tool_link,
                                                  const std::string& source_name,
                                                  const internal::XmlIndex& index) {
  const std::string& tool = tool_link->name;
  std::vector<urdf::JointConstSharedPtr> path;
  for (urdf::LinkConstSharedPtr l = tool_link; l->name != base;) {
    if (!l->parent_joint || path.size() > urdf.joints_.size()) {
      throw ModelError(source_name, LinkLine(index, tool), "tool link '" + tool + "'",
                       "no serial path from base link '" + base +
                           "' to it (it is not below "
                           "the base in the kinematic tree)");
    }
    path.push_back(l->parent_joint);
    l = urdf.getLink(l->parent_joint->parent_link_name);
  }
  std::reverse(path.begin(), path.end());
  return path;
}

// A movable URDF joint whose parent link sits at X_body_link in its body.
Joint MovableJoint(const urdf::Joint& j, const Eigen::Isometry3d& X_body_link) {
  Joint joint;
  joint.name = j.name;
  joint.type = j.type == urdf::Joint::PRISMATIC    ? JointType::kPrismatic
               : j.type == urdf::Joint::CONTINUOUS ? JointType::kContinuous
                                                   : JointType::kRevolute;
  if (X_body_link.isApprox(Eigen::Isometry3d::Identity(), 0.0)) {
    OriginOf(j.parent_to_joint_origin_transform, &joint.origin_xyz, &joint.origin_rpy);
  } else {
    const Eigen::Isometry3d X = X_body_link * ToIsometry(j.parent_to_joint_origin_transform);
    joint.origin_xyz = X.translation();
    joint.origin_rpy = RpyFromRotation(X.linear());
  }
  joint.axis = Eigen::Vector3d(j.axis.x, j.axis.y, j.axis.z).normalized();
  if (j.limits) {
    joint.velocity_limit = j.limits->velocity;
    joint.effort_limit = j.limits->effort;
    if (joint.type != JointType::kContinuous) {
      joint.lower = j.limits->lower;
      joint.upper = j.limits->upper;
    }
  }
  return joint;
}

// The serial chain along `path`: one body per movable joint (and the base), every link fixed
// to it folded in; X_body_tool is the tool link in the last body.
struct Chain {
  std::vector<Body> bodies;
  std::vector<Joint> joints;
  std::vector<LinkFrame> folded;
  Eigen::Isometry3d X_body_tool = Eigen::Isometry3d::Identity();
};

Chain FoldChain(const urdf::ModelInterface& urdf, const urdf::LinkConstSharedPtr& base_link,
                const std::vector<urdf::JointConstSharedPtr>& path, const std::string& tool,
                const GeometryContext& ctx) {
  Chain chain;
  std::vector<Body>& bodies = chain.bodies;
  std::vector<LinkFrame>& folded = chain.folded;
  std::set<std::string> on_path = {base_link->name};
  for (const auto& j : path) on_path.insert(j->child_link_name);

  // Folds `link` (at X_body_link in body `b`) and every link rigidly attached to it off the
  // path into body b. Iterative (depth-first, children in file order): no recursion on the
  // file's tree.
  auto fold = [&](const urdf::LinkConstSharedPtr& top, const Eigen::Isometry3d& X_body_top, int b) {
    std::vector<std::pair<urdf::LinkConstSharedPtr, Eigen::Isometry3d>> stack = {{top, X_body_top}};
    while (!stack.empty()) {
      const auto [link, X_body_link] = stack.back();
      stack.pop_back();
      AddInertial(*link, X_body_link, &bodies[b].inertial);
      AddGeometry(*link, X_body_link, ctx, &bodies[b]);
      for (auto it = link->child_joints.rbegin(); it != link->child_joints.rend(); ++it) {
        const auto& cj = *it;
        if (on_path.count(cj->child_link_name) || cj->type != urdf::Joint::FIXED) continue;
        const Eigen::Isometry3d X = X_body_link * ToIsometry(cj->parent_to_joint_origin_transform);
        stack.emplace_back(urdf.getLink(cj->child_link_name), X);
      }
      if (link != top) folded.push_back({link->name, b, X_body_link});
    }
  };

  bodies.push_back(Body{base_link->name, {}, {}, {}});
  fold(base_link, Eigen::Isometry3d::Identity(), 0);
  Eigen::Isometry3d X_body_link = Eigen::Isometry3d::Identity();  // current link in its body
  for (const auto& j : path) {
    const urdf::LinkConstSharedPtr child = urdf.getLink(j->child_link_name);
    if (!IsMovable(j->type)) {
      X_body_link = X_body_link * ToIsometry(j->parent_to_joint_origin_transform);
      const int b = static_cast<int>(bodies.size()) - 1;
      if (child->name != tool) folded.push_back({child->name, b, X_body_link});
      fold(child, X_body_link, b);
      continue;
    }
    chain.joints.push_back(MovableJoint(*j, X_body_link));
    bodies.push_back(Body{child->name, {}, {}, {}});
    X_body_link = Eigen::Isometry3d::Identity();
    fold(child, X_body_link, static_cast<int>(bodies.size()) - 1);
  }
  chain.X_body_tool = X_body_link;
  return chain;
}

}  // namespace

RobotModel LoadUrdfString(const std::string& xml, const LoadOptions& options,
                          const std::string& source_name, const std::string& base_dir) {
  const internal::XmlIndex index = internal::CheckUrdfXml(xml, source_name);
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) {
    throw ModelError(source_name, 0, "",
                     "urdfdom rejected the robot description (a link with two parents, a "
                     "cycle, several root links or an unsupported element)");
  }
  for (const auto& [name, joint] : urdf->joints_) {
    if (joint->type == urdf::Joint::FLOATING || joint->type == urdf::Joint::PLANAR) {
      throw ModelError(source_name, index.joint_line.at(name), "joint '" + name + "'",
                       "floating and planar joints are not supported in a serial arm");
    }
  }

  const std::string base = options.base_link.empty() ? urdf->getRoot()->name : options.base_link;
  const urdf::LinkConstSharedPtr base_link = urdf->getLink(base);
  if (!base_link) {
    throw ModelError(source_name, 0, "base link '" + base + "'", "no such link in the URDF");
  }
  const std::string tool =
      options.tool_link.empty() ? SingleLeaf(base_link, source_name, index) : options.tool_link;
  const urdf::LinkConstSharedPtr tool_link = urdf->getLink(tool);
  if (!tool_link) {
    throw ModelError(source_name, 0, "tool link '" + tool + "'", "no such link in the URDF");
  }
  const std::vector<urdf::JointConstSharedPtr> path =
      SerialPath(*urdf, base, tool_link, source_name, index);
  const GeometryContext ctx{source_name, base_dir, &options, &index};
  Chain chain = FoldChain(*urdf, base_link, path, tool, ctx);
  if (chain.joints.empty()) {
    throw ModelError(source_name, LinkLine(index, tool), "tool link '" + tool + "'",
                     "no movable joint between base link '" + base + "' and the tool");
  }
  const Eigen::Vector3d tool_xyz = chain.X_body_tool.translation();
  const Eigen::Vector3d tool_rpy = RpyFromRotation(chain.X_body_tool.linear());
  return RobotModel(urdf->getName(), std::move(chain.bodies), std::move(chain.joints), tool_xyz,
                    tool_rpy, tool, std::move(chain.folded));
}

RobotModel LoadUrdfFile(const std::string& path, const LoadOptions& options) {
  const std::string xml = ReadFileOrThrow(path);
  return LoadUrdfString(xml, options, path, fs::path(path).parent_path().string());
}

RobotModel LoadRobot(const std::string& path, const LoadOptions& options) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".yaml" || ext == ".yml") return LoadDhYamlFile(path, options);
  if (ext == ".urdf" || ext == ".xml") return LoadUrdfFile(path, options);
  throw ModelError(path, 0, "",
                   "expected a URDF (.urdf, .xml) or a DH YAML (.yaml, .yml) robot file, got "
                   "extension \"" +
                       ext + "\"");
}

}  // namespace twincal::kinematics
