// SPDX-License-Identifier: MIT
// Fuzzes the model-file loader (model.yaml of run and calibrate) and one prediction: any
// input either loads and predicts finite values or throws kinematics::ModelError.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "twincal/calib/corrected_model.h"
#include "twincal/kinematics/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto model = twincal::calib::CorrectedModel::LoadString(text, "fuzz.model.yaml");
    const auto p = model.Predict(Eigen::VectorXd::Zero(model.num_joints()));
    if (!p.X_meas_tool.matrix().allFinite()) std::abort();
  } catch (const twincal::kinematics::ModelError&) {
  }
  return 0;
}
