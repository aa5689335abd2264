// SPDX-License-Identifier: MIT
#include "twincal/calib/gravity_torques.h"

#include <vector>

namespace twincal::calib {

Eigen::VectorXd GravityTorques(const kinematics::RobotModel& model,
                               const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Vector3d& gravity_base) {
  std::vector<Eigen::Isometry3d> frames;
  model.FramePoses(q, &frames);
  const int n = model.num_joints();
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    const kinematics::Joint& joint = model.joints()[i];
    const Eigen::Vector3d z = frames[i + 1].linear() * joint.axis;
    const Eigen::Vector3d o = frames[i + 1].translation();
    for (int b = i + 1; b <= n; ++b) {
      const kinematics::Inertial& in = model.bodies()[b].inertial;
      const Eigen::Vector3d force = in.mass * gravity_base;
      if (joint.type == kinematics::JointType::kPrismatic) {
        tau[i] += z.dot(force);
      } else {
        const Eigen::Vector3d c = frames[b] * in.p_body_com;
        tau[i] += z.dot((c - o).cross(force));
      }
    }
  }
  return tau;
}

}  // namespace twincal::calib
