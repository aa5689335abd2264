// SPDX-License-Identifier: MIT
#include "twincal/twin/safety_checker.h"

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <sstream>

#include "twincal/twin/bullet_conversions.h"

namespace twincal::twin {
namespace {

/// Records whether any contact point has negative distance (penetration).
struct PenetrationCallback : btCollisionWorld::ContactResultCallback {
  bool hit = false;
  double depth = 0;
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int,
                           const btCollisionObjectWrapper*, int, int) override {
    if (cp.getDistance() < 0) {
      hit = true;
      depth = std::min<double>(depth, cp.getDistance());
    }
    return 0;
  }
};

}  // namespace

struct SafetyChecker::Impl {
  const kinematics::RobotModel* model;
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  mutable btCollisionWorld world{&dispatcher, &broadphase, &config};
  std::vector<std::unique_ptr<btCollisionObject>> bodies;  // null where no shape
  std::vector<std::unique_ptr<btCollisionShape>> env_shapes;
  std::vector<std::unique_ptr<btCollisionObject>> env;
  std::vector<std::string> env_names;
  mutable std::vector<Eigen::Isometry3d> X_base_frames;
  std::vector<std::pair<int, int>> ignored;  // body pairs overlapping at the reference pose

  bool Overlap(int i, int j) const {
    PenetrationCallback cb;
    world.contactPairTest(bodies[i].get(), bodies[j].get(), cb);
    return cb.hit;
  }
  void Place(const Eigen::VectorXd& q) const {
    model->FramePoses(q, &X_base_frames);
    for (size_t i = 0; i < bodies.size(); ++i) {
      if (bodies[i]) bodies[i]->setWorldTransform(ToBt(X_base_frames[i]));
    }
  }
};

SafetyChecker::SafetyChecker(const kinematics::RobotModel& model,
                             const std::vector<btCollisionShape*>& body_shapes,
                             const EnvironmentOptions& environment)
    : impl_(std::make_unique<Impl>()) {
  CheckValid(environment, "SafetyChecker: environment.");
  impl_->model = &model;
  for (btCollisionShape* s : body_shapes) {
    if (s == nullptr) {
      impl_->bodies.emplace_back();
      continue;
    }
    auto o = std::make_unique<btCollisionObject>();
    o->setCollisionShape(s);
    impl_->world.addCollisionObject(o.get(), 1, 0);  // pairs tested explicitly
    impl_->bodies.push_back(std::move(o));
  }
  // Pairs that overlap at the reference pose (q = 0 clamped into the limits) touch by
  // construction of their shapes (a joint housing around the next link, say), as a URDF's
  // "disabled collisions" list would say: they are not checked.
  Eigen::VectorXd q_ref = Eigen::VectorXd::Zero(model.num_joints());
  q_ref = q_ref.cwiseMax(model.LowerLimits()).cwiseMin(model.UpperLimits());
  impl_->Place(q_ref);
  const int nb = static_cast<int>(impl_->bodies.size());
  for (int i = 0; i < nb; ++i) {
    for (int j = i + 2; j < nb; ++j) {
      if (impl_->bodies[i] && impl_->bodies[j] && impl_->Overlap(i, j)) {
        impl_->ignored.emplace_back(i, j);
      }
    }
  }
  auto add_env = [&](std::unique_ptr<btCollisionShape> shape, const Eigen::Isometry3d& X,
                     const std::string& name) {
    shape->setMargin(1e-4);
    auto o = std::make_unique<btCollisionObject>();
    o->setCollisionShape(shape.get());
    o->setWorldTransform(ToBt(X));
    impl_->world.addCollisionObject(o.get(), 1, 0);
    impl_->env_shapes.push_back(std::move(shape));
    impl_->env.push_back(std::move(o));
    impl_->env_names.push_back(name);
  };
  if (environment.ground) {
    std::ostringstream os;
    os << "the ground plane (z = " << environment.ground_height << " m)";
    add_env(std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), environment.ground_height),
            Eigen::Isometry3d::Identity(), os.str());
  }
  for (const KeepOutBox& b : environment.keep_out) {
    add_env(std::make_unique<btBoxShape>(btVector3(b.size.x() / 2, b.size.y() / 2, b.size.z() / 2)),
            b.X_base_box, "keep-out box '" + b.name + "'");
  }
}

SafetyChecker::~SafetyChecker() {
  for (auto& o : impl_->bodies) {
    if (o) impl_->world.removeCollisionObject(o.get());
  }
  for (auto& o : impl_->env) impl_->world.removeCollisionObject(o.get());
}

std::vector<std::pair<std::string, std::string>> SafetyChecker::IgnoredPairs() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [i, j] : impl_->ignored) {
    out.emplace_back(impl_->model->bodies()[i].name, impl_->model->bodies()[j].name);
  }
  return out;
}

SafetyResult SafetyChecker::Check(const Eigen::VectorXd& q_joint) const {
  Impl& m = *impl_;
  m.Place(q_joint);
  const int nb = static_cast<int>(m.bodies.size());
  const auto& bodies = m.model->bodies();
  for (int i = 0; i < nb; ++i) {
    if (!m.bodies[i]) continue;
    for (int j = i + 2; j < nb; ++j) {
      if (!m.bodies[j]) continue;
      if (std::find(m.ignored.begin(), m.ignored.end(), std::make_pair(i, j)) != m.ignored.end()) {
        continue;
      }
      if (m.Overlap(i, j)) {
        return {false, "self-collision: link '" + bodies[i].name + "' and link '" + bodies[j].name +
                           "' overlap"};
      }
    }
  }
  for (int i = 1; i < nb; ++i) {
    if (!m.bodies[i]) continue;
    for (size_t e = 0; e < m.env.size(); ++e) {
      PenetrationCallback cb;
      m.world.contactPairTest(m.bodies[i].get(), m.env[e].get(), cb);
      if (cb.hit) return {false, "link '" + bodies[i].name + "' touches " + m.env_names[e]};
    }
  }
  return {true, ""};
}

}  // namespace twincal::twin
