// SPDX-License-Identifier: MIT
// Each physical term of the parametric model recovered from the Bullet twin with that term
// alone injected (the way the twin's distortions are tested): link bending, backlash (on a
// loaded and on an unloaded joint) and an unknown payload on bending links; then all of them
// with the paper's geometric errors, where the loads must come from the fitted geometry. The
// WAM (DH, its nominal inertials), a position-only sensor with 1 um noise, measurements in
// sequence.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <random>

#include "parametric_test_util.h"
#include "twincal/calib/parameter_bounds.h"
#include "twincal/calib/parametric_refresh.h"
#include "twincal/calib/physical_model.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/twin.h"

namespace twincal::calib {
namespace {

using testing::LoadDhArm;
using testing::RandomConfigurations;

constexpr double kSensorSigma = 1e-6;  // m per axis
constexpr int kMeasurements = 60;
constexpr int kHoldout = 60;
// Hold-out position RMS the recovered model must reach (m): a few sensor sigmas, against
// 0.1 to 1 mm for the rigid model.
constexpr double kHoldoutRmsM = 5e-6;

struct Recovery {
  NonlinearCalibrationResult result;
  double holdout_rms = 0, rigid_rms = 0;  // m
};

// Position-only measurements of `twin` at qs, taken in that order.
std::vector<Measurement> MeasureInSequence(twin::Twin& twin,
                                           const std::vector<Eigen::VectorXd>& qs) {
  std::vector<Measurement> ms;
  for (const Eigen::VectorXd& q : qs) {
    Measurement m;
    m.q = q;
    m.X_meas_tool = twin.Measure(q).X_meas_marker_measured;
    m.position_only = true;
    m.sigma_position = kSensorSigma;
    ms.push_back(m);
  }
  return ms;
}

// The twin's true marker positions at qs, each pose approached from 1 mrad below (as the
// model predicts a pose with no history).
std::vector<Eigen::Vector3d> TruthFromBelow(twin::Twin& twin, const kinematics::RobotModel& model,
                                            const std::vector<Eigen::VectorXd>& qs) {
  std::vector<Eigen::Vector3d> p_true;
  for (const Eigen::VectorXd& q : qs) {
    twin.Measure((q.array() - 1e-3).max(model.LowerLimits().array()).matrix());
    p_true.push_back(twin.Measure(q).X_meas_marker_truth.translation());
  }
  return p_true;
}

// Measures kMeasurements poses in sequence with `twin`, fits with `options` (the geometry
// held at the nominal: only the physical terms are estimated), and scores kHoldout new
// poses, each approached from below (as the model predicts a pose with no history).
Recovery Recover(const kinematics::RobotModel& wam, const twin::TwinOptions& twin_options,
                 NonlinearCalibrationOptions options) {
  twin::Twin twin(wam, twin_options, 11);
  std::mt19937_64 rng(12);
  std::vector<Measurement> ms =
      MeasureInSequence(twin, RandomConfigurations(wam, kMeasurements, rng));
  options.mask.assign(NumGeometricParameters(wam, ParameterSet::kDh), false);
  options.estimate_encoder_offsets = false;
  options.priors.enabled = true;
  options.gravity_base = twin_options.simulation.gravity;
  Recovery r;
  r.result = CalibrateNonlinear(wam, ms, options);
  const std::vector<Eigen::VectorXd> holdout = RandomConfigurations(wam, kHoldout, rng);
  const std::vector<Eigen::Vector3d> p_true = TruthFromBelow(twin, wam, holdout);
  double s = 0, s_rigid = 0;
  for (size_t i = 0; i < holdout.size(); ++i) {
    s += (r.result.PredictMeasurement(holdout[i]).translation() - p_true[i]).squaredNorm();
    s_rigid += (wam.ToolPose(holdout[i]).translation() - p_true[i]).squaredNorm();
  }
  r.holdout_rms = std::sqrt(s / kHoldout);
  r.rigid_rms = std::sqrt(s_rigid / kHoldout);
  std::printf("%s\n  hold-out RMS %.3g m (rigid model %.3g m)\n",
              r.result.summary.BriefReport().c_str(), r.holdout_rms, r.rigid_rms);
  return r;
}

twin::TwinOptions PositionSensor() {
  twin::TwinOptions o;
  o.sensor.kind = twin::SensorOptions::Kind::kPosition;
  o.sensor.sigma_position = kSensorSigma;
  return o;
}

// Bending stiffness (N m/rad) of the WAM links with a beam (bodies 3, 4, 5, 7).
const std::vector<std::pair<int, double>> kStiffness = {{3, 3e4}, {4, 2e4}, {5, 1e4}, {7, 5e3}};

void AddBending(const kinematics::RobotModel& wam, twin::TwinOptions* o) {
  for (const auto& [body, k] : kStiffness) {
    twin::LinkBending b;
    b.link = wam.bodies()[body].name;
    b.stiffness = k;
    o->bending.push_back(b);
  }
}

TEST(PhysicalRecovery, LinkBendingFromTheTwin) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  twin::TwinOptions o = PositionSensor();
  AddBending(wam, &o);
  NonlinearCalibrationOptions nl;
  nl.physics.link_bending = true;
  const Recovery r = Recover(wam, o, nl);
  ASSERT_TRUE(r.result.summary.IsSolutionUsable());
  EXPECT_GT(r.rigid_rms, 1e-4);  // the injected sag matters
  EXPECT_LT(r.holdout_rms, kHoldoutRmsM);
  // Each well-determined compliance (posterior sigma below 2 % of 1/k) within 5 % of 1/k.
  const PhysicalLayout lay{7};
  const int base = static_cast<int>(r.result.parameters.size()) + 9;
  int checked = 0;
  for (const auto& [body, k] : kStiffness) {
    for (int a = 0; a < 2; ++a) {
      const int i = lay.bending(body - 1, a);
      if (r.result.stddev[base + i] > 0.02 / k) continue;
      ++checked;
      EXPECT_NEAR(r.result.physics[i], 1.0 / k, 0.05 / k) << r.result.all_names[base + i];
    }
  }
  EXPECT_GE(checked, 4);
}

TEST(PhysicalRecovery, BacklashOnLoadedAndUnloadedJointsFromTheTwin) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  twin::TwinOptions o = PositionSensor();
  constexpr double kWidth = 2e-3;             // rad, total play
  for (const char* j : {"j1", "j2", "j4"}) {  // j1's axis is vertical: no static load
    twin::JointBacklash b;
    b.joint = j;
    b.width = kWidth;
    o.backlash.push_back(b);
  }
  NonlinearCalibrationOptions nl;
  nl.physics.backlash = true;
  const Recovery r = Recover(wam, o, nl);
  ASSERT_TRUE(r.result.summary.IsSolutionUsable());
  EXPECT_GT(r.rigid_rms, 2e-4);
  EXPECT_LT(r.holdout_rms, kHoldoutRmsM);
  const PhysicalLayout lay{7};
  for (const int j : {0, 1, 3}) {
    EXPECT_NEAR(r.result.physics[lay.backlash(j)], kWidth / 2, 0.02 * kWidth / 2) << "joint " << j;
  }
  EXPECT_NEAR(r.result.physics[lay.backlash(2)], 0.0, 0.02 * kWidth / 2);
}

TEST(PhysicalRecovery, UnknownPayloadOnBendingLinksFromTheTwin) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  twin::TwinOptions o = PositionSensor();
  AddBending(wam, &o);
  o.payload.mass = 2.0;
  o.payload.p_tool_com = Eigen::Vector3d(0, 0, 0.1);
  NonlinearCalibrationOptions nl;
  nl.physics.link_bending = true;
  nl.physics.payload = true;
  const Recovery r = Recover(wam, o, nl);
  ASSERT_TRUE(r.result.summary.IsSolutionUsable());
  EXPECT_LT(r.holdout_rms, kHoldoutRmsM);
  const PhysicalLayout lay{7};
  EXPECT_NEAR(r.result.physics[lay.payload(0)], 2.0, 0.2) << "payload mass (kg)";
}

// Loads on the fitted geometry (IdentifyParametric's fixed point) against loads on the nominal:
// with Table I errors of up to 0.2 m in link offsets the nominal's gravity torques change sign
// near zero load, and each flipped backlash side costs b/2 times the reach at that pose.
TEST(PhysicalRecovery, BacklashBendingAndPayloadOnAPerturbedArmNeedLoadsOnTheFittedGeometry) {
  const kinematics::RobotModel wam = LoadDhArm("wam7");
  twin::TwinOptions o = PositionSensor();
  o.geometric.parameters = twin::GeometricPerturbation::Parameters::kDh;
  o.geometric.bounds_file = twincal::testing::DataPath("urdf/wam7.bounds.yaml");
  o.encoder_offsets.values =
      (Eigen::VectorXd(7) << 2e-3, -3e-3, 1e-3, 2.5e-3, -2e-3, 3e-3, -1e-3).finished();
  AddBending(wam, &o);
  for (const char* j : {"j1", "j2", "j3", "j4"}) {
    twin::JointBacklash b;
    b.joint = j;
    b.width = 1e-3;
    o.backlash.push_back(b);
  }
  o.payload.mass = 2.0;
  o.payload.p_tool_com = Eigen::Vector3d(0, 0, 0.1);
  twin::Twin twin(wam, o, 21);
  std::mt19937_64 rng(22);
  const std::vector<Measurement> ms = MeasureInSequence(twin, RandomConfigurations(wam, 150, rng));
  const std::vector<Eigen::VectorXd> holdout = RandomConfigurations(wam, kHoldout, rng);
  const std::vector<Eigen::Vector3d> p_true = TruthFromBelow(twin, wam, holdout);
  ParametricStepOptions step;
  step.physics.link_bending = step.physics.backlash = step.physics.payload = true;
  step.gravity_base = o.simulation.gravity;
  step.use_priors = true;  // as scenarios/wam7_real.yaml: the Table I bounds as priors
  step.priors.bounds = LoadDhBounds(o.geometric.bounds_file, wam);
  auto holdout_rms = [&](int load_passes) {
    step.max_load_passes = load_passes;
    bool ok = false;
    const ParametricEstimate e = IdentifyParametric(wam, NominalEstimate(wam, step), ms, step, &ok);
    EXPECT_TRUE(ok);
    double s = 0;
    for (size_t i = 0; i < holdout.size(); ++i)
      s += (e.PredictMeasurement(holdout[i]).translation() - p_true[i]).squaredNorm();
    const double rms = std::sqrt(s / holdout.size());
    std::printf("load passes %d: fit RMS %.3g m, hold-out RMS %.3g m\n", load_passes,
                e.summary.rms_position, rms);
    return std::make_pair(e.summary.rms_position, rms);
  };
  const auto [fit_nominal_loads, rms_nominal_loads] = holdout_rms(0);
  const auto [fit, rms] = holdout_rms(2);
  // The fit RMS replays the sequence (each pose reached from the one before), so it is the
  // sensor noise (sqrt(3) sigma for a position) once the model is right.
  EXPECT_LT(fit, 4 * kSensorSigma);
  EXPECT_LT(rms, 4 * kHoldoutRmsM);
  EXPECT_GT(rms_nominal_loads, 3 * rms);
  (void)fit_nominal_loads;
}

// A base that is not level (sensor_level): the WAM from its URDF with joint 1's origin rolled
// by 2 mrad, backlash on joints 1 to 4, seen by a levelled tracker at an unknown placement.
// The roll is kinematically the measurement frame's: the fit may put it in either, and with
// gravity fixed in the base frame the loads then miss it. Joint 1 (its axis 2 mrad off the
// vertical) is then taken as unloaded where the twin's play follows its torque of 0.01 to
// 0.04 N m. A levelled sensor states where gravity is whichever way the fit splits the roll;
// on a level base it changes nothing.
struct LevelFit {
  Eigen::Vector3d gravity_base;
  double fit_rms = 0, holdout_rms = 0;  // m
};

LevelFit FitOnATiltedBase(double base_roll_rad, bool sensor_level) {
  constexpr int kPoses = 100;
  const kinematics::RobotModel wam =
      kinematics::LoadRobot(twincal::testing::DataPath("urdf/wam7.urdf"));
  twin::TwinOptions o = PositionSensor();
  o.geometric.parameters = twin::GeometricPerturbation::Parameters::kOrigin;
  o.geometric.delta = Eigen::VectorXd::Zero(wam.num_origin_parameters());
  o.geometric.delta[3] = base_roll_rad;  // j1.roll
  for (const char* j : {"j1", "j2", "j3", "j4"}) {
    twin::JointBacklash b;
    b.joint = j;
    b.width = 1e-3;
    o.backlash.push_back(b);
  }
  o.sensor.X_meas_base =
      Eigen::Translation3d(1.5, -0.5, -0.2) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  twin::Twin twin(wam, o, 31);
  std::mt19937_64 rng(32);
  const std::vector<Measurement> ms =
      MeasureInSequence(twin, RandomConfigurations(wam, kPoses, rng));
  ParametricStepOptions step;
  step.physics.backlash = true;
  step.estimate_X_meas_base = true;
  step.use_priors = true;
  step.gravity_base = o.simulation.gravity;
  step.sensor_level = sensor_level;
  bool ok = false;
  const ParametricEstimate e = IdentifyParametric(wam, NominalEstimate(wam, step), ms, step, &ok);
  EXPECT_TRUE(ok);
  LevelFit f;
  f.gravity_base = e.gravity_base;
  f.fit_rms = e.summary.rms_position;
  const std::vector<Eigen::VectorXd> holdout = RandomConfigurations(wam, kHoldout, rng);
  const std::vector<Eigen::Vector3d> p_true = TruthFromBelow(twin, wam, holdout);
  double s = 0;
  for (size_t i = 0; i < holdout.size(); ++i)
    s += (e.PredictMeasurement(holdout[i]).translation() - p_true[i]).squaredNorm();
  f.holdout_rms = std::sqrt(s / kHoldout);
  std::printf(
      "base roll %g rad, sensor_level %d: gravity in the base frame [%.4g %.4g %.4g] "
      "m/s^2, fit RMS %.3g m, hold-out RMS %.3g m\n",
      base_roll_rad, sensor_level, f.gravity_base.x(), f.gravity_base.y(), f.gravity_base.z(),
      f.fit_rms, f.holdout_rms);
  return f;
}

TEST(PhysicalRecovery, ALevelledSensorGivesTheLoadsOfABaseThatIsNotLevel) {
  constexpr double kBaseRollRad = 2e-3;
  const Eigen::Vector3d g_given = twin::TwinOptions().simulation.gravity;
  const LevelFit level = FitOnATiltedBase(kBaseRollRad, true);
  const LevelFit fixed = FitOnATiltedBase(kBaseRollRad, false);
  // The levelled fit's gravity is tilted by the roll in its base frame (to 5%), the other's
  // is the given one.
  EXPECT_EQ(fixed.gravity_base, g_given);
  EXPECT_NEAR(level.gravity_base.norm(), g_given.norm(), 1e-12 * g_given.norm());
  EXPECT_NEAR(level.gravity_base.head<2>().norm() / g_given.norm(), kBaseRollRad,
              0.05 * kBaseRollRad);
  // Measured: 250 um without, 22.6 um with (86 um with the side's full band on joint 1).
  EXPECT_GT(fixed.holdout_rms, 5 * level.holdout_rms);
  EXPECT_LT(level.holdout_rms, 8 * kHoldoutRmsM);
  // On a level base the fit's tilt is noise, below the level tolerance: the same fit.
  const LevelFit level_base = FitOnATiltedBase(0.0, true);
  const LevelFit level_base_fixed = FitOnATiltedBase(0.0, false);
  EXPECT_EQ(level_base.gravity_base, g_given);
  EXPECT_EQ(level_base.holdout_rms, level_base_fixed.holdout_rms);
  EXPECT_LT(level_base.holdout_rms, 2 * kHoldoutRmsM);
}

// The payload's centre bound (payload_radius_m): the lander arm with bending links and no
// payload, where the fit lets a few grams of payload carry first moments that stand for the
// bending the model does not capture, a centre metres from the flange. With the bound the
// centre stays within it.
TEST(PhysicalRecovery, FittedPayloadCentreStaysWithinTheRadius) {
  const kinematics::RobotModel arm = LoadDhArm("oceanwaters6");
  twin::TwinOptions o = PositionSensor();
  for (const auto& [body, k] : {std::pair{2, 2e4}, {3, 2e4}, {4, 1e4}}) {
    twin::LinkBending b;
    b.link = arm.bodies()[body].name;
    b.stiffness = k;
    o.bending.push_back(b);
  }
  twin::Twin twin(arm, o, 31);
  std::mt19937_64 rng(32);
  const std::vector<Measurement> ms =
      MeasureInSequence(twin, RandomConfigurations(arm, kMeasurements, rng));
  ParametricStepOptions step;
  step.physics.link_bending = step.physics.payload = step.physics.backlash = true;
  step.gravity_base = o.simulation.gravity;
  step.use_priors = true;
  const PhysicalLayout lay{arm.num_joints()};
  auto fit = [&](double radius_m) {
    step.payload_radius_m = radius_m;
    bool ok = false;
    const ParametricEstimate e = IdentifyParametric(arm, NominalEstimate(arm, step), ms, step, &ok);
    EXPECT_TRUE(ok);
    const double mass = e.physics[lay.payload(0)];
    const double moment = e.physics.segment<3>(lay.payload(1)).norm();
    std::printf("radius %g m: payload %.3g kg, |moment| %.3g kg m, fit RMS %.3g m\n", radius_m,
                mass, moment, e.summary.rms_position);
    return std::make_pair(mass, moment);
  };
  constexpr double kRadiusM = 1.0;
  constexpr double kSlackKgM = 1e-4;  // the hinge's tolerance is 1e-5 kg m per unit of cost
  const auto [mass_free, moment_free] = fit(std::numeric_limits<double>::infinity());
  EXPECT_GT(moment_free, 2 * kRadiusM * mass_free) << "unbounded, the centre should stray";
  const auto [mass, moment] = fit(kRadiusM);
  EXPECT_LE(moment, kRadiusM * mass + kSlackKgM);
  EXPECT_GE(mass, 0.0);
}

}  // namespace
}  // namespace twincal::calib
