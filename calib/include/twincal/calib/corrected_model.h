// SPDX-License-Identifier: MIT
// A calibrated model for use at run time: the parametric part (a corrected URDF) plus the GP
// residual, saved to and loaded from one YAML file.
//
// File format (docs/corrected_model.md):
//   format: twincal-corrected-model
//   version: 1
//   model: nonparametric | hybrid | parametric
//   outputs: position-rotation | position-quaternion | position
//   kernel: {type: squared-exponential | matern52, ard: bool, shared: bool}
//   kernels: [[log lengthscale(s)..., log signal std, log noise std], ...]   one per group
//   base_urdf: |            the parametric (or nominal) model as URDF
//   measurements:           [q..., x, y, z, qw, qx, qy, qz, position_only] per row
// Loading refits the GP on the saved measurements with the saved hyperparameters, which
// reproduces the saved model's predictions (Calibrator leaves its model in that state).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "twincal/calib/calibrator.h"

namespace twincal::calib {

/// Writes the calibrator's current model to `path`. Throws std::runtime_error on I/O errors.
void SaveCorrectedModel(const Calibrator& calibrator, const std::string& path);

class CorrectedModel {
 public:
  /// Throws kinematics::ModelError naming the file and field on a bad file.
  static CorrectedModel Load(const std::string& path);

  /// Corrected X_meas_tool at q (size n, rad or m) with the residual's stddev per output.
  CorrectedPose Predict(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// Corrected poses at the M columns of Q (n x M) in one batched GP prediction (the same
  /// values as M calls of Predict, to rounding); stddev empty with PredictWhat::kMeanOnly.
  std::vector<CorrectedPose> PredictMany(const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                         PredictWhat what = PredictWhat::kMeanAndVariance) const;
  ModelKind kind() const { return kind_; }
  const kinematics::RobotModel& base_model() const { return residual_->base_model(); }
  int num_joints() const { return residual_->base_model().num_joints(); }

 private:
  ModelKind kind_ = ModelKind::kNonparametric;
  std::shared_ptr<ResidualModel> residual_;
};

}  // namespace twincal::calib
