// SPDX-License-Identifier: MIT
#include "twincal/twin/safety_checker.h"

#include <btBulletCollisionCommon.h>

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
  btCollisionWorld world{&dispatcher, &broadphase, &config};
  std::vector<std::unique_ptr<btCollisionObject>> bodies;  // null where no shape
  std::vector<std::unique_ptr<btCollisionShape>> env_shapes;
  std::vector<std::unique_ptr<btCollisionObject>> env;
  std::vector<std::string> env_names;
  mutable std::vector<Eigen::Isometry3d> X_base_frames;
};

SafetyChecker::SafetyChecker(const kinematics::RobotModel& model,
                             const std::vector<btCollisionShape*>& body_shapes,
                             const EnvironmentOptions& environment)
    : impl_(std::make_unique<Impl>()) {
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

SafetyResult SafetyChecker::Check(const Eigen::VectorXd& q_joint) const {
  Impl& m = *impl_;
  m.model->FramePoses(q_joint, &m.X_base_frames);
  const int nb = static_cast<int>(m.bodies.size());
  for (int i = 0; i < nb; ++i) {
    if (m.bodies[i]) m.bodies[i]->setWorldTransform(ToBt(m.X_base_frames[i]));
  }
  const auto& bodies = m.model->bodies();
  for (int i = 0; i < nb; ++i) {
    if (!m.bodies[i]) continue;
    for (int j = i + 2; j < nb; ++j) {
      if (!m.bodies[j]) continue;
      PenetrationCallback cb;
      m.world.contactPairTest(m.bodies[i].get(), m.bodies[j].get(), cb);
      if (cb.hit) {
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
