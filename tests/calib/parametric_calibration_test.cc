// SPDX-License-Identifier: MIT
// Parametric calibration: recovery of injected geometric errors (Lin-QP, both forms, and
// Ceres NLLS with an unknown tracker frame, marker, compliance), robustness, bounds and the
// corrected URDF round trip. The bounds file: parameter_bounds_test.cc.
#include "twincal/calib/parametric_calibration.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <set>
#include <sstream>

#include "parametric_test_util.h"
#include "test_support.h"
#include "twincal/calib/bounded_least_squares.h"
#include "twincal/calib/parameter_bounds.h"

namespace twincal::calib {
namespace {

using kinematics::RobotModel;
using testing::InjectErrors;
using testing::LoadDhArm;
using testing::Measure;
using testing::RandomConfigurations;
using testing::SensorSetup;
using twincal::testing::DataPath;
using twincal::testing::PoseNear;

constexpr double kNoiseFreeResidual = 1e-8;   // m, the requirement
constexpr double kParameterTolerance = 1e-7;  // m or rad, recovered identifiable parameters
constexpr double kUrdfRoundTrip = 1e-9;       // m and rad
constexpr double kThetaHalfWidth = 0.05;      // rad: joint offset errors (Table I has none)
constexpr double kErrorFraction = 0.5;        // injected errors: up to half the Table I bound
constexpr int kNumPoses = 60;
constexpr int kNumHoldOut = 50;
constexpr uint64_t kSeed = 20240611;

const char* kArms[] = {"planar2r", "wam7", "oceanwaters6"};

Eigen::VectorXd DhHalfWidths(const RobotModel& model, const std::string& arm) {
  const ParameterBounds b = LoadDhBounds(DataPath("urdf/" + arm + ".bounds.yaml"), model);
  Eigen::VectorXd w = b.upper_delta;
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    if (!std::isfinite(w[i])) w[i] = kThetaHalfWidth;
  }
  return w;
}

// Identifiable DH entries of `model` for the given poses (full-pose, base-frame sensor).
std::vector<int> IdentifiableEntries(const RobotModel& model, ParameterSet set,
                                     const std::vector<Eigen::VectorXd>& qs) {
  Eigen::MatrixXd J(6 * qs.size(), NumGeometricParameters(model, set));
  for (size_t k = 0; k < qs.size(); ++k)
    J.middleRows(6 * k, 6) = GeometricParameterJacobian(model, set, qs[k]);
  return AnalyzeIdentifiability(J, static_cast<int>(qs.size())).identifiable;
}

double MaxHoldOutPositionError(const RobotModel& a, const RobotModel& b,
                               const std::vector<Eigen::VectorXd>& qs) {
  double worst = 0;
  for (const auto& q : qs) {
    worst = std::max(worst, (a.ToolPose(q).translation() - b.ToolPose(q).translation()).norm());
  }
  return worst;
}

TEST(LinearizedCalibration, PseudoInverseRecoversInjectedDhErrors) {
  for (const char* arm : kArms) {
    SCOPED_TRACE(arm);
    std::mt19937_64 rng(kSeed);
    const RobotModel nominal = LoadDhArm(arm);
    const auto qs = RandomConfigurations(nominal, kNumPoses, rng);
    const std::vector<int> identifiable = IdentifiableEntries(nominal, ParameterSet::kDh, qs);
    const Eigen::VectorXd truth_params = InjectErrors(
        nominal.DhParameters(), DhHalfWidths(nominal, arm), identifiable, kErrorFraction, rng);
    RobotModel truth = nominal;
    truth.SetDhParameters(truth_params);
    const auto measurements = Measure(truth, qs, {}, rng);

    const LinearCalibrationResult result = CalibrateLinearized(nominal, measurements);
    std::printf("[%s] Lin-QP pseudo-inverse: %s\n", arm, result.summary.BriefReport().c_str());
    EXPECT_TRUE(result.summary.IsSolutionUsable());
    EXPECT_LE(result.summary.rms_position, kNoiseFreeResidual);
    EXPECT_LE(result.summary.rms_rotation, kNoiseFreeResidual);
    for (const int i : identifiable) {
      EXPECT_NEAR(result.parameters[i], truth_params[i], kParameterTolerance)
          << result.parameter_names[i];
    }
    EXPECT_EQ(result.summary.identifiability.identifiable, identifiable);
    const auto hold_out = RandomConfigurations(nominal, kNumHoldOut, rng);
    EXPECT_LE(MaxHoldOutPositionError(result.model, truth, hold_out), kNoiseFreeResidual);
  }
}

TEST(LinearizedCalibration, ErrorsInEveryDhParameterAreAbsorbedByTheIdentifiableOnes) {
  // 2R: d1 and d2 both translate along the (parallel) z axes; only their sum is observable.
  std::mt19937_64 rng(kSeed + 1);
  const RobotModel nominal = LoadDhArm("planar2r");
  const auto qs = RandomConfigurations(nominal, kNumPoses, rng);
  std::vector<int> all(8);
  for (int i = 0; i < 8; ++i) all[i] = i;
  RobotModel truth = nominal;
  truth.SetDhParameters(InjectErrors(nominal.DhParameters(), DhHalfWidths(nominal, "planar2r"), all,
                                     kErrorFraction, rng));
  const LinearCalibrationResult result = CalibrateLinearized(nominal, Measure(truth, qs, {}, rng));
  ASSERT_EQ(result.summary.identifiability.unidentifiable_names.size(), 1u);
  const std::string& fixed = result.summary.identifiability.unidentifiable_names[0];
  EXPECT_TRUE(fixed == "j1.d" || fixed == "j2.d") << fixed;
  EXPECT_LE(result.summary.rms_position, kNoiseFreeResidual);
  EXPECT_NEAR(result.parameters[0] + result.parameters[4],
              truth.DhParameters()[0] + truth.DhParameters()[4], kParameterTolerance);
  EXPECT_LE(
      MaxHoldOutPositionError(result.model, truth, RandomConfigurations(nominal, kNumHoldOut, rng)),
      kNoiseFreeResidual);
}

TEST(LinearizedCalibration, OriginParametersOfAUrdfArm) {
  std::mt19937_64 rng(kSeed + 2);
  const RobotModel nominal = kinematics::LoadUrdfFile(DataPath("urdf/wam7.urdf"));
  ASSERT_FALSE(nominal.dh());
  const auto qs = RandomConfigurations(nominal, kNumPoses, rng);
  const std::vector<int> identifiable = IdentifiableEntries(nominal, ParameterSet::kOrigin, qs);
  const Eigen::VectorXd half =
      Eigen::VectorXd::Constant(nominal.num_origin_parameters(), 0.01);  // 1 cm, 0.01 rad
  const Eigen::VectorXd truth_params =
      InjectErrors(nominal.OriginParameters(), half, identifiable, 1.0, rng);
  RobotModel truth = nominal;
  truth.SetOriginParameters(truth_params);
  const LinearCalibrationResult result = CalibrateLinearized(nominal, Measure(truth, qs, {}, rng));
  std::printf("[wam7 URDF] Lin-QP origin parameters: %s\n", result.summary.BriefReport().c_str());
  EXPECT_EQ(result.parameter_set, ParameterSet::kOrigin);
  EXPECT_FALSE(result.summary.identifiability.unidentifiable.empty());
  EXPECT_LE(result.summary.rms_position, kNoiseFreeResidual);
  for (const int i : identifiable) {
    EXPECT_NEAR(result.parameters[i], truth_params[i], kParameterTolerance)
        << result.parameter_names[i];
  }
}

TEST(LinearizedCalibration, MaskHoldsParametersAtNominal) {
  std::mt19937_64 rng(kSeed + 3);
  const RobotModel nominal = LoadDhArm("wam7");
  const auto qs = RandomConfigurations(nominal, kNumPoses, rng);
  LinearCalibrationOptions options;
  options.mask.assign(28, true);
  options.mask[2] = options.mask[10] = false;  // j1.alpha, j3.alpha
  RobotModel truth = nominal;
  Eigen::VectorXd p = nominal.DhParameters();
  p[5] += 0.01;  // j2.a
  truth.SetDhParameters(p);
  const LinearCalibrationResult result =
      CalibrateLinearized(nominal, Measure(truth, qs, {}, rng), options);
  EXPECT_EQ(result.parameters[2], nominal.DhParameters()[2]);
  EXPECT_EQ(result.parameters[10], nominal.DhParameters()[10]);
  EXPECT_NEAR(result.parameters[5], p[5], kParameterTolerance);
  EXPECT_LE(result.summary.rms_position, kNoiseFreeResidual);
}

TEST(LinearizedCalibration, BoundedFormRecoversInsideAndRespectsTightBounds) {
  for (const char* arm : {"planar2r", "wam7"}) {
    SCOPED_TRACE(arm);
    std::mt19937_64 rng(kSeed + 4);
    const RobotModel nominal = LoadDhArm(arm);
    const auto qs = RandomConfigurations(nominal, kNumPoses, rng);
    const std::vector<int> identifiable = IdentifiableEntries(nominal, ParameterSet::kDh, qs);
    const Eigen::VectorXd half = DhHalfWidths(nominal, arm);
    const Eigen::VectorXd truth_params =
        InjectErrors(nominal.DhParameters(), half, identifiable, kErrorFraction, rng);
    RobotModel truth = nominal;
    truth.SetDhParameters(truth_params);
    const auto measurements = Measure(truth, qs, {}, rng);

    LinearCalibrationOptions options;
    options.method = LinearCalibrationOptions::Method::kBounded;
    options.bounds = LoadDhBounds(DataPath(std::string("urdf/") + arm + ".bounds.yaml"), nominal);
    const LinearCalibrationResult inside = CalibrateLinearized(nominal, measurements, options);
    std::printf("[%s] Lin-QP bounded (Table I): %s\n", arm, inside.summary.BriefReport().c_str());
    EXPECT_LE(inside.summary.rms_position, kNoiseFreeResidual);

    // Bounds at a quarter of the injected error magnitude: the truth is outside, the estimate
    // must stay inside.
    const Eigen::VectorXd delta = (truth_params - nominal.DhParameters()).cwiseAbs();
    options.bounds = ParameterBounds::Symmetric(0.25 * delta);
    const LinearCalibrationResult tight = CalibrateLinearized(nominal, measurements, options);
    EXPECT_TRUE(tight.summary.IsSolutionUsable());
    int at_bound = 0;
    for (Eigen::Index i = 0; i < delta.size(); ++i) {
      const double d = tight.parameters[i] - nominal.DhParameters()[i];
      EXPECT_GE(d, -0.25 * delta[i] - 1e-15) << tight.parameter_names[i];
      EXPECT_LE(d, 0.25 * delta[i] + 1e-15) << tight.parameter_names[i];
      if (delta[i] > 0 && std::abs(std::abs(d) - 0.25 * delta[i]) < 1e-12) ++at_bound;
    }
    EXPECT_GT(at_bound, 0);
    EXPECT_LT(tight.summary.final_cost, tight.summary.initial_cost);
  }
}

TEST(BoundedLeastSquares, MatchesUnconstrainedInsideAndMeetsKktAtBounds) {
  constexpr int kTrials = 200;
  constexpr double kTol = 1e-9;
  std::mt19937_64 rng(kSeed + 5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int t = 0; t < kTrials; ++t) {
    const int m = 12, n = 6;
    Eigen::MatrixXd A(m, n);
    Eigen::VectorXd b(m);
    for (int i = 0; i < m; ++i) {
      b[i] = u(rng);
      for (int j = 0; j < n; ++j) A(i, j) = u(rng);
    }
    const Eigen::VectorXd x_ls = A.colPivHouseholderQr().solve(b);
    const Eigen::VectorXd wide = Eigen::VectorXd::Constant(n, 1e3);
    EXPECT_LE((SolveBoundedLeastSquares(A, b, -wide, wide).x - x_ls).norm(), kTol);
    Eigen::VectorXd lo(n), hi(n);
    for (int j = 0; j < n; ++j) {
      lo[j] = -0.2 * std::abs(u(rng));
      hi[j] = 0.2 * std::abs(u(rng));
    }
    const BoundedLeastSquaresResult r = SolveBoundedLeastSquares(A, b, lo, hi);
    ASSERT_TRUE(r.converged);
    const Eigen::VectorXd g = A.transpose() * (A * r.x - b);
    for (int j = 0; j < n; ++j) {
      ASSERT_GE(r.x[j], lo[j]);
      ASSERT_LE(r.x[j], hi[j]);
      if (r.x[j] > lo[j] && r.x[j] < hi[j]) {
        EXPECT_NEAR(g[j], 0.0, kTol);
      } else if (r.x[j] == lo[j]) {
        EXPECT_GE(g[j], -kTol);
      } else {
        EXPECT_LE(g[j], kTol);
      }
    }
  }
  EXPECT_THROW(SolveBoundedLeastSquares(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Zero(2),
                                        Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2)),
               std::invalid_argument);
}

// ---- Nonlinear ---------------------------------------------------------------------------

Eigen::Isometry3d TrackerPose() {
  return kinematics::IsometryFromXyzRpy(Eigen::Vector3d(2.1, -0.7, 0.4),
                                        Eigen::Vector3d(0.2, -0.1, 2.5));
}

TEST(NonlinearCalibration, RecoversGeometryTrackerFrameAndMarker) {
  for (const char* arm : {"wam7", "oceanwaters6"}) {
    for (const bool position_only : {false, true}) {
      SCOPED_TRACE(std::string(arm) + (position_only ? " position-only" : " full pose"));
      std::mt19937_64 rng(kSeed + 6);
      const RobotModel nominal = LoadDhArm(arm);
      const auto qs = RandomConfigurations(nominal, 2 * kNumPoses, rng);
      SensorSetup sensor;
      sensor.X_meas_base = TrackerPose();
      sensor.p_tool_marker = Eigen::Vector3d(0.03, -0.02, 0.05);
      sensor.position_only = position_only;
      NonlinearCalibrationOptions options;
      options.estimate_X_meas_base = true;
      // A rough registration of the tracker (5 cm, 0.05 rad off) as the initial guess.
      options.X_meas_base_initial =
          TrackerPose() * kinematics::IsometryFromXyzRpy(Eigen::Vector3d(0.05, -0.03, 0.02),
                                                         Eigen::Vector3d(0.03, 0.05, -0.04));
      options.estimate_p_tool_marker = true;
      // Errors go into the geometric parameters this set-up can identify.
      const IdentifiabilityReport id =
          AnalyzeCalibrationIdentifiability(nominal, Measure(nominal, qs, sensor, rng), options);
      std::vector<int> identifiable;
      for (const int i : id.identifiable) {
        if (i < 4 * nominal.num_joints()) identifiable.push_back(i);
      }
      RobotModel truth = nominal;
      truth.SetDhParameters(InjectErrors(nominal.DhParameters(), DhHalfWidths(nominal, arm),
                                         identifiable, kErrorFraction, rng));
      // Unidentifiable entries are held at their initial values: hold the geometric ones at
      // the nominal (= true) values through the mask, and give the nuisance ones their true
      // values (OceanWATERS: its parallel axes couple the marker and tracker with the d's).
      // Which entry of a coupled group is reported depends on the pivoting at the initial
      // point, so repeat until every reported nuisance entry is at its true value.
      const int P = 4 * nominal.num_joints();
      options.mask.assign(P, false);
      for (const int i : identifiable) options.mask[i] = true;
      Eigen::VectorXd frame_true(6);
      frame_true << sensor.X_meas_base.translation(),
          kinematics::RotationLog(sensor.X_meas_base.linear());
      std::set<int> at_truth;
      for (int round = 0; round < 4; ++round) {
        const IdentifiabilityReport check =
            AnalyzeCalibrationIdentifiability(nominal, Measure(nominal, qs, sensor, rng), options);
        Eigen::VectorXd frame(6);
        frame << options.X_meas_base_initial.translation(),
            kinematics::RotationLog(options.X_meas_base_initial.linear());
        bool changed = false;
        for (const int i : check.unidentifiable) {
          if (i < P || !at_truth.insert(i).second) continue;
          changed = true;
          if (i < P + 6) frame[i - P] = frame_true[i - P];
          if (i >= P + 6 && i < P + 9) {
            options.p_tool_marker_initial[i - P - 6] = sensor.p_tool_marker[i - P - 6];
          }
        }
        options.X_meas_base_initial.translation() = frame.head<3>();
        options.X_meas_base_initial.linear() = kinematics::RotationExp(frame.tail<3>());
        if (!changed) break;
      }
      const auto measurements = Measure(truth, qs, sensor, rng);
      const NonlinearCalibrationResult result = CalibrateNonlinear(nominal, measurements, options);
      std::printf("[%s%s] NLLS with tracker + marker: %s\n", arm, position_only ? ", position" : "",
                  result.summary.BriefReport().c_str());
      EXPECT_EQ(result.summary.termination_type, TerminationType::kConvergence);
      EXPECT_LE(result.summary.rms_position, kNoiseFreeResidual);
      if (!position_only) {
        EXPECT_LE(result.summary.rms_rotation, kNoiseFreeResidual);
      }
      // Prediction of the sensor at hold-out poses.
      for (const auto& q : RandomConfigurations(nominal, kNumHoldOut, rng)) {
        Eigen::Isometry3d X = sensor.X_meas_base * truth.ToolPose(q);
        X.translation() = X * sensor.p_tool_marker;
        const Eigen::Isometry3d X_pred = result.PredictMeasurement(q);
        EXPECT_LE((X_pred.translation() - X.translation()).norm(), kNoiseFreeResidual);
      }
    }
  }
}

TEST(NonlinearCalibration, NoisyMeasurementsGiveAStatedAccuracy) {
  constexpr double kSigmaPosition = 1e-4;     // m (a laser tracker)
  constexpr double kSigmaRotation = 1e-4;     // rad
  constexpr double kHoldOutTolerance = 1e-4;  // m: stated hold-out error for 200 poses
  std::mt19937_64 rng(kSeed + 7);
  const RobotModel nominal = LoadDhArm("wam7");
  const auto qs = RandomConfigurations(nominal, 200, rng);
  RobotModel truth = nominal;
  const std::vector<int> identifiable = IdentifiableEntries(nominal, ParameterSet::kDh, qs);
  truth.SetDhParameters(InjectErrors(nominal.DhParameters(), DhHalfWidths(nominal, "wam7"),
                                     identifiable, kErrorFraction, rng));
  SensorSetup sensor;
  sensor.sigma_position = kSigmaPosition;
  sensor.sigma_rotation = kSigmaRotation;
  const auto measurements = Measure(truth, qs, sensor, rng);
  const NonlinearCalibrationResult result = CalibrateNonlinear(nominal, measurements);
  const double hold_out =
      MaxHoldOutPositionError(result.model, truth, RandomConfigurations(nominal, kNumHoldOut, rng));
  std::printf(
      "[wam7] noise 1e-4 m / 1e-4 rad, 200 poses: fit RMS %.3g m, %.3g rad; hold-out "
      "max position error %.3g m (nominal model: %.3g m)\n",
      result.summary.rms_position, result.summary.rms_rotation, hold_out,
      MaxHoldOutPositionError(nominal, truth, RandomConfigurations(nominal, kNumHoldOut, rng)));
  EXPECT_LE(hold_out, kHoldOutTolerance);
  // The fit's RMS position is about sqrt(3) sigma (3 axes).
  EXPECT_NEAR(result.summary.rms_position, std::sqrt(3.0) * kSigmaPosition, 0.3 * kSigmaPosition);
}

TEST(NonlinearCalibration, HuberLossResistsOutliers) {
  constexpr double kSigma = 1e-5;    // m and rad
  constexpr double kOutlier = 0.05;  // m, 5 gross outliers
  constexpr int kNumOutliers = 5;
  std::mt19937_64 rng(kSeed + 8);
  const RobotModel nominal = LoadDhArm("wam7");
  const auto qs = RandomConfigurations(nominal, 100, rng);
  RobotModel truth = nominal;
  truth.SetDhParameters(InjectErrors(nominal.DhParameters(), DhHalfWidths(nominal, "wam7"),
                                     IdentifiableEntries(nominal, ParameterSet::kDh, qs),
                                     kErrorFraction, rng));
  SensorSetup sensor;
  sensor.sigma_position = sensor.sigma_rotation = kSigma;
  auto measurements = Measure(truth, qs, sensor, rng);
  for (int k = 0; k < kNumOutliers; ++k) {
    measurements[7 * k + 3].X_meas_tool.translation() +=
        Eigen::Vector3d(kOutlier, -kOutlier, kOutlier);
  }
  const auto hold_out = RandomConfigurations(nominal, kNumHoldOut, rng);
  const NonlinearCalibrationResult plain = CalibrateNonlinear(nominal, measurements);
  NonlinearCalibrationOptions options;
  options.huber_delta = 3.0;  // whitened units (sigma)
  const NonlinearCalibrationResult robust = CalibrateNonlinear(nominal, measurements, options);
  const double e_plain = MaxHoldOutPositionError(plain.model, truth, hold_out);
  const double e_robust = MaxHoldOutPositionError(robust.model, truth, hold_out);
  std::printf("[wam7] 5 outliers of 8.7 cm: hold-out max error plain %.3g m, Huber %.3g m\n",
              e_plain, e_robust);
  EXPECT_LT(e_robust, 0.05 * e_plain);
  EXPECT_LT(e_robust, 1e-4);
}

TEST(NonlinearCalibration, RecoversJointCompliance) {
  std::mt19937_64 rng(kSeed + 9);
  const RobotModel nominal = LoadDhArm("wam7");
  const auto qs = RandomConfigurations(nominal, kNumPoses, rng);
  SensorSetup sensor;
  sensor.compliance = Eigen::VectorXd::Zero(7);
  sensor.compliance << 0, 2e-4, 1e-4, 3e-4, 0, 0, 0;  // rad / (N m)
  sensor.torque_model = &nominal;
  RobotModel truth = nominal;
  Eigen::VectorXd p = nominal.DhParameters();
  p[5] += 0.004;
  p[14] -= 0.02;
  truth.SetDhParameters(p);
  NonlinearCalibrationOptions options;
  options.estimate_compliance = true;
  const NonlinearCalibrationResult result =
      CalibrateNonlinear(nominal, Measure(truth, qs, sensor, rng), options);
  std::printf("[wam7] compliance: %s\n  c = %s\n", result.summary.BriefReport().c_str(),
              [&] {
                std::ostringstream os;
                os << result.compliance.transpose();
                return os.str();
              }()
                  .c_str());
  EXPECT_LE(result.summary.rms_position, kNoiseFreeResidual);
  for (int i = 1; i < 4; ++i) EXPECT_NEAR(result.compliance[i], sensor.compliance[i], 1e-9);
  // Joint 1 turns about the vertical: gravity exerts no torque on it.
  const auto& names = result.summary.identifiability.unidentifiable_names;
  EXPECT_NE(std::find(names.begin(), names.end(), "compliance.j1"), names.end());
}

TEST(NonlinearCalibration, BoundsAreRespected) {
  std::mt19937_64 rng(kSeed + 10);
  const RobotModel nominal = LoadDhArm("planar2r");
  const auto qs = RandomConfigurations(nominal, kNumPoses, rng);
  RobotModel truth = nominal;
  Eigen::VectorXd p = nominal.DhParameters();
  p[1] += 0.1;  // j1.a
  truth.SetDhParameters(p);
  NonlinearCalibrationOptions options;
  options.bounds = ParameterBounds::Unbounded(8);
  options.bounds.lower_delta[1] = -0.05;
  options.bounds.upper_delta[1] = 0.05;
  const NonlinearCalibrationResult result =
      CalibrateNonlinear(nominal, Measure(truth, qs, {}, rng), options);
  EXPECT_LE(result.parameters[1], nominal.DhParameters()[1] + 0.05 + 1e-12);
  EXPECT_NEAR(result.parameters[1], nominal.DhParameters()[1] + 0.05, 1e-6);
}

TEST(NonlinearCalibration, SparseSolverGivesTheSameAnswer) {
  std::mt19937_64 rng(kSeed + 11);
  const RobotModel nominal = LoadDhArm("oceanwaters6");
  const auto qs = RandomConfigurations(nominal, kNumPoses, rng);
  RobotModel truth = nominal;
  truth.SetDhParameters(InjectErrors(nominal.DhParameters(), DhHalfWidths(nominal, "oceanwaters6"),
                                     IdentifiableEntries(nominal, ParameterSet::kDh, qs),
                                     kErrorFraction, rng));
  const auto measurements = Measure(truth, qs, {}, rng);
  NonlinearCalibrationOptions options;
  options.linear_solver = NonlinearCalibrationOptions::LinearSolver::kSparseNormalCholesky;
  const NonlinearCalibrationResult sparse = CalibrateNonlinear(nominal, measurements, options);
  EXPECT_NE(sparse.summary.message.find("SPARSE_NORMAL_CHOLESKY"), std::string::npos)
      << sparse.summary.message;
  EXPECT_LE(sparse.summary.rms_position, kNoiseFreeResidual);
}

TEST(NonlinearCalibration, RejectsBadInput) {
  const RobotModel nominal = LoadDhArm("planar2r");
  Measurement m;
  m.q = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(CalibrateNonlinear(nominal, {m}), std::invalid_argument);
  EXPECT_THROW(CalibrateLinearized(nominal, {}), std::invalid_argument);
  m.q = Eigen::VectorXd::Zero(2);
  NonlinearCalibrationOptions options;
  options.huber_delta = -1;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("huber_delta"), std::string::npos);
  EXPECT_THROW(CalibrateNonlinear(nominal, {m}, options), std::invalid_argument);
  options = {};
  options.payload_radius_m = -0.5;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("payload_radius_m must be > 0"), std::string::npos) << error;
  LinearCalibrationOptions lin;
  lin.mask.assign(3, true);
  EXPECT_THROW(CalibrateLinearized(nominal, {m}, lin), std::invalid_argument);
}

// ---- Corrected URDF ----------------------------------------------------------------------

TEST(CorrectedUrdf, RoundTripReproducesTheCalibratedFk) {
  for (const char* arm : kArms) {
    SCOPED_TRACE(arm);
    std::mt19937_64 rng(kSeed + 12);
    const RobotModel nominal = LoadDhArm(arm);
    const auto qs = RandomConfigurations(nominal, kNumPoses, rng);
    std::vector<int> all(4 * nominal.num_joints());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    RobotModel truth = nominal;
    truth.SetDhParameters(
        InjectErrors(nominal.DhParameters(), DhHalfWidths(nominal, arm), all, kErrorFraction, rng));
    const NonlinearCalibrationResult result =
        CalibrateNonlinear(nominal, Measure(truth, qs, {}, rng));
    const RobotModel reloaded =
        kinematics::LoadUrdfString(ExportCalibratedUrdf(result.model), {}, "calibrated.urdf");
    ASSERT_EQ(reloaded.num_joints(), result.model.num_joints());
    double worst = 0;
    for (const auto& q : RandomConfigurations(nominal, 200, rng)) {
      ASSERT_TRUE(
          PoseNear(reloaded.ToolPose(q), result.model.ToolPose(q), kUrdfRoundTrip, kUrdfRoundTrip));
      worst = std::max(
          worst, kinematics::PoseError(reloaded.ToolPose(q), result.model.ToolPose(q)).norm());
    }
    std::printf("[%s] corrected URDF round trip: max pose error %.3g\n", arm, worst);
  }
}

}  // namespace
}  // namespace twincal::calib
