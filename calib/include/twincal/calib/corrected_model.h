// SPDX-License-Identifier: MIT
// A calibrated model for use at run time: the parametric part (a corrected URDF) plus the GP
// residual, saved to and loaded from one YAML file.
//
// File format (docs/calibration.md, "Model file"):
//   format: twincal-corrected-model
//   version: 1
//   model: nonparametric | hybrid | parametric
//   outputs: position-rotation | position-quaternion | position
//   kernel: {type: squared-exponential | matern52, ard: bool, shared: bool}
//   gp: {approximation: inducing, inducing_points: m, inducing_selection: pivoted-cholesky}
//                           optional (absent: the exact GP); the inducing-point GP of
//                           inducing_gp.h on the rows StridedRows(N, m), or with
//                           inducing_selection pivoted-cholesky (optional; absent: strided)
//                           on the rows PivotedCholeskyRows picks with each group's kernel
//   kernels: [[log lengthscale(s)..., log signal std, log noise std], ...]   one per group
//   base_urdf: |            the parametric (or nominal) model as URDF, measurement frame
//                           and marker folded in
//   physics:                optional: the physical terms (physical_model.h) of the base pose
//     gravity: [gx, gy, gz]   m/s^2, base frame
//     phi: [...]              4 n + 4 physical parameters (PhysicalLayout)
//     nominal_urdf: |         the nominal model whose inertials and beams give the loads
//   parameters:             optional, informative (not read back): names, values, stddev and
//                           posterior covariance of the parametric estimate
//   measurements:           [q..., x, y, z, qw, qx, qy, qz, position_only] per row, in the
//                           order taken (the base pose of each depends on the one before)
// Loading refits the GP on the saved measurements with the saved hyperparameters (O(N^3), or
// O(N m^2) with inducing points), which reproduces the saved model's predictions (Calibrator
// leaves its model in that state).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "twincal/calib/calibrator.h"

namespace twincal::calib {

/// Most measurement rows a model file may hold (and `twincal calibrate` accepts): loading
/// rebuilds a GP from them, O(N^2) memory and O(N^3) time per output group.
inline constexpr std::size_t kMaxModelMeasurements = 20000;

/// Writes the calibrator's current model to `path`. Throws std::runtime_error on I/O errors.
void SaveCorrectedModel(const Calibrator& calibrator, const std::string& path);

class CorrectedModel {
 public:
  /// Throws kinematics::YamlErrors (a ModelError) listing every problem of a bad file as
  /// "FILE:LINE: FIELD: expected ..., got ...": unknown (with the nearest key suggested),
  /// missing or duplicate keys, a bad model kind, kernel type or count, values that are not
  /// finite or over 1e6 in magnitude, an empty measurement list or a zero quaternion (the
  /// first 20 bad measurement rows, then the count). A broken URDF text throws its own error.
  static CorrectedModel Load(const std::string& path);
  /// The same for a model file's text; `source` names it in errors.
  static CorrectedModel LoadString(const std::string& text, const std::string& source);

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
