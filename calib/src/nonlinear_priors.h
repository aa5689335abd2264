// SPDX-License-Identifier: MIT
// Priors and posterior covariance of the nonlinear calibrator (private): the prior mean and
// standard deviations over [geometry (P), X_meas_base (6), p_tool_marker (3), physics (nphi)]
// and the Gauss-Newton covariance at the solution.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "measurement_cost_internal.h"
#include "twincal/calib/nonlinear_calibration.h"

namespace twincal::calib::internal {

/// The nominal geometry, the initial frame (6 values) and marker, and physics_mean (or zeros
/// when it is not of size nphi).
Eigen::VectorXd PriorMean(const Eigen::VectorXd& nominal_geometry, const double* frame,
                          const Eigen::Vector3d& marker, const Eigen::VectorXd& physics_mean,
                          int nphi);

/// Standard deviations of NonlinearCalibrationOptions::PriorOptions; geometry from
/// o.geometry_sigma, else from finite bounds (o.bounds, else solver_bounds: uniform width /
/// sqrt(12)), else by kind (length, angle, encoder offset).
Eigen::VectorXd PriorSigma(const kinematics::RobotModel& nominal, ParameterSet set,
                           const ParameterBounds& solver_bounds,
                           const NonlinearCalibrationOptions::PriorOptions& o, int nphi);

/// (sum_k J_k^T J_k + diag(1 / sigma^2))^-1 over the estimated entries with the whitened J_k
/// of every cost at `blocks`; zero rows and columns for the fixed entries; entries whose
/// sigma is not finite and positive add no prior.
Eigen::MatrixXd PosteriorCovariance(const std::vector<MeasurementCost*>& costs,
                                    const std::vector<double*>& blocks,
                                    const std::vector<bool>& estimated,
                                    const Eigen::VectorXd& prior_sigma);

}  // namespace twincal::calib::internal
