// SPDX-License-Identifier: MIT
// The physical terms of the parametric model (physical_model.h) and the MAP identification:
// closed forms (zero terms = rigid FK, loads = GravityTorques), every analytic Jacobian
// against central differences (the physical block and every cost block of the nonlinear
// calibrator: geometry, tracker frame, marker, physics), the last-move side of an unloaded
// joint, the expected side under a torque spread, and the posterior covariance against its
// closed form.
#include "twincal/calib/physical_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "parametric_test_util.h"
#include "twincal/calib/parametric_refresh.h"

namespace twincal::calib {
namespace {

using testing::LoadDhArm;
using testing::RandomConfigurations;

constexpr double kFkTol = 1e-12;          // m, rad: the same chain evaluated twice
constexpr double kDiffStep = 1e-6;        // central-difference step (SI units of each entry)
constexpr double kJacobianRelTol = 1e-6;  // of the column's norm, central differences
const Eigen::Vector3d kGravity(0, 0, -9.81);

// Realistic physical terms: compliances of 1e-5 to 1e-4 rad/(N m), a 2 kg payload 0.1 m off
// the flange, 0.5 mrad half-play.
Eigen::VectorXd SomePhysics(const kinematics::RobotModel& model, std::mt19937_64& rng) {
  const PhysicalLayout lay{model.num_joints()};
  std::uniform_real_distribution<double> u(1e-5, 1e-4);
  Eigen::VectorXd phi = Eigen::VectorXd::Zero(lay.size());
  for (int i = 0; i < lay.n; ++i) {
    phi[lay.joint_compliance(i)] = u(rng);
    phi[lay.bending(i, 0)] = u(rng);
    phi[lay.bending(i, 1)] = u(rng);
    phi[lay.backlash(i)] = 5e-4;
  }
  phi.segment<4>(lay.payload(0)) << 2.0, 0.0, 0.0, 0.2;
  return phi;
}

// d X_base_tool / d phi of PhysicalToolPose against central differences, loads held.
void ExpectJacobianMatchesCentralDifferences(const kinematics::RobotModel& model,
                                             const BeamGeometry& beams, const PoseLoads& loads,
                                             const Eigen::VectorXd& q, const Eigen::VectorXd& phi,
                                             int pose) {
  Eigen::MatrixXd J;
  PhysicalToolPose(model, beams, loads, q, phi, &J);
  for (int c = 0; c < phi.size(); ++c) {
    Eigen::VectorXd p = phi, m = phi;
    p[c] += kDiffStep;
    m[c] -= kDiffStep;
    const Eigen::Matrix<double, 6, 1> numeric =
        kinematics::PoseError(PhysicalToolPose(model, beams, loads, q, p),
                              PhysicalToolPose(model, beams, loads, q, m)) /
        (2 * kDiffStep);
    EXPECT_LE((J.col(c) - numeric).norm(), kJacobianRelTol * std::max(1.0, numeric.norm()))
        << "pose " << pose << ", parameter " << PhysicalParameterNames(model)[c];
  }
}

TEST(PhysicalModel, ZeroTermsGiveTheRigidForwardKinematics) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const BeamGeometry beams = BeamGeometry::Of(wam);
  std::mt19937_64 rng(3);
  const Eigen::VectorXd phi = Eigen::VectorXd::Zero(PhysicalLayout{7}.size());
  for (const Eigen::VectorXd& q : RandomConfigurations(wam, 20, rng)) {
    const PoseLoads loads = ComputeLoads(wam, beams, q, kGravity);
    const Eigen::Isometry3d X = PhysicalToolPose(wam, beams, loads, q, phi);
    EXPECT_LT(kinematics::PoseError(X, wam.ToolPose(q)).norm(), kFkTol);
  }
}

TEST(PhysicalModel, JointLoadsAreTheGravityTorques) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const BeamGeometry beams = BeamGeometry::Of(wam);
  std::mt19937_64 rng(4);
  for (const Eigen::VectorXd& q : RandomConfigurations(wam, 10, rng)) {
    const PoseLoads loads = ComputeLoads(wam, beams, q, kGravity);
    EXPECT_LT((loads.tau0 - GravityTorques(wam, q, kGravity)).norm(), 1e-12);
  }
  // The WAM's first axis is vertical: no static load, whatever the pose.
  const PoseLoads loads = ComputeLoads(wam, beams, RandomConfigurations(wam, 1, rng)[0], kGravity);
  EXPECT_TRUE(loads.unloaded[0]);
  EXPECT_FALSE(loads.unloaded[1]);
}

TEST(PhysicalModel, UnloadedJointRestsOnTheSideOfItsLastMove) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const BeamGeometry beams = BeamGeometry::Of(wam);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[1] = 0.5;
  Eigen::VectorXd lower = q, higher = q;
  lower[0] -= 0.1;
  higher[0] += 0.1;
  EXPECT_EQ(ComputeLoads(wam, beams, q, kGravity).play_side[0], -1.0);  // no history: below
  EXPECT_EQ(ComputeLoads(wam, beams, q, kGravity, &lower).play_side[0], -1.0);
  EXPECT_EQ(ComputeLoads(wam, beams, q, kGravity, &higher).play_side[0], 1.0);
  // The free play moves the tool by beta about the vertical axis, on that side.
  const PhysicalLayout lay{7};
  Eigen::VectorXd phi = Eigen::VectorXd::Zero(lay.size());
  phi[lay.backlash(0)] = 1e-3;
  const PoseLoads from_above = ComputeLoads(wam, beams, q, kGravity, &higher);
  Eigen::VectorXd q_eff;
  PhysicalToolPose(wam, beams, from_above, q, phi, nullptr, &q_eff);
  EXPECT_NEAR(q_eff[0], q[0] + 1e-3, kFkTol);
}

// An axis near the vertical carries torques that scale with its tilt, and so does its side's
// rounding band: with gravity 2 mrad off the WAM's first axis, joint 1's band is a tenth of
// kBacklashTorqueScale and its side follows tanh(tau / band); the other joints keep the full
// band. The Jacobian holds with the sharper band.
TEST(PhysicalModel, SideBandScalesWithTheTiltOfANearVerticalAxis) {
  constexpr double kTiltRad = 2e-3;
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const BeamGeometry beams = BeamGeometry::Of(wam);
  const Eigen::Vector3d g_tilted = Eigen::AngleAxisd(kTiltRad, Eigen::Vector3d::UnitX()) * kGravity;
  std::mt19937_64 rng(9);
  Eigen::VectorXd q = RandomConfigurations(wam, 1, rng)[0];
  q[1] = 0.8;  // joint 3's axis (along the upper arm) 0.8 rad off the vertical
  const PoseLoads level = ComputeLoads(wam, beams, q, kGravity);
  EXPECT_TRUE(level.unloaded[0]);
  const PoseLoads tilted = ComputeLoads(wam, beams, q, g_tilted);
  ASSERT_FALSE(tilted.unloaded[0]);
  const double band = kBacklashTorqueScale * std::sin(kTiltRad) / kSideScaleTiltRad;
  EXPECT_NEAR(tilted.side_scale[0], band, 1e-12 * band);
  EXPECT_NEAR(std::abs(tilted.tau0[0]), 0.0, 0.1);  // N m: a tilt's torque
  for (int j = 1; j < 4; ++j) EXPECT_EQ(tilted.side_scale[j], kBacklashTorqueScale) << j;
  const PhysicalLayout lay{7};
  Eigen::VectorXd phi = Eigen::VectorXd::Zero(lay.size());
  phi[lay.backlash(0)] = 5e-4;
  Eigen::VectorXd q_eff;
  PhysicalToolPose(wam, beams, tilted, q, phi, nullptr, &q_eff);
  EXPECT_NEAR(q_eff[0] - q[0], 5e-4 * std::tanh(tilted.tau0[0] / band), kFkTol);
  ExpectJacobianMatchesCentralDifferences(wam, beams, tilted, q, SomePhysics(wam, rng), 0);
}

TEST(PhysicalModel, JacobianMatchesCentralDifferences) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const BeamGeometry beams = BeamGeometry::Of(wam);
  std::mt19937_64 rng(5);
  const Eigen::VectorXd phi = SomePhysics(wam, rng);
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(wam, 6, rng);
  for (size_t k = 1; k < qs.size(); ++k) {
    const PoseLoads loads = ComputeLoads(wam, beams, qs[k], kGravity, &qs[k - 1]);
    ExpectJacobianMatchesCentralDifferences(wam, beams, loads, qs[k], phi, static_cast<int>(k));
  }
}

// With the torque's spread given (PoseLoads::tau_sd), the side of a loaded joint is
// E[sign tau] = 2 Phi(tau / sd) - 1: half the play at tau = 0 is the midpoint, and at one sd
// the side is erf(1 / sqrt 2) = 0.6827. Its Jacobian (with the payload column's d side /
// d tau) matches central differences of that prediction.
TEST(PhysicalModel, ExpectedSideUnderATorqueSpread) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const BeamGeometry beams = BeamGeometry::Of(wam);
  const PhysicalLayout lay{7};
  std::mt19937_64 rng(6);
  const Eigen::VectorXd q = RandomConfigurations(wam, 1, rng)[0];
  PoseLoads loads = ComputeLoads(wam, beams, q, kGravity);
  Eigen::VectorXd phi = Eigen::VectorXd::Zero(lay.size());
  phi[lay.backlash(1)] = 5e-4;
  const double tau1 = loads.tau0[1];
  loads.tau_sd = Eigen::VectorXd::Constant(7, std::abs(tau1));  // joint 2 at one sd
  Eigen::VectorXd q_eff;
  PhysicalToolPose(wam, beams, loads, q, phi, nullptr, &q_eff);
  EXPECT_NEAR(q_eff[1] - q[1], 5e-4 * std::copysign(std::erf(1 / std::sqrt(2.0)), tau1), kFkTol);
  // A spread below the model's own scale leaves the model's side.
  PoseLoads sharp = loads;
  sharp.tau_sd.setConstant(0.5 * kBacklashTorqueScale);
  PhysicalToolPose(wam, beams, sharp, q, phi, nullptr, &q_eff);
  EXPECT_NEAR(q_eff[1] - q[1], 5e-4 * std::tanh(tau1 / kBacklashTorqueScale), kFkTol);

  // The Jacobian near a switch: every joint's torque within 1.5 sd of zero.
  phi = SomePhysics(wam, rng);
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::VectorXd qk = RandomConfigurations(wam, 1, rng)[0];
    PoseLoads lk = ComputeLoads(wam, beams, qk, kGravity);
    lk.tau_sd = (lk.tau0.cwiseAbs() / 1.5).cwiseMax(2 * kBacklashTorqueScale);
    ExpectJacobianMatchesCentralDifferences(wam, beams, lk, qk, phi, trial);
  }
}

// The torque spread from the payload's covariance is sqrt(diag(A_tau Sigma A_tau^T)); for a
// mass-only uncertainty, |d tau / d m| times the mass's sd.
TEST(PhysicalModel, TorqueSpreadFromThePayloadCovariance) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const BeamGeometry beams = BeamGeometry::Of(wam);
  std::mt19937_64 rng(7);
  const PoseLoads loads = ComputeLoads(wam, beams, RandomConfigurations(wam, 1, rng)[0], kGravity);
  Eigen::Matrix4d S = Eigen::Matrix4d::Zero();
  S(0, 0) = 0.2 * 0.2;  // 0.2 kg
  const Eigen::VectorXd sd = TorqueStddev(loads, S);
  ASSERT_EQ(sd.size(), 7);
  for (int j = 0; j < 7; ++j) EXPECT_NEAR(sd[j], 0.2 * std::abs(loads.A_tau(j, 0)), kFkTol);
  EXPECT_EQ(TorqueStddev(loads, Eigen::Matrix4d::Zero()).maxCoeff(), 0.0);
}

// Central differences of the whitened residual with respect to one block.
template <typename Residual>
Eigen::MatrixXd NumericBlock(Eigen::VectorXd x, const Residual& residual) {
  const Eigen::VectorXd r0 = residual(x);
  Eigen::MatrixXd J(r0.size(), x.size());
  for (int c = 0; c < x.size(); ++c) {
    const double v = x[c];
    x[c] = v + kDiffStep;
    const Eigen::VectorXd rp = residual(x);
    x[c] = v - kDiffStep;
    const Eigen::VectorXd rm = residual(x);
    x[c] = v;
    J.col(c) = (rp - rm) / (2 * kDiffStep);
  }
  return J;
}

void ExpectBlocksMatchNumeric(bool position_only, bool with_bending) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  std::mt19937_64 rng(6);
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(wam, 2, rng);
  Measurement m;
  m.q = qs[1];
  m.position_only = position_only;
  m.sigma_position = 1e-5;
  m.sigma_rotation = position_only ? 0.0 : 1e-4;
  // A measured pose a few mm and mrad away from the prediction (non-zero residual).
  m.X_meas_tool = wam.ToolPose(m.q);
  m.X_meas_tool.translation() += Eigen::Vector3d(0.002, -0.001, 0.003);
  m.X_meas_tool.linear() =
      kinematics::RotationExp(Eigen::Vector3d(0.003, 0.001, -0.002)) * m.X_meas_tool.linear();
  const Eigen::VectorXd geometry = GetGeometricParameters(wam, ParameterSet::kDh);
  Eigen::Matrix<double, 6, 1> frame;
  frame << 0.3, -0.2, 0.1, 0.05, -0.1, 0.2;
  const Eigen::Vector3d marker(0.01, 0.02, 0.05);
  Eigen::VectorXd physics = SomePhysics(wam, rng);
  if (!with_bending) {
    const PhysicalLayout lay{7};
    for (int i = 0; i < 7; ++i) physics[lay.bending(i, 0)] = physics[lay.bending(i, 1)] = 0;
  }
  const Eigen::VectorXd* prev = &qs[0];
  auto eval = [&](const Eigen::VectorXd& g, const Eigen::Matrix<double, 6, 1>& f,
                  const Eigen::Vector3d& mk, const Eigen::VectorXd& ph) {
    return EvaluateMeasurementResidual(wam, ParameterSet::kDh, m, prev, g, f, mk, ph, kGravity);
  };
  const MeasurementResidual a = eval(geometry, frame, marker, physics);
  const Eigen::MatrixXd Jg = NumericBlock(
      geometry, [&](const Eigen::VectorXd& x) { return eval(x, frame, marker, physics).r; });
  const Eigen::MatrixXd Jf = NumericBlock(Eigen::VectorXd(frame), [&](const Eigen::VectorXd& x) {
    return eval(geometry, x, marker, physics).r;
  });
  const Eigen::MatrixXd Jm = NumericBlock(Eigen::VectorXd(marker), [&](const Eigen::VectorXd& x) {
    return eval(geometry, frame, x, physics).r;
  });
  const Eigen::MatrixXd Jp = NumericBlock(
      physics, [&](const Eigen::VectorXd& x) { return eval(geometry, frame, marker, x).r; });
  // Whitened residuals: entries up to ~1e5 per m; compare relative to the block's scale.
  auto rel = [](const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
    return (A - B).norm() / std::max(1.0, B.norm());
  };
  EXPECT_LT(rel(a.J_geometry, Jg), kJacobianRelTol) << "geometry block";
  EXPECT_LT(rel(a.J_frame, Jf), kJacobianRelTol) << "X_meas_base block";
  EXPECT_LT(rel(a.J_marker, Jm), kJacobianRelTol) << "p_tool_marker block";
  EXPECT_LT(rel(a.J_physics, Jp), kJacobianRelTol) << "physics block";
}

TEST(ParametricGradient, FullPoseBlocksMatchCentralDifferences) {
  ExpectBlocksMatchNumeric(/*position_only=*/false, /*with_bending=*/false);
}
TEST(ParametricGradient, PositionOnlyBlocksWithBendingMatchCentralDifferences) {
  ExpectBlocksMatchNumeric(/*position_only=*/true, /*with_bending=*/true);
}
TEST(ParametricGradient, FullPoseBlocksWithBendingMatchCentralDifferences) {
  ExpectBlocksMatchNumeric(/*position_only=*/false, /*with_bending=*/true);
}

TEST(MapCalibration, RunsFromOneMeasurementWithinThePrior) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  kinematics::RobotModel truth = wam;
  std::mt19937_64 rng(7);
  Eigen::VectorXd p = GetGeometricParameters(wam, ParameterSet::kDh);
  std::uniform_real_distribution<double> u(-1e-3, 1e-3);
  for (int i = 0; i < p.size(); ++i) p[i] += u(rng);
  SetGeometricParameters(p, ParameterSet::kDh, &truth);
  testing::SensorSetup sensor;
  sensor.position_only = true;
  sensor.sigma_position = 1e-5;
  const std::vector<Measurement> one =
      testing::Measure(truth, RandomConfigurations(wam, 1, rng), sensor, rng);
  NonlinearCalibrationOptions o;
  o.priors.enabled = true;
  const NonlinearCalibrationResult r = CalibrateNonlinear(wam, one, o);
  ASSERT_TRUE(r.summary.IsSolutionUsable()) << r.summary.BriefReport();
  // Three residuals, 28 unknowns: the measured point is matched, the rest stays near the
  // prior mean (the nominal), and no variance exceeds the prior's.
  EXPECT_LT(r.summary.rms_position, 3 * sensor.sigma_position);
  const int P = static_cast<int>(p.size());
  EXPECT_EQ(r.summary.num_estimated, P);
  for (int i = 0; i < P; ++i) {
    const double prior_var = std::pow(i % 4 == 3   ? o.priors.encoder_offset_rad
                                      : i % 4 == 2 ? o.priors.angle_rad
                                                   : o.priors.length_m,
                                      2);
    EXPECT_LE(r.covariance(i, i), prior_var * (1 + 1e-9)) << r.all_names[i];
    EXPECT_LT(std::abs(r.parameters[i] - r.nominal_parameters[i]), 4 * std::sqrt(prior_var))
        << r.all_names[i];
    EXPECT_EQ(r.prior_stddev[i], std::sqrt(prior_var)) << r.all_names[i];
  }
  // The result carries the prior it solved with, for every entry of all_values.
  ASSERT_EQ(r.prior_stddev.size(), r.all_values.size());
  EXPECT_EQ(r.prior_stddev[P], o.priors.X_meas_base_position_m);
  EXPECT_EQ(r.prior_stddev[P + 3], o.priors.X_meas_base_rotation_rad);
  EXPECT_EQ(r.prior_stddev[P + 6], o.priors.marker_m);
  o.priors.enabled = false;
  const NonlinearCalibrationResult plain = CalibrateNonlinear(wam, one, o);
  EXPECT_TRUE(plain.prior_stddev.array().isInf().all());
}

// The payload's mass is not negative: the MAP fit keeps it >= 0. Started from a negative mass
// (the mirror basin a fit near backlash switches can fall into), it ends where a start at the
// true payload ends, within 3 sd of the truth.
TEST(MapCalibration, PayloadMassStaysNonNegative) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const BeamGeometry beams = BeamGeometry::Of(wam);
  const PhysicalLayout lay{7};
  std::mt19937_64 rng(9);
  Eigen::VectorXd truth = SomePhysics(wam, rng);
  for (int j = 0; j < 7; ++j) {  // bending and the payload only
    truth[lay.joint_compliance(j)] = 0.0;
    truth[lay.backlash(j)] = 0.0;
  }
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(wam, 60, rng);
  std::normal_distribution<double> noise(0.0, 1e-5);
  std::vector<Measurement> ms;
  const Eigen::VectorXd home = Eigen::VectorXd::Zero(7);
  for (size_t k = 0; k < qs.size(); ++k) {
    const PoseLoads loads = ComputeLoads(wam, beams, qs[k], kGravity, PreviousCommand(qs, k, home));
    Measurement m;
    m.q = qs[k];
    m.position_only = true;
    m.sigma_position = 1e-5;
    m.X_meas_tool = PhysicalToolPose(wam, beams, loads, qs[k], truth);
    m.X_meas_tool.translation() += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    ms.push_back(m);
  }
  auto fit = [&](double mass_initial) {
    NonlinearCalibrationOptions o;
    o.priors.enabled = true;
    o.gravity_base = kGravity;
    o.physics.link_bending = o.physics.payload = true;
    o.physics_initial = Eigen::VectorXd::Zero(lay.size());
    o.physics_initial[lay.payload(0)] = mass_initial;  // kg
    return CalibrateNonlinear(wam, ms, o);
  };
  const NonlinearCalibrationResult r = fit(-10.0), from_truth = fit(truth[lay.payload(0)]);
  ASSERT_TRUE(r.summary.IsSolutionUsable()) << r.summary.BriefReport();
  EXPECT_GE(r.physics[lay.payload(0)], 0.0);
  const int mass = static_cast<int>(r.parameters.size()) + 9 + lay.payload(0);
  EXPECT_NEAR(r.all_values[mass], from_truth.all_values[mass], 1e-3 * r.stddev[mass]);
  EXPECT_NEAR(r.all_values[mass], truth[lay.payload(0)], 3 * r.stddev[mass]);
  EXPECT_LT(r.summary.rms_position, 3 * 1e-5);
}

TEST(MapCalibration, PosteriorCovarianceIsTheGaussNewtonClosedForm) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  std::mt19937_64 rng(8);
  testing::SensorSetup sensor;
  sensor.position_only = true;
  sensor.sigma_position = 1e-5;
  const std::vector<Eigen::VectorXd> qs = RandomConfigurations(wam, 12, rng);
  const std::vector<Measurement> ms = testing::Measure(wam, qs, sensor, rng);
  NonlinearCalibrationOptions o;
  o.priors.enabled = true;
  o.physics.joint_compliance = true;
  const NonlinearCalibrationResult r = CalibrateNonlinear(wam, ms, o);
  ASSERT_TRUE(r.summary.IsSolutionUsable()) << r.summary.BriefReport();
  // (J^T J + Sigma_0^-1)^-1 over geometry and joint compliance, from the evaluated blocks.
  const int P = static_cast<int>(r.parameters.size());
  const int n = 7;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(P + n, P + n);
  Eigen::Matrix<double, 6, 1> frame = Eigen::Matrix<double, 6, 1>::Zero();
  for (size_t k = 0; k < ms.size(); ++k) {
    const MeasurementResidual e = EvaluateMeasurementResidual(
        wam, ParameterSet::kDh, ms[k], k ? &qs[k - 1] : nullptr, r.parameters, frame,
        Eigen::Vector3d::Zero(), r.physics, o.gravity_base);
    Eigen::MatrixXd J(e.r.size(), P + n);
    J << e.J_geometry, e.J_physics.leftCols(n);
    H += J.transpose() * J;
  }
  for (int i = 0; i < P; ++i) {
    const double s = i % 4 == 3   ? o.priors.encoder_offset_rad
                     : i % 4 == 2 ? o.priors.angle_rad
                                  : o.priors.length_m;
    H(i, i) += 1 / (s * s);
  }
  for (int i = 0; i < n; ++i) H(P + i, P + i) += 1 / std::pow(o.priors.compliance, 2);
  const Eigen::MatrixXd C = H.inverse();
  const int phys0 = P + 6 + 3;
  for (int a = 0; a < P + n; ++a) {
    const int ia = a < P ? a : phys0 + (a - P);
    for (int b = 0; b < P + n; ++b) {
      const int ib = b < P ? b : phys0 + (b - P);
      EXPECT_NEAR(r.covariance(ia, ib), C(a, b), 1e-6 * std::sqrt(C(a, a) * C(b, b)))
          << r.all_names[ia] << ", " << r.all_names[ib];
    }
  }
}

// NonlinearCalibrationResult::PredictionJacobians (the selection's parametric variance reads
// it) against central differences of PredictMeasurement over every entry of all_values, at an
// estimate with a tracker frame, a marker and every physical term, link bending included (the
// geometry columns are those of the deflected chain).
TEST(ParametricGradient, PredictionJacobiansMatchCentralDifferences) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  const int n = wam.num_joints();
  const PhysicalLayout lay{n};
  std::mt19937_64 rng(9);
  ParametricStepOptions step;
  NonlinearCalibrationResult e = NominalEstimate(wam, step);
  const Eigen::VectorXd physics = SomePhysics(wam, rng);
  const int P = static_cast<int>(e.parameters.size());
  Eigen::VectorXd values(P + 6 + 3 + lay.size());
  std::uniform_real_distribution<double> u(-1e-3, 1e-3);
  Eigen::VectorXd geometry = e.parameters;
  for (int i = 0; i < P; ++i) geometry[i] += u(rng);
  values << geometry, 0.4, -0.3, 0.2, 0.1, -0.2, 0.3, 0.01, 0.02, 0.04, physics;
  auto set = [&](const Eigen::VectorXd& v) {
    e.parameters = v.head(P);
    SetGeometricParameters(e.parameters, e.parameter_set, &e.model);
    e.X_meas_base.translation() = v.segment<3>(P);
    e.X_meas_base.linear() = kinematics::RotationExp(v.segment<3>(P + 3));
    e.p_tool_marker = v.segment<3>(P + 6);
    e.physics = v.tail(lay.size());
    e.all_values = v;
  };
  set(values);
  Eigen::MatrixXd Q3(n, 3);
  for (int j = 0; j < 3; ++j) Q3.col(j) = RandomConfigurations(wam, 1, rng)[0];
  for (const bool position_only : {false, true}) {
    const Eigen::MatrixXd J = e.PredictionJacobians(Q3, position_only);
    const Eigen::Index M = Q3.cols();
    ASSERT_EQ(J.rows(), (position_only ? 3 : 6) * M);
    ASSERT_EQ(J.cols(), values.size());
    Eigen::MatrixXd numeric(J.rows(), J.cols());
    for (int c = 0; c < values.size(); ++c) {
      Eigen::VectorXd vp = values, vm = values;
      vp[c] += kDiffStep;
      vm[c] -= kDiffStep;
      for (Eigen::Index j = 0; j < M; ++j) {
        set(vp);
        const Eigen::Isometry3d Xp = e.PredictMeasurement(Q3.col(j));
        set(vm);
        const Eigen::Isometry3d Xm = e.PredictMeasurement(Q3.col(j));
        set(values);
        const Eigen::Isometry3d X0 = e.PredictMeasurement(Q3.col(j));
        numeric.block(3 * j, c, 3, 1) = (Xp.translation() - Xm.translation()) / (2 * kDiffStep);
        if (!position_only) {
          numeric.block(3 * M + 3 * j, c, 3, 1) =
              (kinematics::RotationLog(Xp.linear() * X0.linear().transpose()) -
               kinematics::RotationLog(Xm.linear() * X0.linear().transpose())) /
              (2 * kDiffStep);
        }
      }
    }
    for (int c = 0; c < values.size(); ++c) {
      EXPECT_LE((J.col(c) - numeric.col(c)).norm(),
                kJacobianRelTol * std::max(1.0, numeric.col(c).norm()))
          << (position_only ? "position rows, " : "pose rows, ") << "column " << c;
    }
  }
}

}  // namespace
}  // namespace twincal::calib
