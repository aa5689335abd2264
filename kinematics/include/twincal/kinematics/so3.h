// SPDX-License-Identifier: MIT
// SO(3) helpers for Jacobians: the hat map and the left Jacobian of the exp map (rotation
// vectors in rad, 3 x 3 matrices, no frame of their own: they act on vectors of any frame).
#pragma once

#include <Eigen/Core>

namespace twincal::kinematics {

/// Hat map: Skew(v) * u = v x u.
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

/// Left Jacobian of SO(3) at the rotation vector phi (rad):
/// Exp(phi + d) = Exp(J_l(phi) d) Exp(phi) to first order in d. Series below |phi| = 1e-6.
Eigen::Matrix3d SO3LeftJacobian(const Eigen::Vector3d& phi);

/// Inverse of SO3LeftJacobian(phi): d Log(Exp(e) Exp(phi)) / d e at e = 0. Valid for
/// |phi| < pi (singular at pi).
Eigen::Matrix3d SO3LeftJacobianInverse(const Eigen::Vector3d& phi);

}  // namespace twincal::kinematics
