// SPDX-License-Identifier: MIT
#include "twincal/twin/collision_shapes.h"

#include <btBulletCollisionCommon.h>

#include "twincal/kinematics/error.h"
#include "twincal/twin/bullet_conversions.h"
#include "twincal/twin/mesh_loader.h"

namespace twincal::twin {
namespace {

constexpr double kMargin = 1e-4;  // m

}  // namespace

BodyShapes::BodyShapes(const kinematics::RobotModel& model) {
  for (const kinematics::Body& body : model.bodies()) {
    if (body.collisions.empty()) {
      per_body_.push_back(nullptr);
      continue;
    }
    auto compound = std::make_unique<btCompoundShape>();
    for (const kinematics::Geometry& g : body.collisions) {
      std::unique_ptr<btCollisionShape> child;
      switch (g.type) {
        case kinematics::GeometryType::kBox:
          child = std::make_unique<btBoxShape>(
              btVector3(g.size.x() / 2, g.size.y() / 2, g.size.z() / 2));
          break;
        case kinematics::GeometryType::kCylinder:
          child =
              std::make_unique<btCylinderShapeZ>(btVector3(g.size.x(), g.size.x(), g.size.y() / 2));
          break;
        case kinematics::GeometryType::kSphere:
          child = std::make_unique<btSphereShape>(g.size.x());
          break;
        case kinematics::GeometryType::kMesh: {
          if (g.mesh_path.empty()) {
            throw kinematics::ModelError(
                "", 0, "link '" + g.link + "'",
                "mesh '" + g.mesh_uri +
                    "' was not resolved: load the robot with LoadOptions::require_meshes and "
                    "its package path (twincal --package-path)");
          }
          const TriangleMesh mesh = LoadMesh(g.mesh_path, g.mesh_scale);
          auto hull = std::make_unique<btConvexHullShape>();
          for (const auto& v : mesh.vertices) hull->addPoint(btVector3(v.x(), v.y(), v.z()), false);
          hull->recalcLocalAabb();
          child = std::move(hull);
          break;
        }
      }
      child->setMargin(kMargin);
      compound->addChildShape(ToBt(g.X_body_geometry), child.get());
      owned_.push_back(std::move(child));
    }
    per_body_.push_back(compound.get());
    owned_.push_back(std::move(compound));
  }
}

BodyShapes::~BodyShapes() = default;

}  // namespace twincal::twin
