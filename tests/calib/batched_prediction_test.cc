// SPDX-License-Identifier: MIT
// Batched prediction (one call for many points, alpha cached per factorisation) against the
// one-point-at-a-time path, and the offline fit that builds only what the model needs.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <stdexcept>
#include <string>

#include "test_data.h"
#include "test_support.h"
#include "twincal/calib/active_session.h"
#include "twincal/calib/calibrator.h"
#include "twincal/calib/corrected_model.h"
#include "twincal/calib/gaussian_process.h"
#include "twincal/calib/residual_model.h"
#include "twincal/calib/strategy.h"
#include "twincal/kinematics/robot_io.h"
#include "twincal/kinematics/yaml_reader.h"

namespace twincal::calib {
namespace {

constexpr double kBatchRelativeTolerance = 1e-12;  // batched vs per-point, relative
constexpr double kRefactorTolerance = 1e-10;       // incremental vs batch factor (GP test)
// A loaded model file against the calibrator that wrote it: the base poses are recomputed
// from the exported URDF (17 digits), so the residual targets move by rounding (as
// CalibratorTest.SavedModelPredictsAsTheCalibrator allows for the exact GP).
constexpr double kSaveLoadRelativeTolerance = 1e-9;
constexpr std::uint64_t kSeed = 11;

GaussianProcess FittedGp(int d, int n, int p, std::mt19937_64& rng) {
  Kernel k = Kernel::Matern52(d, /*ard=*/true);
  k.SetNoiseStd(0.05);
  GaussianProcess gp(k, p);
  const Eigen::MatrixXd X = testing::UniformInputs(d, n, rng);
  EXPECT_TRUE(gp.Fit(X, testing::SmoothTargets(X, p, 1e-4, rng) * 1e3).ok);
  return gp;
}

TEST(BatchedPredictionTest, GpBatchEqualsOnePointAtATime) {
  std::mt19937_64 rng(kSeed);
  const GaussianProcess gp = FittedGp(5, 120, 3, rng);
  // More test points than one prediction block (2048), so that two blocks are compared.
  const Eigen::MatrixXd Xs = testing::UniformInputs(5, 2100, rng);
  const GpPrediction batch = gp.Predict(Xs);
  const GpPrediction mean_only = gp.Predict(Xs, PredictWhat::kMeanOnly);
  Eigen::MatrixXd mean(Xs.cols(), 3);
  Eigen::VectorXd variance(Xs.cols());
  for (Eigen::Index j = 0; j < Xs.cols(); ++j) {
    const GpPrediction one = gp.Predict(Xs.col(j));
    mean.row(j) = one.mean.row(0);
    variance(j) = one.variance(0);
  }
  EXPECT_LE(testing::RelativeDifference(batch.mean, mean), kBatchRelativeTolerance);
  EXPECT_LE(testing::RelativeDifference(batch.variance, variance), kBatchRelativeTolerance);
  EXPECT_LE(testing::RelativeDifference(mean_only.mean, mean), kBatchRelativeTolerance);
  EXPECT_EQ(mean_only.variance.size(), 0);
}

TEST(BatchedPredictionTest, CachedAlphaFollowsEveryChange) {
  std::mt19937_64 rng(kSeed + 1);
  GaussianProcess gp = FittedGp(3, 40, 2, rng);
  const Eigen::MatrixXd Xs = testing::UniformInputs(3, 50, rng);
  const GpPrediction before = gp.Predict(Xs);  // fills the cache
  // Add: the cached alpha must be dropped; compare with a GP fitted on the same data.
  const Eigen::MatrixXd x = testing::UniformInputs(3, 1, rng);
  const Eigen::MatrixXd y = testing::SmoothTargets(x, 2, 0.0, rng) * 1e3;
  ASSERT_TRUE(gp.Add(x.col(0), y.row(0).transpose()).ok);
  GaussianProcess fresh(gp.kernel(), 2);
  ASSERT_TRUE(fresh.Fit(gp.inputs(), gp.targets()).ok);
  EXPECT_TRUE(twincal::testing::MatrixNear(gp.Predict(Xs).mean, fresh.Predict(Xs).mean, kRefactorTolerance));
  EXPECT_GT((gp.Predict(Xs).mean - before.mean).cwiseAbs().maxCoeff(), kRefactorTolerance);
  // SetKernel: alpha of the new hyperparameters.
  Kernel k = gp.kernel();
  k.SetLengthscale(0.7);
  ASSERT_TRUE(gp.SetKernel(k).ok);
  ASSERT_TRUE(fresh.SetKernel(k).ok);
  EXPECT_TRUE(twincal::testing::MatrixNear(gp.Alpha(), fresh.Alpha(), kRefactorTolerance));
  // Fit: replaced data.
  const Eigen::MatrixXd X2 = testing::UniformInputs(3, 30, rng);
  const Eigen::MatrixXd Y2 = testing::SmoothTargets(X2, 2, 0.0, rng);
  ASSERT_TRUE(gp.Fit(X2, Y2).ok);
  const Eigen::MatrixXd A = gp.kernel().Gram(X2) +
                            gp.jitter() * Eigen::MatrixXd::Identity(30, 30);
  EXPECT_TRUE(twincal::testing::MatrixNear(gp.Alpha(), A.ldlt().solve(Y2), kRefactorTolerance));
}

TEST(BatchedPredictionTest, FitWithKernelEqualsFitThenSetKernel) {
  std::mt19937_64 rng(kSeed + 2);
  const Eigen::MatrixXd X = testing::UniformInputs(4, 60, rng);
  const Eigen::MatrixXd Y = testing::SmoothTargets(X, 1, 1e-4, rng);
  Kernel k = Kernel::SquaredExponential(4);
  Kernel k2 = k;
  k2.SetLengthscale(0.8);
  k2.SetNoiseStd(0.02);
  GaussianProcess two_steps(k), one_step(k);
  two_steps.Fit(X, Y);
  two_steps.SetKernel(k2);
  one_step.Fit(X, Y, k2);
  EXPECT_EQ(Eigen::MatrixXd(one_step.cholesky()), Eigen::MatrixXd(two_steps.cholesky()));
  EXPECT_EQ(Eigen::MatrixXd(one_step.beta()), Eigen::MatrixXd(two_steps.beta()));
  EXPECT_THROW(one_step.Fit(X, Y, Kernel::Matern52(4)), std::invalid_argument);
}

// Measurements of the planar 2R arm with perturbed DH parameters, with sensor noise (50 um per
// axis, 0.1 mrad about a random axis). Noise-free data would leave the GP's alpha dominated by
// cancellation (noise at its lower bound), where any two summation orders differ by
// eps * cond(A), far above the tolerance, whatever the batching.
std::vector<Measurement> PlanarLog(const kinematics::RobotModel& nominal, int rows,
                                   std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  Eigen::VectorXd p = nominal.DhParameters();
  for (Eigen::Index i = 0; i < p.size(); ++i) p[i] += 0.05 * u(rng);
  kinematics::RobotModel truth = nominal;
  truth.SetDhParameters(p);
  std::vector<Measurement> out;
  for (int r = 0; r < rows; ++r) {
    Measurement m;
    m.q = Eigen::VectorXd(nominal.num_joints());
    for (int i = 0; i < m.q.size(); ++i) m.q[i] = 2.5 * u(rng);
    m.X_meas_tool = truth.ToolPose(m.q);
    m.X_meas_tool.translation() += 5e-5 * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    const Eigen::Vector3d axis = Eigen::Vector3d(noise(rng), noise(rng), noise(rng)).normalized();
    m.X_meas_tool.linear() = Eigen::AngleAxisd(1e-4, axis) * m.X_meas_tool.linear();
    out.push_back(m);
  }
  return out;
}

Eigen::MatrixXd Configurations(const std::vector<Measurement>& ms) {
  Eigen::MatrixXd Q(ms.front().q.size(), static_cast<Eigen::Index>(ms.size()));
  for (size_t i = 0; i < ms.size(); ++i) Q.col(static_cast<Eigen::Index>(i)) = ms[i].q;
  return Q;
}

// The residual's prior standard deviation per output (output units): the posterior this far
// (rad) from every measurement, where the stationary kernel's cross-covariances vanish
// (exp(-0.5 (1e4 / 100)^2) at the largest lengthscale the fit allows).
constexpr double kFarFromData = 1e4;
template <typename Model>
Eigen::VectorXd PriorStddev(const Model& model, Eigen::Index num_joints) {
  return model.Predict(Eigen::VectorXd::Constant(num_joints, kFarFromData)).stddev;
}

// Relative differences (max-norm over the whole list, so that a residual near zero at one
// pose is measured against the residual's scale) of pose and residual mean, and of the
// variance relative to the prior variance prior_sd^2 (per output): the variance is
// k(x, x) - v^T v, whose rounding scales with k(x, x), so near the data two equally rounded
// computations can differ by eps k(x, x) / sigma^2 relative (4.7e-11 in stddev on the 2R log
// here, with the dtrsm kernels OpenBLAS picks on an AMD Zen core).
void ExpectSamePoses(const std::vector<CorrectedPose>& batch,
                     const std::vector<CorrectedPose>& single, const Eigen::VectorXd& prior_sd,
                     double tolerance = kBatchRelativeTolerance) {
  ASSERT_EQ(batch.size(), single.size());
  const bool with_stddev = prior_sd.size() > 0;
  const Eigen::Index m = static_cast<Eigen::Index>(batch.size());
  const Eigen::Index p = single.front().mean.size();
  Eigen::MatrixXd pose_b(16, m), pose_s(16, m), mean_b(p, m), mean_s(p, m);
  double variance_error = 0.0;  // max over poses and outputs, relative to the prior variance
  for (Eigen::Index i = 0; i < m; ++i) {
    pose_b.col(i) = batch[i].X_meas_tool.matrix().reshaped();
    pose_s.col(i) = single[i].X_meas_tool.matrix().reshaped();
    mean_b.col(i) = batch[i].mean;
    mean_s.col(i) = single[i].mean;
    if (with_stddev) {
      ASSERT_EQ(batch[i].stddev.size(), p);
      ASSERT_EQ(single[i].stddev.size(), p);
      for (Eigen::Index o = 0; o < p; ++o) {
        const double d = std::abs(batch[i].stddev(o) * batch[i].stddev(o) -
                                  single[i].stddev(o) * single[i].stddev(o));
        // No prior variance (a model without a GP): the variances must agree exactly.
        const double prior = prior_sd(o) * prior_sd(o);
        variance_error = std::max(variance_error, prior > 0.0 ? d / prior : (d > 0.0 ? 1.0 : 0.0));
      }
    } else {
      EXPECT_EQ(batch[i].stddev.size(), 0);
    }
  }
  EXPECT_LE(testing::RelativeDifference(pose_b, pose_s), tolerance);
  EXPECT_LE(testing::RelativeDifference(mean_b, mean_s), tolerance);
  if (with_stddev) {
    EXPECT_LE(variance_error, tolerance);
  }
}

TEST(BatchedPredictionTest, CalibratorAndSavedModelBatchEqualsOnePoseAtATime) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(twincal::testing::DataPath("urdf/planar2r.dh.yaml"));
  const std::vector<Measurement> log = PlanarLog(nominal, 60, kSeed);
  const std::vector<Measurement> test = PlanarLog(nominal, 200, kSeed + 1);
  const Eigen::MatrixXd Q = Configurations(test);
  for (ModelKind kind : {ModelKind::kNonparametric, ModelKind::kHybrid, ModelKind::kParametric}) {
    SCOPED_TRACE(ToString(kind));
    CalibratorOptions o;
    o.model = kind;
    Calibrator calibrator(nominal, o);
    calibrator.FitOffline(log);
    std::vector<CorrectedPose> single;
    for (const Measurement& m : test) single.push_back(calibrator.Predict(m.q));
    ExpectSamePoses(calibrator.PredictMany(Q), single, PriorStddev(calibrator, Q.rows()));
    ExpectSamePoses(calibrator.PredictMany(Q, PredictWhat::kMeanOnly), single, {});

    const std::string path = std::string(TWINCAL_BINARY_DIR) + "/batched_" + ToString(kind) +
                             ".yaml";
    SaveCorrectedModel(calibrator, path);
    const CorrectedModel loaded = CorrectedModel::Load(path);
    std::vector<CorrectedPose> loaded_single;
    for (const Measurement& m : test) loaded_single.push_back(loaded.Predict(m.q));
    ExpectSamePoses(loaded.PredictMany(Q), loaded_single, PriorStddev(loaded, Q.rows()));
  }
}

TEST(OfflineFitTest, ParametricBuildsNoGpAndGpModelsAreCapped) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(twincal::testing::DataPath("urdf/planar2r.dh.yaml"));
  const std::vector<Measurement> log = PlanarLog(nominal, 40, kSeed + 2);
  CalibratorOptions o;
  o.model = ModelKind::kParametric;
  o.max_gp_rows = 10;  // the parametric model has no cap
  Calibrator parametric(nominal, o);
  parametric.FitOffline(log);
  EXPECT_EQ(parametric.residual()->gp(), nullptr);
  EXPECT_EQ(parametric.residual()->size(), 40);
  o.model = ModelKind::kHybrid;
  Calibrator hybrid(nominal, o);
  try {
    hybrid.FitOffline(log);
    ADD_FAILURE() << "expected the max_gp_rows cap to reject 40 rows";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_gp_rows = 10"), std::string::npos) << e.what();
  }
}

TEST(OfflineFitTest, SubsetHyperparameterFitLeavesTheFinalizedState) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(twincal::testing::DataPath("urdf/planar2r.dh.yaml"));
  const std::vector<Measurement> log = PlanarLog(nominal, 80, kSeed + 3);
  for (int fit_max_rows : {0, 30}) {
    SCOPED_TRACE(fit_max_rows);
    ResidualModelOptions o;
    o.fit_max_rows = fit_max_rows;
    ResidualModel model(nominal, o);
    model.SetMeasurements(log, /*fit_gp=*/false);
    EXPECT_EQ(model.gp(), nullptr);
    const std::vector<HyperparameterFitResult> fits = model.RefitHyperparameters().fits;
    ASSERT_EQ(fits.size(), model.kernels().size());
    for (const HyperparameterFitResult& f : fits) EXPECT_TRUE(f.ok) << f.message;
    const Eigen::MatrixXd Q = Configurations(log);
    const MultiOutputPrediction refit = model.gp()->Predict(Q);
    model.Finalize();
    const MultiOutputPrediction finalized = model.gp()->Predict(Q);
    EXPECT_EQ(refit.mean, finalized.mean);
    EXPECT_EQ(model.gp()->size(), 80);
  }
}

// The inducing-point GP through the whole offline path: FitOffline builds it (no exact GP),
// the model file names it, and loading the file reproduces the calibrator's predictions
// (mean, stddev and pose) to rounding (kSaveLoadRelativeTolerance), with strided and with
// pivoted-Cholesky rows (which loading picks again from the saved rows and kernels); with
// every row inducing it is the exact model.
TEST(OfflineFitTest, InducingModelFileRoundTrip) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(twincal::testing::DataPath("urdf/planar2r.dh.yaml"));
  const std::vector<Measurement> log = PlanarLog(nominal, 90, kSeed + 4);
  const Eigen::MatrixXd Q = Configurations(PlanarLog(nominal, 50, kSeed + 5));
  for (InducingSelection sel : {InducingSelection::kStrided, InducingSelection::kPivotedCholesky}) {
    for (ModelKind kind : {ModelKind::kNonparametric, ModelKind::kHybrid}) {
      SCOPED_TRACE(std::string(ToString(kind)) + ", " + ToString(sel));
      CalibratorOptions o;
      o.model = kind;
      o.residual.approximation = GpApproximation::kInducing;
      o.residual.inducing_points = 30;
      o.residual.inducing_selection = sel;
      Calibrator calibrator(nominal, o);
      calibrator.FitOffline(log);
      ASSERT_EQ(calibrator.residual()->gp(), nullptr);
      ASSERT_NE(calibrator.residual()->inducing_gp(), nullptr);
      EXPECT_EQ(calibrator.residual()->inducing_gp()->group(0).num_inducing(), 30);
      const std::string path = std::string(TWINCAL_BINARY_DIR) + "/inducing_" + ToString(kind) +
                               "_" + ToString(sel) + ".yaml";
      SaveCorrectedModel(calibrator, path);
      const CorrectedModel loaded = CorrectedModel::Load(path);
      ExpectSamePoses(loaded.PredictMany(Q), calibrator.PredictMany(Q),
                      PriorStddev(calibrator, Q.rows()), kSaveLoadRelativeTolerance);
      EXPECT_NE(kinematics::YamlReader::ReadFile(path).find(
                    sel == InducingSelection::kStrided
                        ? "gp: {approximation: inducing, inducing_points: 30}"
                        : "gp: {approximation: inducing, inducing_points: 30, "
                          "inducing_selection: pivoted-cholesky}"),
                std::string::npos);
      // Batched and one at a time agree as for the exact GP.
      std::vector<CorrectedPose> single;
      for (Eigen::Index j = 0; j < Q.cols(); ++j) single.push_back(calibrator.Predict(Q.col(j)));
      ExpectSamePoses(calibrator.PredictMany(Q), single, PriorStddev(calibrator, Q.rows()));
    }
  }
}

TEST(OfflineFitTest, InducingOnEveryRowIsTheExactModel) {
  // m = N: the same hyperparameter fit (on all rows), then the inducing GP on K_mm = K_nn.
  // The planar residual is smooth (long lengthscales), so K_mm is ill-conditioned and the
  // two solves round differently: agreement to 1e-6 of the residual's scale (0.05 um of
  // about 50 mm) and of its stddev.
  constexpr double kEveryRowTolerance = 1e-6;
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(twincal::testing::DataPath("urdf/planar2r.dh.yaml"));
  const std::vector<Measurement> log = PlanarLog(nominal, 40, kSeed + 6);
  const Eigen::MatrixXd Q = Configurations(PlanarLog(nominal, 30, kSeed + 7));
  CalibratorOptions o;
  o.model = ModelKind::kNonparametric;
  Calibrator exact(nominal, o);
  exact.FitOffline(log);
  o.residual.approximation = GpApproximation::kInducing;
  o.residual.inducing_points = 1000;  // more than the rows: every row
  Calibrator inducing(nominal, o);
  inducing.FitOffline(log);
  ASSERT_EQ(inducing.residual()->inducing_gp()->group(0).num_inducing(), 40);
  for (size_t g = 0; g < exact.residual()->kernels().size(); ++g) {
    EXPECT_EQ(inducing.residual()->kernels()[g].log_params(),
              exact.residual()->kernels()[g].log_params());
  }
  const std::vector<CorrectedPose> e = exact.PredictMany(Q), s = inducing.PredictMany(Q);
  double mean_scale = 0, sd_scale = 0, mean_gap = 0, sd_gap = 0;
  for (size_t j = 0; j < e.size(); ++j) {
    mean_scale = std::max(mean_scale, e[j].mean.cwiseAbs().maxCoeff());
    sd_scale = std::max(sd_scale, e[j].stddev.cwiseAbs().maxCoeff());
    mean_gap = std::max(mean_gap, (s[j].mean - e[j].mean).cwiseAbs().maxCoeff());
    sd_gap = std::max(sd_gap, (s[j].stddev - e[j].stddev).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(mean_gap, kEveryRowTolerance * mean_scale);
  EXPECT_LE(sd_gap, kEveryRowTolerance * sd_scale);
}

TEST(OfflineFitTest, InducingIsRefusedOnlineAndItsSizesAreChecked) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(twincal::testing::DataPath("urdf/planar2r.dh.yaml"));
  CalibratorOptions o;
  o.residual.approximation = GpApproximation::kInducing;
  Calibrator calibrator(nominal, o);
  StrategyOptions so;
  const auto strategy = MakeStrategy(so);
  const std::string active = twincal::testing::ThrownMessage([&] {
    ActiveSession session(
        calibrator, *strategy, [](const Eigen::VectorXd&) { return true; }, TestSet{});
  });
  EXPECT_NE(active.find("residual.approximation inducing is for offline fits"), std::string::npos)
      << active;
  ResidualModel model(nominal, o.residual);
  EXPECT_THROW(model.Add(PlanarLog(nominal, 1, kSeed).front()), std::logic_error);
  // The exact-GP cap names the way out.
  CalibratorOptions capped;
  capped.max_gp_rows = 10;
  Calibrator exact(nominal, capped);
  const std::string cap = twincal::testing::ThrownMessage(
      [&] { exact.FitOffline(PlanarLog(nominal, 20, kSeed)); });
  EXPECT_NE(cap.find("set residual.approximation to inducing"), std::string::npos) << cap;
  capped.residual.approximation = GpApproximation::kInducing;
  capped.residual.inducing_points = 8;
  capped.residual.fit_max_rows = 10;
  Calibrator inducing(nominal, capped);  // 20 rows over the cap: fine with inducing points
  inducing.FitOffline(PlanarLog(nominal, 20, kSeed));
  EXPECT_EQ(inducing.residual()->inducing_gp()->size(), 20);
}

}  // namespace
}  // namespace twincal::calib
