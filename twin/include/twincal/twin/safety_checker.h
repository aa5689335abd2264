// SPDX-License-Identifier: MIT
// Collision checks of a configuration: self-collision of non-adjacent bodies and contact with
// the environment (ground plane, keep-out boxes), with Bullet's narrow phase (GJK/EPA on the
// collision shapes).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "twincal/kinematics/robot_model.h"
#include "twincal/twin/twin_options.h"

class btCollisionShape;

namespace twincal::twin {

struct SafetyResult {
  bool safe = true;
  std::string reason;  ///< empty when safe, e.g. "link 'link4' touches the ground plane (z = 0 m)"
};

class SafetyChecker {
 public:
  /// \param[in] model the geometry whose FK places the shapes (the twin's actual model).
  /// \param[in] body_shapes one shape per body (size n + 1, may be null), not owned.
  /// Bodies i and i + 1 (sharing a joint) are never checked against each other, nor are
  /// pairs that already overlap at the reference pose (q = 0 clamped into the limits) of
  /// this geometry (IgnoredPairs); the base is not checked against the environment (it is
  /// mounted on it). Throws std::invalid_argument when environment fails IsValid.
  SafetyChecker(const kinematics::RobotModel& model,
                const std::vector<btCollisionShape*>& body_shapes,
                const EnvironmentOptions& environment);
  ~SafetyChecker();

  /// \param[in] q_joint actual joint values (rad or m, size n, offsets included).
  SafetyResult Check(const Eigen::VectorXd& q_joint) const;

  /// Non-adjacent body pairs left unchecked because they overlap at the reference pose.
  std::vector<std::pair<std::string, std::string>> IgnoredPairs() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace twincal::twin
