// SPDX-License-Identifier: MIT
// The residual shared by both calibrators (measurement_residual.h) and the linearization the
// Lin-QP iterations solve (LinearizeMeasurements), against central differences: the map T
// from a tool-pose perturbation to the whitened residual (full pose and position only, at a
// non-zero error), its identification form at zero error, and the stacked Jacobian over
// every geometric parameter. Also the static gravity torques as -dV/dq of the potential.
#include "twincal/calib/measurement_residual.h"

#include <gtest/gtest.h>

#include <random>

#include "parametric_test_util.h"
#include "twincal/calib/gravity_torques.h"
#include "twincal/calib/linear_calibration.h"

namespace twincal::calib {
namespace {

using testing::LoadDhArm;
using testing::RandomConfigurations;

constexpr double kDiffStep = 1e-6;        // m or rad, central differences
constexpr double kJacobianRelTol = 1e-6;  // of the block's norm (whitened entries up to 1e5)
constexpr double kExactTol = 1e-12;       // two evaluations of the same closed form
const Eigen::Vector3d kGravity(0, 0, -9.81);

double Rel(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  return (analytic - numeric).norm() / std::max(1.0, numeric.norm());
}

// X moved by [dp (m); dtheta (rad)]: base frame, at the tool origin (EvaluatePoseResidual's
// convention).
Eigen::Isometry3d Perturb(const Eigen::Isometry3d& X, const kinematics::Vector6d& d) {
  Eigen::Isometry3d Y = X;
  Y.translation() += d.head<3>();
  Y.linear() = kinematics::RotationExp(d.tail<3>()) * X.linear();
  return Y;
}

Measurement MeasurementNear(const kinematics::RobotModel& model, const Eigen::VectorXd& q,
                            bool position_only) {
  Measurement m;
  m.q = q;
  m.position_only = position_only;
  m.sigma_position = 1e-4;
  m.sigma_rotation = position_only ? 0.0 : 2e-4;
  m.X_meas_tool = model.ToolPose(q);  // a few mm and mrad from any prediction below
  m.X_meas_tool.translation() += Eigen::Vector3d(0.003, -0.002, 0.001);
  m.X_meas_tool.linear() =
      kinematics::RotationExp(Eigen::Vector3d(-0.002, 0.004, 0.001)) * m.X_meas_tool.linear();
  return m;
}

void ExpectPoseMapMatchesCentralDifferences(bool position_only) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  std::mt19937_64 rng(21);
  const Eigen::Isometry3d X_meas_base = kinematics::IsometryFromXyzRpy(
      Eigen::Vector3d(1.0, -0.5, 0.2), Eigen::Vector3d(0.1, -0.3, 2.0));
  const Eigen::Vector3d p_tool_marker(0.02, -0.01, 0.06);
  for (const Eigen::VectorXd& q : RandomConfigurations(wam, 5, rng)) {
    Measurement m = MeasurementNear(wam, q, position_only);
    m.X_meas_tool = X_meas_base * m.X_meas_tool;
    const Eigen::Isometry3d X_base_tool = wam.ToolPose(q);
    const PoseResidual e = EvaluatePoseResidual(m, X_base_tool, X_meas_base, p_tool_marker);
    Eigen::MatrixXd numeric(e.r.size(), 6);
    for (int c = 0; c < 6; ++c) {
      const kinematics::Vector6d d = kDiffStep * kinematics::Vector6d::Unit(c);
      numeric.col(c) =
          (EvaluatePoseResidual(m, Perturb(X_base_tool, d), X_meas_base, p_tool_marker).r -
           EvaluatePoseResidual(m, Perturb(X_base_tool, -d), X_meas_base, p_tool_marker).r) /
          (2 * kDiffStep);
    }
    EXPECT_LT(Rel(e.T, numeric), kJacobianRelTol) << "q " << q.transpose();
  }
}

TEST(PoseResidual, MapMatchesCentralDifferencesForFullPoses) {
  ExpectPoseMapMatchesCentralDifferences(/*position_only=*/false);
}
TEST(PoseResidual, MapMatchesCentralDifferencesForPositions) {
  ExpectPoseMapMatchesCentralDifferences(/*position_only=*/true);
}

TEST(PoseResidual, IdentificationMapIsTheExactOneAtZeroError) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  std::mt19937_64 rng(22);
  const Eigen::Isometry3d X_meas_base =
      kinematics::IsometryFromXyzRpy(Eigen::Vector3d(0.3, 0.2, -0.1), Eigen::Vector3d(0.5, 0, 1));
  const Eigen::Vector3d p_tool_marker(0, 0.03, 0.05);
  const Eigen::VectorXd q = RandomConfigurations(wam, 1, rng)[0];
  Measurement m = MeasurementNear(wam, q, false);
  Eigen::Isometry3d X = X_meas_base * wam.ToolPose(q);
  X.translation() = X * p_tool_marker;
  m.X_meas_tool = X;  // measured = predicted
  const PoseResidual exact = EvaluatePoseResidual(m, wam.ToolPose(q), X_meas_base, p_tool_marker);
  const PoseResidual id =
      EvaluatePoseResidual(m, wam.ToolPose(q), X_meas_base, p_tool_marker, true);
  EXPECT_LT(exact.r.norm(), kJacobianRelTol);
  EXPECT_LT((exact.T - id.T).norm(), kExactTol * std::max(1.0, exact.T.norm()));
}

// LinearizeMeasurements' Jacobian dr/dp over every geometric parameter (DH table and joint
// origins) against central differences of the stacked residual.
void ExpectLinearizationMatchesCentralDifferences(const kinematics::RobotModel& arm,
                                                  ParameterSet set) {
  std::mt19937_64 rng(23);
  std::vector<Measurement> ms;
  int k = 0;
  for (const Eigen::VectorXd& q : RandomConfigurations(arm, 4, rng))
    ms.push_back(MeasurementNear(arm, q, /*position_only=*/(k++ % 2) == 1));
  const Eigen::Isometry3d X_meas_base =
      kinematics::IsometryFromXyzRpy(Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(0.2, 0.1, 0));
  const Eigen::Vector3d p_tool_marker(0.01, 0.02, 0.03);
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  LinearizeMeasurements(arm, set, ms, X_meas_base, p_tool_marker, &r, &J);
  const Eigen::VectorXd p0 = GetGeometricParameters(arm, set);
  Eigen::MatrixXd numeric(r.size(), p0.size());
  for (int c = 0; c < p0.size(); ++c) {
    auto residual = [&](double h) {
      Eigen::VectorXd p = p0;
      p[c] += h;
      kinematics::RobotModel moved = arm;
      SetGeometricParameters(p, set, &moved);
      Eigen::VectorXd out;
      LinearizeMeasurements(moved, set, ms, X_meas_base, p_tool_marker, &out, nullptr);
      return out;
    };
    numeric.col(c) = (residual(kDiffStep) - residual(-kDiffStep)) / (2 * kDiffStep);
  }
  EXPECT_LT(Rel(J, numeric), kJacobianRelTol);
}

TEST(LinearizeMeasurements, DhJacobianMatchesCentralDifferences) {
  ExpectLinearizationMatchesCentralDifferences(LoadDhArm("wam7"), ParameterSet::kDh);
}
TEST(LinearizeMeasurements, JointOriginJacobianMatchesCentralDifferences) {
  const kinematics::RobotModel urdf =
      kinematics::LoadUrdfFile(twincal::testing::DataPath("urdf/wam7.urdf"));
  ASSERT_FALSE(urdf.dh());
  ExpectLinearizationMatchesCentralDifferences(urdf, ParameterSet::kOrigin);
}

// tau_i = -dV/dq_i with V(q) = -sum_b m_b g . p_base_com_b(q) (GravityTorques' contract).
TEST(GravityTorques, AreMinusTheGradientOfThePotential) {
  constexpr double kTorqueTol = 1e-6;  // N m, central differences on a ~100 N m scale
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  auto potential = [&](const Eigen::VectorXd& q) {
    std::vector<Eigen::Isometry3d> frames;
    wam.FramePoses(q, &frames);
    double V = 0;
    for (int b = 1; b <= wam.num_joints(); ++b) {
      const kinematics::Inertial& in = wam.bodies()[b].inertial;
      V -= in.mass * kGravity.dot(frames[b] * in.p_body_com);
    }
    return V;
  };
  std::mt19937_64 rng(24);
  for (const Eigen::VectorXd& q : RandomConfigurations(wam, 5, rng)) {
    const Eigen::VectorXd tau = GravityTorques(wam, q, kGravity);
    EXPECT_GT(tau.norm(), 1.0);  // loaded: the check is not vacuous
    for (int i = 0; i < wam.num_joints(); ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += kDiffStep;
      qm[i] -= kDiffStep;
      EXPECT_NEAR(tau[i], -(potential(qp) - potential(qm)) / (2 * kDiffStep), kTorqueTol)
          << "joint " << i;
    }
  }
}

}  // namespace
}  // namespace twincal::calib
