// SPDX-License-Identifier: MIT
#include "twincal/calib/geometric_parameters.h"

#include <stdexcept>

namespace twincal::calib {

using kinematics::RobotModel;

ParameterSet ResolveParameterSet(const RobotModel& model, ParameterSet set) {
  if (set == ParameterSet::kAuto) return model.dh() ? ParameterSet::kDh : ParameterSet::kOrigin;
  if (set == ParameterSet::kDh && !model.dh()) {
    throw std::invalid_argument("ParameterSet::kDh: robot '" + model.name() +
                                "' has no DH table (load it from a DH YAML file)");
  }
  return set;
}

int NumGeometricParameters(const RobotModel& model, ParameterSet set) {
  return ResolveParameterSet(model, set) == ParameterSet::kDh
             ? RobotModel::kDhParamsPerJoint * model.num_joints()
             : model.num_origin_parameters();
}

Eigen::VectorXd GetGeometricParameters(const RobotModel& model, ParameterSet set) {
  return ResolveParameterSet(model, set) == ParameterSet::kDh ? model.DhParameters()
                                                              : model.OriginParameters();
}

void SetGeometricParameters(const Eigen::Ref<const Eigen::VectorXd>& params, ParameterSet set,
                            RobotModel* model) {
  if (ResolveParameterSet(*model, set) == ParameterSet::kDh) {
    model->SetDhParameters(params);
  } else {
    model->SetOriginParameters(params);
  }
}

std::vector<std::string> GeometricParameterNames(const RobotModel& model, ParameterSet set) {
  return ResolveParameterSet(model, set) == ParameterSet::kDh ? model.DhParameterNames()
                                                              : model.OriginParameterNames();
}

std::vector<bool> EncoderOffsetEntries(const RobotModel& model, ParameterSet set) {
  const bool dh = ResolveParameterSet(model, set) == ParameterSet::kDh;
  std::vector<bool> offsets(NumGeometricParameters(model, set), false);
  for (int i = 0; i < model.num_joints(); ++i) {
    if (dh) {
      // The joint variable of a prismatic DH row adds to d, of a revolute one to theta.
      const bool prismatic = model.dh()->rows[i].type == kinematics::JointType::kPrismatic;
      offsets[RobotModel::kDhParamsPerJoint * i + (prismatic ? 0 : 3)] = true;
    } else {
      offsets[RobotModel::kParamsPerJoint * i + 6] = true;
    }
  }
  return offsets;
}

Eigen::MatrixXd GeometricParameterJacobian(const RobotModel& model, ParameterSet set,
                                           const Eigen::Ref<const Eigen::VectorXd>& q,
                                           const std::vector<Eigen::Isometry3d>& X_deflection) {
  return ResolveParameterSet(model, set) == ParameterSet::kDh
             ? model.DhParameterJacobian(q, X_deflection)
             : model.OriginParameterJacobian(q, X_deflection);
}

}  // namespace twincal::calib
