// SPDX-License-Identifier: MIT
#include "numpy_io.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace twincal::python {

Eigen::VectorXd JointVector(const Eigen::Ref<const Eigen::VectorXd>& q,
                            const kinematics::RobotModel& robot, const std::string& what) {
  if (q.size() != robot.num_joints())
    throw std::invalid_argument(what + ": expected " + std::to_string(robot.num_joints()) +
                                " joint values for robot '" + robot.name() + "', got " +
                                std::to_string(q.size()));
  for (Eigen::Index i = 0; i < q.size(); ++i)
    if (!std::isfinite(q[i])) {
      std::ostringstream s;
      s << what << "[" << i << "] = " << q[i] << " is not finite";
      throw std::invalid_argument(s.str());
    }
  return q;
}

Eigen::Matrix4d Matrix(const Eigen::Isometry3d& X) { return X.matrix(); }

Eigen::Isometry3d Isometry(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation,
                           const std::string& what) {
  if (!position.allFinite() || !rotation.allFinite())
    throw std::invalid_argument(what + ": a value is not finite");
  constexpr double kOrthonormalTolerance = 1e-6;
  if ((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() >
          kOrthonormalTolerance ||
      rotation.determinant() < 0)
    throw std::invalid_argument(what +
                                ": the rotation is not a rotation matrix (R^T R != I "
                                "or det R < 0)");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotation;
  X.translation() = position;
  return X;
}

}  // namespace twincal::python
