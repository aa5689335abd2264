// SPDX-License-Identifier: MIT
// URDF loading (urdfdom for the model, TinyXML for line numbers and the numeric checks that
// urdfdom does not make) and URDF export.
#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::kinematics {
namespace fs = std::filesystem;
namespace {

constexpr double kInertiaEigenTolerance = 0.0;  // eigenvalues must be > 0

std::string ReadFileOrThrow(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelError(path, 0, "", "cannot open the file for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Line numbers of links and joints by name, filled by the TinyXML pass.
struct XmlIndex {
  std::map<std::string, int> link_line;
  std::map<std::string, int> joint_line;
};

// A joint's ends, for the graph check.
struct JointEnds {
  std::string name;
  std::string parent;
  std::string child;
  int line = 0;
};

// Links and joints above this are refused before urdfdom sees the file (a serial arm has
// tens; the cap bounds the time and memory of the walks below). Documented in
// docs/robot_formats.md.
constexpr std::size_t kMaxUrdfElements = 10000;
constexpr double kMaxOriginOffset = 1e4;  // m, |<origin xyz>| component

class XmlChecker {
 public:
  explicit XmlChecker(std::string source) : source_(std::move(source)) {}

  XmlIndex Check(const std::string& xml) {
    TiXmlDocument doc;
    doc.Parse(xml.c_str());
    if (doc.Error()) {
      throw ModelError(source_, doc.ErrorRow(), "",
                       std::string("malformed XML: ") + doc.ErrorDesc());
    }
    const TiXmlElement* robot = doc.RootElement();
    if (robot == nullptr || std::string(robot->Value()) != "robot") {
      throw ModelError(source_, robot ? robot->Row() : 0, "", "expected a <robot> root element");
    }
    XmlIndex index;
    std::size_t elements = 0;
    for (const TiXmlElement* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
      if (++elements > kMaxUrdfElements) {
        throw ModelError(source_, e->Row(), "",
                         "more than " + std::to_string(kMaxUrdfElements) +
                             " elements under <robot>; a serial arm needs far fewer");
      }
    }
    for (const TiXmlElement* e = robot->FirstChildElement("link"); e;
         e = e->NextSiblingElement("link")) {
      const std::string name = Attr(e, "name");
      const std::string what = "link '" + name + "'";
      if (name.empty()) throw ModelError(source_, e->Row(), "link", "missing attribute 'name'");
      if (index.link_line.count(name)) {
        throw ModelError(source_, e->Row(), what, "defined twice");
      }
      index.link_line[name] = e->Row();
      CheckLink(e, what);
    }
    std::vector<JointEnds> ends;
    for (const TiXmlElement* e = robot->FirstChildElement("joint"); e;
         e = e->NextSiblingElement("joint")) {
      const std::string name = Attr(e, "name");
      const std::string what = "joint '" + name + "'";
      if (name.empty()) throw ModelError(source_, e->Row(), "joint", "missing attribute 'name'");
      if (index.joint_line.count(name)) {
        throw ModelError(source_, e->Row(), what, "defined twice");
      }
      index.joint_line[name] = e->Row();
      ends.push_back(CheckJoint(e, what, index));
    }
    CheckTree(ends);
    return index;
  }

 private:
  static std::string Attr(const TiXmlElement* e, const char* name) {
    const char* v = e->Attribute(name);
    return v ? std::string(v) : std::string();
  }

  // Parses `count` finite numbers from attribute `attr`; throws with the line otherwise.
  std::vector<double> Numbers(const TiXmlElement* e, const char* attr, int count,
                              const std::string& what, bool required) const {
    const char* raw = e->Attribute(attr);
    if (raw == nullptr) {
      if (required) {
        throw ModelError(source_, e->Row(), what,
                         std::string("<") + e->Value() + "> is missing attribute '" + attr + "'");
      }
      return {};
    }
    std::istringstream is(raw);
    is.imbue(std::locale::classic());
    std::vector<double> out;
    std::string token;
    while (is >> token) {
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) {
        out.clear();
        break;
      }
      out.push_back(v);
    }
    if (static_cast<int>(out.size()) != count) {
      std::ostringstream os;
      os << "<" << e->Value() << " " << attr << ">: expected " << count << " finite number"
         << (count > 1 ? "s" : "") << ", got \"" << raw << "\"";
      throw ModelError(source_, e->Row(), what, os.str());
    }
    return out;
  }

  void CheckOrigin(const TiXmlElement* parent, const std::string& what) const {
    if (const TiXmlElement* o = parent->FirstChildElement("origin")) {
      for (double v : Numbers(o, "xyz", 3, what, false)) {
        if (std::abs(v) > kMaxOriginOffset) {
          throw ModelError(
              source_, o->Row(), what,
              "<origin xyz>: expected offsets of at most 1e4 m, got \"" + Attr(o, "xyz") + "\"");
        }
      }
      Numbers(o, "rpy", 3, what, false);
    }
  }

  void CheckGeometry(const TiXmlElement* holder, const std::string& what) const {
    CheckOrigin(holder, what);
    const TiXmlElement* g = holder->FirstChildElement("geometry");
    if (g == nullptr) return;
    if (const TiXmlElement* b = g->FirstChildElement("box")) {
      for (double v : Numbers(b, "size", 3, what, true)) {
        if (v < 0) throw ModelError(source_, b->Row(), what, "box size must be >= 0 m");
      }
    }
    if (const TiXmlElement* c = g->FirstChildElement("cylinder")) {
      if (Numbers(c, "radius", 1, what, true)[0] < 0 ||
          Numbers(c, "length", 1, what, true)[0] < 0) {
        throw ModelError(source_, c->Row(), what, "cylinder radius and length must be >= 0 m");
      }
    }
    if (const TiXmlElement* s = g->FirstChildElement("sphere")) {
      if (Numbers(s, "radius", 1, what, true)[0] < 0) {
        throw ModelError(source_, s->Row(), what, "sphere radius must be >= 0 m");
      }
    }
    if (const TiXmlElement* m = g->FirstChildElement("mesh")) {
      if (Attr(m, "filename").empty()) {
        throw ModelError(source_, m->Row(), what, "<mesh> is missing attribute 'filename'");
      }
      for (double v : Numbers(m, "scale", 3, what, false)) {
        if (v == 0) {
          throw ModelError(
              source_, m->Row(), what,
              "<mesh scale>: a zero factor flattens the mesh, got \"" + Attr(m, "scale") + "\"");
        }
      }
    }
  }

  void CheckLink(const TiXmlElement* link, const std::string& what) const {
    if (const TiXmlElement* in = link->FirstChildElement("inertial")) {
      CheckOrigin(in, what);
      const TiXmlElement* mass = in->FirstChildElement("mass");
      if (mass == nullptr) {
        throw ModelError(source_, in->Row(), what, "<inertial> is missing <mass>");
      }
      const double m = Numbers(mass, "value", 1, what, true)[0];
      if (m < 0) {
        std::ostringstream os;
        os << "expected a non-negative mass in kg, got " << m;
        throw ModelError(source_, mass->Row(), what, os.str());
      }
      const TiXmlElement* inertia = in->FirstChildElement("inertia");
      if (inertia == nullptr) {
        throw ModelError(source_, in->Row(), what, "<inertial> is missing <inertia>");
      }
      double v[6];
      const char* names[6] = {"ixx", "iyy", "izz", "ixy", "ixz", "iyz"};
      for (int k = 0; k < 6; ++k) v[k] = Numbers(inertia, names[k], 1, what, true)[0];
      Eigen::Matrix3d I;
      I << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
      if (m > 0) {
        const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
        if (!(ev.minCoeff() > kInertiaEigenTolerance)) {
          std::ostringstream os;
          os << "expected a positive-definite inertia tensor (kg m^2), got eigenvalues ["
             << ev.transpose() << "]";
          throw ModelError(source_, inertia->Row(), what, os.str());
        }
      }
    }
    for (const char* kind : {"visual", "collision"}) {
      for (const TiXmlElement* g = link->FirstChildElement(kind); g;
           g = g->NextSiblingElement(kind)) {
        CheckGeometry(g, what);
      }
    }
  }

  // The joints must form a tree: no joint from a link to itself, no link with two parent
  // joints, no cycle. Iterative (a chain may be as long as kMaxUrdfElements).
  void CheckTree(const std::vector<JointEnds>& ends) const {
    std::map<std::string, const JointEnds*> parent_joint;  // child link -> its joint
    for (const JointEnds& j : ends) {
      const std::string what = "joint '" + j.name + "'";
      if (j.parent == j.child) {
        throw ModelError(source_, j.line, what,
                         "parent and child are the same link '" + j.child +
                             "' (the joint graph must be a tree)");
      }
      const auto [it, added] = parent_joint.emplace(j.child, &j);
      if (!added) {
        throw ModelError(source_, j.line, what,
                         "link '" + j.child + "' already has parent joint '" + it->second->name +
                             "' (line " + std::to_string(it->second->line) +
                             "); the joint graph must be a tree");
      }
    }
    // Walk up from every link; 1 = on the current walk, 2 = known to reach a root.
    std::map<std::string, int> state;
    for (const JointEnds& start : ends) {
      std::vector<std::string> walk;
      std::string link = start.child;
      while (true) {
        int& st = state[link];
        if (st == 2) break;
        if (st == 1) {
          const JointEnds* j = parent_joint.at(link);
          throw ModelError(source_, j->line, "joint '" + j->name + "'",
                           "closes a cycle in the joint graph through link '" + link +
                               "' (the joint graph must be a tree)");
        }
        st = 1;
        walk.push_back(link);
        const auto it = parent_joint.find(link);
        if (it == parent_joint.end()) break;
        link = it->second->parent;
      }
      for (const auto& l : walk) state[l] = 2;
    }
  }

  JointEnds CheckJoint(const TiXmlElement* joint, const std::string& what,
                       const XmlIndex& index) const {
    JointEnds ends;
    ends.name = Attr(joint, "name");
    ends.line = joint->Row();
    const std::string type = Attr(joint, "type");
    static const std::set<std::string> kTypes = {"revolute", "continuous", "prismatic",
                                                 "fixed",    "floating",   "planar"};
    if (!kTypes.count(type)) {
      throw ModelError(
          source_, joint->Row(), what,
          "expected type revolute, continuous, prismatic or fixed, got \"" + type + "\"");
    }
    for (const char* end : {"parent", "child"}) {
      const TiXmlElement* e = joint->FirstChildElement(end);
      const std::string link = e ? Attr(e, "link") : std::string();
      if (link.empty()) {
        throw ModelError(source_, joint->Row(), what,
                         std::string("missing <") + end + " link=\"...\">");
      }
      if (!index.link_line.count(link)) {
        throw ModelError(source_, e->Row(), what,
                         std::string(end) + " link '" + link + "' is not defined");
      }
      (std::string(end) == "parent" ? ends.parent : ends.child) = link;
    }
    CheckOrigin(joint, what);
    if (const TiXmlElement* axis = joint->FirstChildElement("axis")) {
      const auto a = Numbers(axis, "xyz", 3, what, true);
      const double norm = Eigen::Vector3d(a[0], a[1], a[2]).norm();
      if (!(norm >= 1e-12) || !std::isfinite(norm)) {  // 1e308 1e308 0 overflows to inf
        throw ModelError(
            source_, axis->Row(), what,
            "expected a non-zero axis of finite length, got \"" + Attr(axis, "xyz") + "\"");
      }
    }
    if (const TiXmlElement* limit = joint->FirstChildElement("limit")) {
      const auto lo = Numbers(limit, "lower", 1, what, false);
      const auto hi = Numbers(limit, "upper", 1, what, false);
      Numbers(limit, "effort", 1, what, false);
      Numbers(limit, "velocity", 1, what, false);
      if (!lo.empty() && !hi.empty() && lo[0] > hi[0] && type != "continuous") {
        std::ostringstream os;
        os << "expected lower <= upper limit, got lower = " << lo[0] << ", upper = " << hi[0];
        throw ModelError(source_, limit->Row(), what, os.str());
      }
    } else if (type == "revolute" || type == "prismatic") {
      throw ModelError(source_, joint->Row(), what,
                       "a " + type + " joint needs <limit lower upper effort velocity>");
    }
    return ends;
  }

  std::string source_;
};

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
  const XmlIndex* index;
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

}  // namespace

RobotModel LoadUrdfString(const std::string& xml, const LoadOptions& options,
                          const std::string& source_name, const std::string& base_dir) {
  const XmlIndex index = XmlChecker(source_name).Check(xml);
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) {
    throw ModelError(source_name, 0, "",
                     "urdfdom rejected the robot description (a link with two parents, a "
                     "cycle, several root links or an unsupported element)");
  }
  auto link_line = [&](const std::string& name) {
    const auto it = index.link_line.find(name);
    return it == index.link_line.end() ? 0 : it->second;
  };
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
  std::string tool = options.tool_link;
  if (tool.empty()) {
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
      throw ModelError(source_name, link_line(base), "base link '" + base + "'",
                       "expected a single leaf link below it to use as the tool, found " +
                           std::to_string(leaves.size()) + " (" + list +
                           "); choose one with --tool");
    }
    tool = leaves.front();
  }
  urdf::LinkConstSharedPtr tool_link = urdf->getLink(tool);
  if (!tool_link) {
    throw ModelError(source_name, 0, "tool link '" + tool + "'", "no such link in the URDF");
  }
  // Path from the tool up to the base.
  std::vector<urdf::JointConstSharedPtr> path;
  for (urdf::LinkConstSharedPtr l = tool_link; l->name != base;) {
    if (!l->parent_joint || path.size() > urdf->joints_.size()) {
      throw ModelError(source_name, link_line(tool), "tool link '" + tool + "'",
                       "no serial path from base link '" + base +
                           "' to it (it is not below "
                           "the base in the kinematic tree)");
    }
    path.push_back(l->parent_joint);
    l = urdf->getLink(l->parent_joint->parent_link_name);
  }
  std::reverse(path.begin(), path.end());

  GeometryContext ctx{source_name, base_dir, &options, &index};
  std::vector<Body> bodies;
  std::vector<Joint> joints;
  std::vector<LinkFrame> folded;
  std::set<std::string> on_path = {base};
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
        stack.emplace_back(urdf->getLink(cj->child_link_name), X);
      }
      if (link != top) folded.push_back({link->name, b, X_body_link});
    }
  };

  bodies.push_back(Body{base, {}, {}, {}});
  fold(base_link, Eigen::Isometry3d::Identity(), 0);
  Eigen::Isometry3d X_body_link = Eigen::Isometry3d::Identity();  // current link in its body
  for (const auto& j : path) {
    const urdf::LinkConstSharedPtr child = urdf->getLink(j->child_link_name);
    if (!IsMovable(j->type)) {
      X_body_link = X_body_link * ToIsometry(j->parent_to_joint_origin_transform);
      const int b = static_cast<int>(bodies.size()) - 1;
      if (child->name != tool) folded.push_back({child->name, b, X_body_link});
      fold(child, X_body_link, b);
      continue;
    }
    Joint joint;
    joint.name = j->name;
    joint.type = j->type == urdf::Joint::PRISMATIC    ? JointType::kPrismatic
                 : j->type == urdf::Joint::CONTINUOUS ? JointType::kContinuous
                                                      : JointType::kRevolute;
    if (X_body_link.isApprox(Eigen::Isometry3d::Identity(), 0.0)) {
      OriginOf(j->parent_to_joint_origin_transform, &joint.origin_xyz, &joint.origin_rpy);
    } else {
      const Eigen::Isometry3d X = X_body_link * ToIsometry(j->parent_to_joint_origin_transform);
      joint.origin_xyz = X.translation();
      joint.origin_rpy = RpyFromRotation(X.linear());
    }
    joint.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z).normalized();
    if (j->limits) {
      joint.velocity_limit = j->limits->velocity;
      joint.effort_limit = j->limits->effort;
      if (joint.type != JointType::kContinuous) {
        joint.lower = j->limits->lower;
        joint.upper = j->limits->upper;
      }
    }
    joints.push_back(joint);
    bodies.push_back(Body{child->name, {}, {}, {}});
    X_body_link = Eigen::Isometry3d::Identity();
    fold(child, X_body_link, static_cast<int>(bodies.size()) - 1);
  }
  if (joints.empty()) {
    throw ModelError(source_name, link_line(tool), "tool link '" + tool + "'",
                     "no movable joint between base link '" + base + "' and the tool");
  }
  const Eigen::Vector3d tool_xyz = X_body_link.translation();
  const Eigen::Vector3d tool_rpy = RpyFromRotation(X_body_link.linear());
  return RobotModel(urdf->getName(), std::move(bodies), std::move(joints), tool_xyz, tool_rpy, tool,
                    std::move(folded));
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
