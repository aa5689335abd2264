// SPDX-License-Identifier: MIT
// The Ceres cost of one measurement (private to the nonlinear calibrator): residual blocks
// [geometry (P), X_meas_base (6), p_tool_marker (3), physics (4 n + 4)] sharing one geometric
// model.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "twincal/calib/geometric_parameters.h"
#include "twincal/calib/measurement.h"
#include "twincal/calib/physical_model.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib::internal {

constexpr int kFrameSize = 6;   // X_meas_base: [translation m; rotation vector rad]
constexpr int kMarkerSize = 3;  // p_tool_marker, m

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// X from its 6 parameters [translation m; rotation vector rad], and back.
Eigen::Isometry3d FrameFromVector(const double* x);
void FrameToVector(const Eigen::Isometry3d& X, double* x);

/// The geometric model shared by all residual blocks, updated when Ceres moves the parameter
/// block (the solver runs single-threaded, so no lock is needed).
struct SharedModel {
  kinematics::RobotModel model;
  ParameterSet set;
  Eigen::VectorXd params;

  /// A model whose parameters are all NaN (so that the first Update sets them).
  static SharedModel Unset(const kinematics::RobotModel& model, ParameterSet set);
  void Update(const double* p);
};

/// One measurement's residual with analytic Jacobians for the four blocks. The geometry block
/// is the deflected chain's parameter Jacobian (RobotModel::DhParameterJacobian with the link
/// deflections, held fixed with the loads); every block is exact for the model.
class MeasurementCost final : public ceres::CostFunction {
 public:
  MeasurementCost(SharedModel* shared, const BeamGeometry* beams, const Measurement& m,
                  PoseLoads loads);

  /// Evaluate the identification Jacobian (EvaluatePoseResidual) instead of the exact one.
  void set_identification(bool on) { identification_ = on; }

  bool Evaluate(const double* const* x, double* residuals, double** jacobians) const override;

  /// Residual (size num_residuals) and the four blocks side by side (num_residuals x (P + 6 +
  /// 3 + nphi)) at the blocks x.
  RowMajorMatrix EvaluateStacked(const double* const* x, Eigen::VectorXd* r) const;

 private:
  SharedModel* shared_;
  const BeamGeometry* beams_;
  Measurement m_;
  PoseLoads loads_;
  bool identification_ = false;
};

}  // namespace twincal::calib::internal
