// SPDX-License-Identifier: MIT
#include "twincal/kinematics/robot_model.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace twincal::kinematics {
namespace {

constexpr double kAxisUnitTolerance = 1e-9;

bool IsPrismatic(JointType t) { return t == JointType::kPrismatic; }

// Applies joint motion M(value) about/along `axis` (joint frame) to X in place.
inline void ApplyMotion(JointType type, const Eigen::Vector3d& axis, double value,
                        Eigen::Isometry3d* X) {
  if (IsPrismatic(type)) {
    X->translation() += X->linear() * (axis * value);
  } else {
    X->linear() = X->linear() * Eigen::AngleAxisd(value, axis).toRotationMatrix();
  }
}

// Column of a pose derivative for a rotation about unit axis w (base frame) through point o.
inline Vector6d RotationColumn(const Eigen::Vector3d& w, const Eigen::Vector3d& o,
                               const Eigen::Vector3d& p_base_tool) {
  Vector6d c;
  c.head<3>() = w.cross(p_base_tool - o);
  c.tail<3>() = w;
  return c;
}

inline Vector6d TranslationColumn(const Eigen::Vector3d& v) {
  Vector6d c;
  c.head<3>() = v;
  c.tail<3>().setZero();
  return c;
}

void CheckSize(const char* what, Eigen::Index got, Eigen::Index expected) {
  if (got != expected) {
    std::ostringstream os;
    os << what << ": expected size " << expected << ", got " << got;
    throw std::invalid_argument(os.str());
  }
}

}  // namespace

RobotModel::RobotModel(std::string name, std::vector<Body> bodies, std::vector<Joint> joints,
                       Eigen::Vector3d tool_xyz, Eigen::Vector3d tool_rpy, std::string tool_link,
                       std::vector<LinkFrame> folded_links)
    : name_(std::move(name)),
      bodies_(std::move(bodies)),
      joints_(std::move(joints)),
      tool_xyz_(std::move(tool_xyz)),
      tool_rpy_(std::move(tool_rpy)),
      tool_link_(std::move(tool_link)) {
  if (bodies_.size() != joints_.size() + 1) {
    throw std::invalid_argument("RobotModel: expected " + std::to_string(joints_.size() + 1) +
                                " bodies for " + std::to_string(joints_.size()) + " joints, got " +
                                std::to_string(bodies_.size()));
  }
  for (const Joint& j : joints_) {
    if (std::abs(j.axis.norm() - 1.0) > kAxisUnitTolerance) {
      std::ostringstream os;
      os << "RobotModel: joint '" << j.name << "': axis must be a unit vector, got ["
         << j.axis.transpose() << "] of norm " << j.axis.norm();
      throw std::invalid_argument(os.str());
    }
  }
  for (int i = 0; i < static_cast<int>(bodies_.size()); ++i) {
    links_.push_back({bodies_[i].name, i, Eigen::Isometry3d::Identity()});
  }
  for (auto& l : folded_links) links_.push_back(std::move(l));
  UpdateCache();
}

RobotModel RobotModel::FromDh(std::string name, DhTable table, std::vector<Body> bodies) {
  const size_t n = table.rows.size();
  if (bodies.empty()) {
    bodies.resize(n + 1);
    bodies[0].name = "base";
    for (size_t i = 0; i < n; ++i) bodies[i + 1].name = table.rows[i].name + "_link";
  }
  std::vector<Joint> joints(n);
  for (size_t i = 0; i < n; ++i) {
    const DhRow& r = table.rows[i];
    Joint& j = joints[i];
    j.name = r.name;
    j.type = r.type;
    j.axis = Eigen::Vector3d::UnitZ();
    j.lower = r.lower;
    j.upper = r.upper;
    j.velocity_limit = r.velocity_limit;
    j.effort_limit = r.effort_limit;
  }
  RobotModel model(std::move(name), std::move(bodies), std::move(joints), Eigen::Vector3d::Zero(),
                   Eigen::Vector3d::Zero(), table.tool_link);
  model.dh_ = std::move(table);
  model.ApplyDh();
  return model;
}

void RobotModel::ApplyDh() {
  const DhTable& t = *dh_;
  const int n = num_joints();
  // Joint 1's origin is the base transform; joint i+1's origin (or the tool transform) is
  // the constant part of row i.
  joints_[0].origin_xyz = t.X_base_frame0.translation();
  joints_[0].origin_rpy = RpyFromRotation(t.X_base_frame0.linear());
  for (int i = 0; i < n; ++i) {
    const DhRow& r = t.rows[i];
    Eigen::Vector3d xyz, rpy;
    if (IsPrismatic(r.type)) {
      // M = Tz(q), then Rz(theta) Tz(d) Tx(a) Rx(alpha).
      xyz = {r.a * std::cos(r.theta_offset), r.a * std::sin(r.theta_offset), r.d};
      rpy = {r.alpha, 0.0, r.theta_offset};
      joints_[i].offset = 0.0;
    } else {
      // M = Rz(q + theta), then Tz(d) Tx(a) Rx(alpha).
      xyz = {r.a, 0.0, r.d};
      rpy = {r.alpha, 0.0, 0.0};
      joints_[i].offset = r.theta_offset;
    }
    if (i + 1 < n) {
      joints_[i + 1].origin_xyz = xyz;
      joints_[i + 1].origin_rpy = rpy;
    } else if (t.X_framen_tool.isApprox(Eigen::Isometry3d::Identity(), 0.0)) {
      tool_xyz_ = xyz;
      tool_rpy_ = rpy;
    } else {
      const Eigen::Isometry3d X = IsometryFromXyzRpy(xyz, rpy) * t.X_framen_tool;
      tool_xyz_ = X.translation();
      tool_rpy_ = RpyFromRotation(X.linear());
    }
  }
  UpdateCache();
}

void RobotModel::UpdateCache() {
  X_parent_joint_.resize(joints_.size());
  for (size_t i = 0; i < joints_.size(); ++i) X_parent_joint_[i] = joints_[i].Origin();
  X_last_tool_ = IsometryFromXyzRpy(tool_xyz_, tool_rpy_);
  for (auto& l : links_) {
    if (l.name == tool_link_) {
      l.body = num_joints();
      l.X_body_link = X_last_tool_;
    }
  }
  bool has_tool = false;
  for (const auto& l : links_) has_tool = has_tool || l.name == tool_link_;
  if (!has_tool && !tool_link_.empty()) links_.push_back({tool_link_, num_joints(), X_last_tool_});
}

Eigen::VectorXd RobotModel::LowerLimits() const {
  Eigen::VectorXd v(num_joints());
  for (int i = 0; i < num_joints(); ++i) v[i] = joints_[i].lower;
  return v;
}

Eigen::VectorXd RobotModel::UpperLimits() const {
  Eigen::VectorXd v(num_joints());
  for (int i = 0; i < num_joints(); ++i) v[i] = joints_[i].upper;
  return v;
}

std::string RobotModel::CheckLimits(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  if (q.size() != num_joints()) {
    return "expected " + std::to_string(num_joints()) + " joint values, got " +
           std::to_string(q.size());
  }
  for (int i = 0; i < num_joints(); ++i) {
    const Joint& j = joints_[i];
    if (!std::isfinite(q[i]) || q[i] < j.lower || q[i] > j.upper) {
      std::ostringstream os;
      os.precision(17);
      os << "joint '" << j.name << "': q = " << q[i] << " outside [" << j.lower << ", " << j.upper
         << "]";
      return os.str();
    }
  }
  return {};
}

Eigen::Isometry3d RobotModel::ToolPose(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  CheckSize("RobotModel::ToolPose q", q.size(), num_joints());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i < num_joints(); ++i) {
    X = X * X_parent_joint_[i];
    ApplyMotion(joints_[i].type, joints_[i].axis, q[i] + joints_[i].offset, &X);
  }
  return X * X_last_tool_;
}

void RobotModel::FramePoses(const Eigen::Ref<const Eigen::VectorXd>& q,
                            std::vector<Eigen::Isometry3d>* X_base_frames) const {
  CheckSize("RobotModel::FramePoses q", q.size(), num_joints());
  X_base_frames->resize(num_joints() + 2);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  (*X_base_frames)[0] = X;
  for (int i = 0; i < num_joints(); ++i) {
    X = X * X_parent_joint_[i];
    ApplyMotion(joints_[i].type, joints_[i].axis, q[i] + joints_[i].offset, &X);
    (*X_base_frames)[i + 1] = X;
  }
  (*X_base_frames)[num_joints() + 1] = X * X_last_tool_;
}

std::pair<int, Eigen::Isometry3d> RobotModel::FindLink(const std::string& link) const {
  for (const auto& l : links_) {
    if (l.name == link) return {l.body, l.X_body_link};
  }
  throw std::invalid_argument("RobotModel '" + name_ + "': no link '" + link + "' in the chain");
}

Eigen::Isometry3d RobotModel::LinkPose(const Eigen::Ref<const Eigen::VectorXd>& q,
                                       const std::string& link) const {
  const auto [body, X_body_link] = FindLink(link);
  std::vector<Eigen::Isometry3d> frames;
  FramePoses(q, &frames);
  return frames[body] * X_body_link;
}

Eigen::Matrix<double, 6, Eigen::Dynamic> RobotModel::GeometricJacobian(
    const Eigen::Ref<const Eigen::VectorXd>& q) const {
  std::vector<Eigen::Isometry3d> frames;
  FramePoses(q, &frames);
  const Eigen::Vector3d p_base_tool = frames.back().translation();
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, num_joints());
  for (int i = 0; i < num_joints(); ++i) {
    // The axis and origin of joint i are those of body i's frame (motion keeps both).
    const Eigen::Vector3d w = frames[i + 1].linear() * joints_[i].axis;
    J.col(i) = IsPrismatic(joints_[i].type)
                   ? TranslationColumn(w)
                   : RotationColumn(w, frames[i + 1].translation(), p_base_tool);
  }
  return J;
}

Eigen::VectorXd RobotModel::OriginParameters() const {
  Eigen::VectorXd p(num_origin_parameters());
  for (int i = 0; i < num_joints(); ++i) {
    p.segment<3>(kParamsPerJoint * i) = joints_[i].origin_xyz;
    p.segment<3>(kParamsPerJoint * i + 3) = joints_[i].origin_rpy;
    p[kParamsPerJoint * i + 6] = joints_[i].offset;
  }
  p.segment<3>(kParamsPerJoint * num_joints()) = tool_xyz_;
  p.segment<3>(kParamsPerJoint * num_joints() + 3) = tool_rpy_;
  return p;
}

std::vector<std::string> RobotModel::OriginParameterNames() const {
  static const char* kSuffix[] = {"x", "y", "z", "roll", "pitch", "yaw", "offset"};
  std::vector<std::string> names;
  for (const Joint& j : joints_) {
    for (const char* s : kSuffix) names.push_back(j.name + "." + s);
  }
  for (int k = 0; k < 6; ++k) names.push_back(std::string("tool.") + kSuffix[k]);
  return names;
}

void RobotModel::SetOriginParameters(const Eigen::Ref<const Eigen::VectorXd>& p) {
  CheckSize("RobotModel::SetOriginParameters", p.size(), num_origin_parameters());
  for (int i = 0; i < num_joints(); ++i) {
    joints_[i].origin_xyz = p.segment<3>(kParamsPerJoint * i);
    joints_[i].origin_rpy = p.segment<3>(kParamsPerJoint * i + 3);
    joints_[i].offset = p[kParamsPerJoint * i + 6];
  }
  tool_xyz_ = p.segment<3>(kParamsPerJoint * num_joints());
  tool_rpy_ = p.segment<3>(kParamsPerJoint * num_joints() + 3);
  dh_.reset();
  UpdateCache();
}

Eigen::Vector3d RobotModel::ChainFrames(const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const std::vector<Eigen::Isometry3d>& X_deflection,
                                        std::vector<Eigen::Isometry3d>* X_joint,
                                        std::vector<Eigen::Isometry3d>* X_parent) const {
  const int n = num_joints();
  if (X_deflection.empty()) {
    FramePoses(q, X_joint);
    const Eigen::Vector3d p_base_tool = X_joint->back().translation();
    X_joint->pop_back();
    *X_parent = *X_joint;
    return p_base_tool;
  }
  CheckSize("RobotModel::ChainFrames q", q.size(), n);
  CheckSize("RobotModel::ChainFrames X_deflection", static_cast<Eigen::Index>(X_deflection.size()),
            n);
  X_joint->resize(n + 1);
  X_parent->resize(n + 1);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  (*X_joint)[0] = (*X_parent)[0] = X;
  for (int i = 0; i < n; ++i) {
    X = X * X_parent_joint_[i];
    ApplyMotion(joints_[i].type, joints_[i].axis, q[i] + joints_[i].offset, &X);
    (*X_joint)[i + 1] = X;
    X = X * X_deflection[i];
    (*X_parent)[i + 1] = X;
  }
  return (X * X_last_tool_).translation();
}

Eigen::MatrixXd RobotModel::OriginParameterJacobian(
    const Eigen::Ref<const Eigen::VectorXd>& q) const {
  return OriginParameterJacobian(q, {});
}

Eigen::MatrixXd RobotModel::OriginParameterJacobian(
    const Eigen::Ref<const Eigen::VectorXd>& q,
    const std::vector<Eigen::Isometry3d>& X_deflection) const {
  std::vector<Eigen::Isometry3d> joint_frames, parent_frames;
  const Eigen::Vector3d p_base_tool = ChainFrames(q, X_deflection, &joint_frames, &parent_frames);
  Eigen::MatrixXd J(6, num_origin_parameters());
  // Columns for an origin (xyz, rpy) whose parent frame is X_base_parent.
  auto origin_columns = [&](const Eigen::Isometry3d& X_base_parent, const Eigen::Vector3d& xyz,
                            const Eigen::Vector3d& rpy, int col) {
    const Eigen::Matrix3d& R = X_base_parent.linear();
    for (int k = 0; k < 3; ++k) J.col(col + k) = TranslationColumn(R.col(k));
    const Eigen::Vector3d o = X_base_parent * xyz;
    const Eigen::Matrix3d Rz = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()).matrix();
    const Eigen::Matrix3d Ry = Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()).matrix();
    J.col(col + 3) = RotationColumn(R * Rz * Ry * Eigen::Vector3d::UnitX(), o, p_base_tool);
    J.col(col + 4) = RotationColumn(R * Rz * Eigen::Vector3d::UnitY(), o, p_base_tool);
    J.col(col + 5) = RotationColumn(R.col(2), o, p_base_tool);
  };
  for (int i = 0; i < num_joints(); ++i) {
    const Joint& j = joints_[i];
    const int col = kParamsPerJoint * i;
    origin_columns(parent_frames[i], j.origin_xyz, j.origin_rpy, col);
    const Eigen::Vector3d w = joint_frames[i + 1].linear() * j.axis;
    J.col(col + 6) = IsPrismatic(j.type)
                         ? TranslationColumn(w)
                         : RotationColumn(w, joint_frames[i + 1].translation(), p_base_tool);
  }
  origin_columns(parent_frames[num_joints()], tool_xyz_, tool_rpy_, kParamsPerJoint * num_joints());
  return J;
}

Eigen::VectorXd RobotModel::DhParameters() const {
  if (!dh_) throw std::logic_error("RobotModel '" + name_ + "' has no DH table");
  Eigen::VectorXd p(kDhParamsPerJoint * num_joints());
  for (int i = 0; i < num_joints(); ++i) {
    const DhRow& r = dh_->rows[i];
    p.segment<4>(kDhParamsPerJoint * i) << r.d, r.a, r.alpha, r.theta_offset;
  }
  return p;
}

std::vector<std::string> RobotModel::DhParameterNames() const {
  if (!dh_) throw std::logic_error("RobotModel '" + name_ + "' has no DH table");
  std::vector<std::string> names;
  for (const DhRow& r : dh_->rows) {
    for (const char* s : {"d", "a", "alpha", "theta"}) names.push_back(r.name + "." + s);
  }
  return names;
}

void RobotModel::SetDhParameters(const Eigen::Ref<const Eigen::VectorXd>& p) {
  if (!dh_) throw std::logic_error("RobotModel '" + name_ + "' has no DH table");
  CheckSize("RobotModel::SetDhParameters", p.size(), kDhParamsPerJoint * num_joints());
  for (int i = 0; i < num_joints(); ++i) {
    DhRow& r = dh_->rows[i];
    r.d = p[kDhParamsPerJoint * i];
    r.a = p[kDhParamsPerJoint * i + 1];
    r.alpha = p[kDhParamsPerJoint * i + 2];
    r.theta_offset = p[kDhParamsPerJoint * i + 3];
  }
  ApplyDh();
}

Eigen::MatrixXd RobotModel::DhParameterJacobian(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  return DhParameterJacobian(q, {});
}

Eigen::MatrixXd RobotModel::DhParameterJacobian(
    const Eigen::Ref<const Eigen::VectorXd>& q,
    const std::vector<Eigen::Isometry3d>& X_deflection) const {
  if (!dh_) throw std::logic_error("RobotModel '" + name_ + "' has no DH table");
  std::vector<Eigen::Isometry3d> joint_frames, parent_frames;
  const Eigen::Vector3d p_base_tool = ChainFrames(q, X_deflection, &joint_frames, &parent_frames);
  Eigen::MatrixXd J(6, kDhParamsPerJoint * num_joints());
  for (int i = 0; i < num_joints(); ++i) {
    const DhRow& r = dh_->rows[i];
    // Body i's frame: DH frame i-1 after the joint motion (Rz(q + theta) or Tz(q)); the rest
    // of row i is taken after link i's deflection.
    const Eigen::Matrix3d& R_B = joint_frames[i + 1].linear();
    const Eigen::Vector3d o_B = joint_frames[i + 1].translation();
    const Eigen::Matrix3d& R_D = parent_frames[i + 1].linear();
    const Eigen::Vector3d o_D = parent_frames[i + 1].translation();
    const int col = kDhParamsPerJoint * i;
    if (IsPrismatic(r.type)) {
      const Eigen::Matrix3d R_Z =
          R_D * Eigen::AngleAxisd(r.theta_offset, Eigen::Vector3d::UnitZ()).matrix();
      const Eigen::Vector3d pivot_alpha = o_D + R_Z * Eigen::Vector3d(r.a, 0.0, r.d);
      J.col(col + 0) = TranslationColumn(R_D.col(2));
      J.col(col + 1) = TranslationColumn(R_Z.col(0));
      J.col(col + 2) = RotationColumn(R_Z.col(0), pivot_alpha, p_base_tool);
      J.col(col + 3) = RotationColumn(R_D.col(2), o_D, p_base_tool);
    } else {
      const Eigen::Vector3d pivot_alpha = o_D + R_D * Eigen::Vector3d(r.a, 0.0, r.d);
      J.col(col + 0) = TranslationColumn(R_D.col(2));
      J.col(col + 1) = TranslationColumn(R_D.col(0));
      J.col(col + 2) = RotationColumn(R_D.col(0), pivot_alpha, p_base_tool);
      J.col(col + 3) = RotationColumn(R_B.col(2), o_B, p_base_tool);
    }
  }
  return J;
}

}  // namespace twincal::kinematics
