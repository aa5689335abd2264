// SPDX-License-Identifier: MIT
#include "urdf_checker.h"

#include <tinyxml.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>
#include <vector>

#include "twincal/kinematics/error.h"

namespace twincal::kinematics::internal {
namespace {

constexpr double kInertiaEigenTolerance = 0.0;  // eigenvalues must be > 0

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

}  // namespace

XmlIndex CheckUrdfXml(const std::string& xml, const std::string& source) {
  return XmlChecker(source).Check(xml);
}

}  // namespace twincal::kinematics::internal
