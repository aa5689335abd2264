// SPDX-License-Identifier: MIT
// Shared helpers of the parametric calibration tests: arms, seeded poses, injected errors and
// synthetic measurements from a perturbed ("true") model.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "test_support.h"
#include "twincal/calib/geometric_parameters.h"
#include "twincal/calib/measurement.h"
#include "twincal/calib/parametric_calibration.h"
#include "twincal/kinematics/gravity.h"
#include "twincal/kinematics/pose.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::calib::testing {

inline kinematics::RobotModel LoadDhArm(const std::string& name) {
  return kinematics::LoadDhYamlFile(twincal::testing::DataPath("urdf/" + name + ".dh.yaml"));
}

/// num configurations uniform inside 90 % of the joint limits (+-pi for unlimited joints).
inline std::vector<Eigen::VectorXd> RandomConfigurations(const kinematics::RobotModel& model,
                                                         int num, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.05, 0.95);
  std::vector<Eigen::VectorXd> qs;
  for (int k = 0; k < num; ++k) {
    Eigen::VectorXd q(model.num_joints());
    for (int i = 0; i < model.num_joints(); ++i) {
      const auto& j = model.joints()[i];
      const double lo = std::isfinite(j.lower) ? j.lower : -M_PI;
      const double hi = std::isfinite(j.upper) ? j.upper : M_PI;
      q[i] = lo + u(rng) * (hi - lo);
    }
    qs.push_back(q);
  }
  return qs;
}

/// Measurements of `truth` at qs: X_meas_tool = X_meas_base * X_base_tool(q + c tau(q)) with
/// the translation at the marker, plus Gaussian noise (sigma_position m per axis,
/// sigma_rotation rad per rotation-vector axis) when the sigmas are > 0.
struct SensorSetup {
  Eigen::Isometry3d X_meas_base = Eigen::Isometry3d::Identity();
  Eigen::Vector3d p_tool_marker = Eigen::Vector3d::Zero();
  bool position_only = false;
  double sigma_position = 0;
  double sigma_rotation = 0;
  Eigen::VectorXd compliance;                            // empty: none
  const kinematics::RobotModel* torque_model = nullptr;  // nominal, for tau
  Eigen::Vector3d gravity_base = kinematics::DefaultGravityBase();  // the calibration default
};

inline std::vector<Measurement> Measure(const kinematics::RobotModel& truth,
                                        const std::vector<Eigen::VectorXd>& qs,
                                        const SensorSetup& s, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Measurement> out;
  for (const Eigen::VectorXd& q : qs) {
    Eigen::VectorXd q_eff = q;
    if (s.compliance.size() > 0) {
      q_eff += s.compliance.cwiseProduct(GravityTorques(*s.torque_model, q, s.gravity_base));
    }
    Measurement m;
    m.q = q;
    m.X_meas_tool = s.X_meas_base * truth.ToolPose(q_eff);
    m.X_meas_tool.translation() = m.X_meas_tool * s.p_tool_marker;
    if (s.sigma_position > 0) {
      m.X_meas_tool.translation() += s.sigma_position * Eigen::Vector3d(g(rng), g(rng), g(rng));
    }
    if (s.sigma_rotation > 0) {
      m.X_meas_tool.linear() =
          kinematics::RotationExp(s.sigma_rotation * Eigen::Vector3d(g(rng), g(rng), g(rng))) *
          m.X_meas_tool.linear();
    }
    m.position_only = s.position_only;
    m.sigma_position = s.sigma_position;
    m.sigma_rotation = s.sigma_rotation;
    out.push_back(m);
  }
  return out;
}

/// Nominal + uniform errors in [-fraction, fraction] * half_width on the `entries` listed.
inline Eigen::VectorXd InjectErrors(const Eigen::VectorXd& nominal,
                                    const Eigen::VectorXd& half_width,
                                    const std::vector<int>& entries, double fraction,
                                    std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-fraction, fraction);
  Eigen::VectorXd p = nominal;
  for (const int i : entries) p[i] += u(rng) * half_width[i];
  return p;
}

}  // namespace twincal::calib::testing
