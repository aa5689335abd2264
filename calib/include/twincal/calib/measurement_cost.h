// SPDX-License-Identifier: MIT
// The nonlinear calibrator's cost of one measurement (measurement_residual.h with the
// physical terms of physical_model.h), evaluated with its analytic Jacobians: the entry point
// of the gradient checks.
#pragma once

#include <Eigen/Core>

#include "twincal/calib/geometric_parameters.h"
#include "twincal/calib/measurement.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// One measurement's whitened residual r (3 or 6) and its Jacobians with respect to the
/// blocks geometry (r x P), X_meas_base (r x 6: translation m, rotation vector rad),
/// p_tool_marker (r x 3, m) and physics (r x (4 n + 4), PhysicalLayout), evaluated exactly as
/// CalibrateNonlinear's cost does (for gradient checks). q_previous: the command before
/// (nullptr: approached from below). Loads and beams come from `nominal`. Block sizes that do not fit are a bug (TWINCAL_CHECK, check.h).
struct MeasurementResidual {
  Eigen::VectorXd r;
  Eigen::MatrixXd J_geometry, J_frame, J_marker, J_physics;
};
MeasurementResidual EvaluateMeasurementResidual(
    const kinematics::RobotModel& nominal, ParameterSet set, const Measurement& m,
    const Eigen::VectorXd* q_previous, const Eigen::VectorXd& geometry,
    const Eigen::Matrix<double, 6, 1>& frame, const Eigen::Vector3d& marker,
    const Eigen::VectorXd& physics, const Eigen::Vector3d& gravity_base);

}  // namespace twincal::calib
