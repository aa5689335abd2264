// SPDX-License-Identifier: MIT
// Bullet collision shapes of a model's collision geometry, one compound per body.
#pragma once

#include <memory>
#include <vector>

#include "twincal/kinematics/robot_model.h"

class btCollisionShape;

namespace twincal::twin {

/// Owns one btCompoundShape per body (null for a body without collision geometry), in the
/// body frame: boxes, z-axis cylinders and spheres as Bullet primitives, meshes (assimp,
/// mesh_loader.h) as convex hulls of their vertices. Shape margins are 1e-4 m.
class BodyShapes {
 public:
  /// Throws kinematics::ModelError when a mesh was not resolved (naming its URI and asking
  /// for the package path) or cannot be read.
  explicit BodyShapes(const kinematics::RobotModel& model);
  ~BodyShapes();
  BodyShapes(const BodyShapes&) = delete;
  BodyShapes& operator=(const BodyShapes&) = delete;

  /// Size n + 1; entries may be null.
  const std::vector<btCollisionShape*>& per_body() const { return per_body_; }

 private:
  std::vector<std::unique_ptr<btCollisionShape>> owned_;
  std::vector<btCollisionShape*> per_body_;
};

}  // namespace twincal::twin
