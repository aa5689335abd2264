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
#include "twincal/calib/calibrator.h"
#include "twincal/calib/corrected_model.h"
#include "twincal/calib/gaussian_process.h"
#include "twincal/calib/residual_model.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::calib {
namespace {

constexpr double kBatchRelativeTolerance = 1e-12;  // batched vs per-point, relative
constexpr double kRefactorTolerance = 1e-10;       // incremental vs batch factor (GP test)
constexpr std::uint64_t kSeed = 11;

// max |a - b| / max(max |b|, 1e-300): the relative difference of two matrices.
double RelativeDifference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), 1e-300);
}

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
  EXPECT_LE(RelativeDifference(batch.mean, mean), kBatchRelativeTolerance);
  EXPECT_LE(RelativeDifference(batch.variance, variance), kBatchRelativeTolerance);
  EXPECT_LE(RelativeDifference(mean_only.mean, mean), kBatchRelativeTolerance);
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

// Relative differences (max-norm over the whole list, so that a residual near zero at one
// pose is measured against the residual's scale) of pose, residual mean and stddev.
void ExpectSamePoses(const std::vector<CorrectedPose>& batch,
                     const std::vector<CorrectedPose>& single, bool with_stddev) {
  ASSERT_EQ(batch.size(), single.size());
  const Eigen::Index m = static_cast<Eigen::Index>(batch.size());
  const Eigen::Index p = single.front().mean.size();
  Eigen::MatrixXd pose_b(16, m), pose_s(16, m), mean_b(p, m), mean_s(p, m), sd_b(p, m),
      sd_s(p, m);
  for (Eigen::Index i = 0; i < m; ++i) {
    pose_b.col(i) = batch[i].X_meas_tool.matrix().reshaped();
    pose_s.col(i) = single[i].X_meas_tool.matrix().reshaped();
    mean_b.col(i) = batch[i].mean;
    mean_s.col(i) = single[i].mean;
    if (with_stddev) {
      sd_b.col(i) = batch[i].stddev;
      sd_s.col(i) = single[i].stddev;
    } else {
      EXPECT_EQ(batch[i].stddev.size(), 0);
    }
  }
  EXPECT_LE(RelativeDifference(pose_b, pose_s), kBatchRelativeTolerance);
  EXPECT_LE(RelativeDifference(mean_b, mean_s), kBatchRelativeTolerance);
  if (with_stddev) EXPECT_LE(RelativeDifference(sd_b, sd_s), kBatchRelativeTolerance);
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
    ExpectSamePoses(calibrator.PredictMany(Q), single, true);
    ExpectSamePoses(calibrator.PredictMany(Q, PredictWhat::kMeanOnly), single, false);

    const std::string path = std::string(TWINCAL_BINARY_DIR) + "/batched_" + ToString(kind) +
                             ".yaml";
    SaveCorrectedModel(calibrator, path);
    const CorrectedModel loaded = CorrectedModel::Load(path);
    std::vector<CorrectedPose> loaded_single;
    for (const Measurement& m : test) loaded_single.push_back(loaded.Predict(m.q));
    ExpectSamePoses(loaded.PredictMany(Q), loaded_single, true);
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

}  // namespace
}  // namespace twincal::calib
