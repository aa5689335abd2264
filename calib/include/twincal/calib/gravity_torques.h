// SPDX-License-Identifier: MIT
// Static gravity torques of a serial chain from its nominal inertials (the loads of the
// compliance terms of the parametric model).
#pragma once

#include <Eigen/Core>

#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// Static gravity torque tau_i (N m, N for prismatic) that the bodies beyond joint i exert
/// about joint i at q, for gravity acceleration gravity_base (m/s^2, base frame). Size n.
/// tau = -dV/dq for the potential V(q) = -sum_b m_b gravity_base . p_base_com_b(q).
Eigen::VectorXd GravityTorques(const kinematics::RobotModel& model,
                               const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Vector3d& gravity_base);

}  // namespace twincal::calib
