// SPDX-License-Identifier: MIT
// URDF export of a RobotModel (robot_io.h: ExportUrdf): numbers with 17 significant digits
// in the classic locale, joint offsets folded into the origins.
#include <Eigen/Geometry>
#include <iomanip>
#include <locale>
#include <sstream>
#include <string>

#include "twincal/kinematics/pose.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::kinematics {
namespace {

std::string Num(double v) {
  std::ostringstream os;
  os.imbue(std::locale::classic());
  os << std::setprecision(17) << v;
  return os.str();
}

std::string Vec(const Eigen::Vector3d& v) {
  return Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z());
}

std::string OriginXml(const Eigen::Isometry3d& X) {
  return "<origin xyz=\"" + Vec(X.translation()) + "\" rpy=\"" + Vec(RpyFromRotation(X.linear())) +
         "\"/>";
}

std::string GeometryXml(const Geometry& g) {
  switch (g.type) {
    case GeometryType::kBox:
      return "<box size=\"" + Vec(g.size) + "\"/>";
    case GeometryType::kCylinder:
      return "<cylinder radius=\"" + Num(g.size.x()) + "\" length=\"" + Num(g.size.y()) + "\"/>";
    case GeometryType::kSphere:
      return "<sphere radius=\"" + Num(g.size.x()) + "\"/>";
    case GeometryType::kMesh:
      return "<mesh filename=\"" + (g.mesh_path.empty() ? g.mesh_uri : "file://" + g.mesh_path) +
             "\" scale=\"" + Vec(g.mesh_scale) + "\"/>";
  }
  return {};
}

}  // namespace

std::string ExportUrdf(const RobotModel& model) {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n<robot name=\"" << model.name() << "\">\n";
  for (const Body& b : model.bodies()) {
    os << "  <link name=\"" << b.name << "\">\n";
    if (b.inertial.mass > 0) {
      const Eigen::Matrix3d& I = b.inertial.I_com_body;
      os << "    <inertial>\n      <origin xyz=\"" << Vec(b.inertial.p_body_com)
         << "\" rpy=\"0 0 0\"/>\n      <mass value=\"" << Num(b.inertial.mass)
         << "\"/>\n      <inertia ixx=\"" << Num(I(0, 0)) << "\" ixy=\"" << Num(I(0, 1))
         << "\" ixz=\"" << Num(I(0, 2)) << "\" iyy=\"" << Num(I(1, 1)) << "\" iyz=\""
         << Num(I(1, 2)) << "\" izz=\"" << Num(I(2, 2)) << "\"/>\n    </inertial>\n";
    }
    for (const Geometry& g : b.visuals) {
      os << "    <visual>\n      " << OriginXml(g.X_body_geometry) << "\n      <geometry>"
         << GeometryXml(g) << "</geometry>\n    </visual>\n";
    }
    for (const Geometry& g : b.collisions) {
      os << "    <collision>\n      " << OriginXml(g.X_body_geometry) << "\n      <geometry>"
         << GeometryXml(g) << "</geometry>\n    </collision>\n";
    }
    os << "  </link>\n";
  }
  const bool tool_is_body = model.tool_link() == model.bodies().back().name;
  if (!tool_is_body) os << "  <link name=\"" << model.tool_link() << "\"/>\n";
  for (int i = 0; i < model.num_joints(); ++i) {
    const Joint& j = model.joints()[i];
    // The offset is folded into the origin: M(q + o) = M(o) M(q) for one axis.
    Eigen::Isometry3d X = j.Origin();
    if (j.type == JointType::kPrismatic) {
      X.translation() += X.linear() * (j.axis * j.offset);
    } else {
      X.linear() = X.linear() * Eigen::AngleAxisd(j.offset, j.axis).toRotationMatrix();
    }
    const char* type = j.type == JointType::kPrismatic    ? "prismatic"
                       : j.type == JointType::kContinuous ? "continuous"
                                                          : "revolute";
    os << "  <joint name=\"" << j.name << "\" type=\"" << type << "\">\n    <parent link=\""
       << model.bodies()[i].name << "\"/>\n    <child link=\"" << model.bodies()[i + 1].name
       << "\"/>\n    " << OriginXml(X) << "\n    <axis xyz=\"" << Vec(j.axis) << "\"/>\n";
    if (j.type != JointType::kContinuous) {
      os << "    <limit lower=\"" << Num(j.lower) << "\" upper=\"" << Num(j.upper) << "\" effort=\""
         << Num(j.effort_limit) << "\" velocity=\"" << Num(j.velocity_limit) << "\"/>\n";
    }
    os << "  </joint>\n";
  }
  if (!tool_is_body) {
    os << "  <joint name=\"" << model.tool_link() << "_fixed\" type=\"fixed\">\n    <parent link=\""
       << model.bodies().back().name << "\"/>\n    <child link=\"" << model.tool_link()
       << "\"/>\n    " << OriginXml(model.X_last_tool()) << "\n  </joint>\n";
  }
  os << "</robot>\n";
  return os.str();
}

}  // namespace twincal::kinematics
