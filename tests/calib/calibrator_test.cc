// SPDX-License-Identifier: MIT
// The calibration loop on a kinematic stand-in for the arm (a perturbed DH model measured
// exactly): strategy comparisons, validity and safety of selections, batch = sequential.
#include "twincal/calib/calibrator.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "test_support.h"
#include "twincal/calib/candidate_refinement.h"
#include "twincal/calib/corrected_model.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::calib {
namespace {

constexpr uint64_t kSeed = 5;
constexpr int kNumPairedSeeds = 5;

// An arm whose true kinematics are a perturbed DH table, measured without noise.
class PerturbedArm : public MeasurementSource {
 public:
  PerturbedArm(kinematics::RobotModel truth, std::function<bool(const Eigen::VectorXd&)> safe = {})
      : truth_(std::move(truth)), safe_(std::move(safe)) {}
  Measurement Measure(const Eigen::VectorXd& q) override {
    if (safe_ && !safe_(q)) throw std::logic_error("measured an unsafe pose");
    Measurement m;
    m.q = q;
    m.X_meas_tool = truth_.ToolPose(q);
    return m;
  }
  bool IsSafe(const Eigen::VectorXd& q, std::string* why) const override {
    const bool ok = !safe_ || safe_(q);
    if (!ok && why) *why = "keep-out";
    return ok;
  }
  const kinematics::RobotModel& truth() const { return truth_; }

 private:
  kinematics::RobotModel truth_;
  std::function<bool(const Eigen::VectorXd&)> safe_;
};

// The 2R arm of the paper with its DH parameters drawn within +-(0.1 m, 0.2 m, 0.1 rad).
kinematics::RobotModel PerturbedPlanar(const kinematics::RobotModel& nominal, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd p = nominal.DhParameters();
  for (int i = 0; i < nominal.num_joints(); ++i) {
    p[4 * i + 0] += 0.1 * u(rng);
    p[4 * i + 1] += 0.2 * u(rng);
    p[4 * i + 2] += 0.1 * u(rng);
  }
  kinematics::RobotModel truth = nominal;
  truth.SetDhParameters(p);
  return truth;
}

TestSet MakeTestSet(const kinematics::RobotModel& truth, int size, uint64_t seed) {
  TestSet t;
  std::mt19937_64 rng(seed);
  for (int k = 0; k < size; ++k) {
    Eigen::VectorXd q(truth.num_joints());
    for (int i = 0; i < q.size(); ++i) {
      q[i] = std::uniform_real_distribution<double>(truth.joints()[i].lower,
                                                    truth.joints()[i].upper)(rng);
    }
    t.q.push_back(q);
    t.X_meas_tool_true.push_back(truth.ToolPose(q));
  }
  return t;
}

CalibratorOptions SmallOptions(int budget, uint64_t seed) {
  CalibratorOptions o;
  o.budget = budget;
  o.pool.size = 1500;
  o.pool.seed = seed;
  o.residual.fit.seed = seed;
  o.refit_every = 5;
  return o;
}

RunResult RunStrategy(const std::string& name, uint64_t seed, int budget, int batch = 1,
                      ModelKind model = ModelKind::kNonparametric,
                      PoolStorage storage = PoolStorage::kFloat64) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  PerturbedArm arm(PerturbedPlanar(nominal, seed));
  CalibratorOptions o = SmallOptions(budget, seed);
  o.batch_size = batch;
  o.model = model;
  o.pool_storage = storage;
  Calibrator calibrator(nominal, o);
  StrategyOptions so;
  so.name = name;
  so.seed = seed;
  auto strategy = MakeStrategy(so);
  return calibrator.Run(arm, *strategy, MakeTestSet(arm.truth(), 200, seed + 100));
}

TEST(CalibratorTest, GpUcbBeatsRandomOnThePlanarArm) {
  constexpr int kBudget = 30;
  int wins = 0;
  double sum_ucb = 0, sum_random = 0;
  for (int s = 0; s < kNumPairedSeeds; ++s) {
    const double ucb = RunStrategy("gp-ucb", kSeed + s, kBudget).curve.back().position_rms;
    const double rnd = RunStrategy("random", kSeed + s, kBudget).curve.back().position_rms;
    wins += ucb < rnd;
    sum_ucb += ucb;
    sum_random += rnd;
    std::cout << "seed " << kSeed + s << ": gp-ucb " << ucb << " m, random " << rnd << " m\n";
  }
  EXPECT_GE(wins, 4) << "GP-UCB won " << wins << " of " << kNumPairedSeeds << " paired seeds";
  EXPECT_LT(sum_ucb, 0.7 * sum_random);  // measured: 0.52
}

TEST(CalibratorTest, HybridRecoversDhErrorsAndBeatsTheGpAlone) {
  constexpr int kBudget = 30;
  // m; measured 7e-7 and 1e-6 (hybrid), 7e-5 and 1.5e-4 (parametric alone: the parameters
  // that the rank-revealing QR finds unidentifiable stay at their nominal values).
  constexpr double kHybridPositionRms = 1e-5;
  constexpr double kParametricPositionRms = 1e-3;
  for (int s = 0; s < 2; ++s) {
    const RunResult gp = RunStrategy("gp-ucb", kSeed + s, kBudget);
    const RunResult hybrid = RunStrategy("gp-ucb", kSeed + s, kBudget, 1, ModelKind::kHybrid);
    const RunResult parametric =
        RunStrategy("gp-ucb", kSeed + s, kBudget, 1, ModelKind::kParametric);
    std::cout << "seed " << kSeed + s << ": gp " << gp.curve.back().position_rms << " m, hybrid "
              << hybrid.curve.back().position_rms << " m, parametric "
              << parametric.curve.back().position_rms << " m\n";
    EXPECT_LT(hybrid.curve.back().position_rms, kHybridPositionRms);
    EXPECT_LT(parametric.curve.back().position_rms, kParametricPositionRms);
    EXPECT_LT(hybrid.curve.back().position_rms, gp.curve.back().position_rms);
  }
}

TEST(CalibratorTest, LinearizedParametricStepRecoversDhErrors) {
  constexpr double kLinearizedPositionRms = 1e-3;  // m; measured 8.1e-5 and 1.4e-4
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  for (int s = 0; s < 2; ++s) {
    PerturbedArm arm(PerturbedPlanar(nominal, kSeed + s));
    CalibratorOptions o = SmallOptions(30, kSeed + s);
    o.model = ModelKind::kParametric;
    o.parametric.method = ParametricStepOptions::Method::kLinearized;
    Calibrator calibrator(nominal, o);
    StrategyOptions so;
    so.name = "random";
    so.seed = kSeed + s;
    auto strategy = MakeStrategy(so);
    const RunResult r = calibrator.Run(arm, *strategy, MakeTestSet(arm.truth(), 100, 9));
    std::cout << "linearized, seed " << kSeed + s << ": " << r.curve.back().position_rms << " m\n";
    EXPECT_LT(r.curve.back().position_rms, kLinearizedPositionRms);
  }
}

TEST(CalibratorTest, ErrorFallsFromTheNominal) {
  const RunResult r = RunStrategy("gp-ucb", kSeed, 30);
  ASSERT_EQ(r.curve.size(), 30u);
  EXPECT_LT(r.curve.back().position_rms, 0.05 * r.initial.position_rms);
  EXPECT_EQ(r.stop_reason, "budget reached");
}

TEST(CalibratorTest, EveryStrategyMakesValidDistinctSelections) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  for (const std::string& name : StrategyNames()) {
    const RunResult r = RunStrategy(name, kSeed, 15, name == "batch-ucb" ? 3 : 1);
    ASSERT_EQ(r.measurements.size(), 15u) << name;
    for (size_t i = 0; i < r.measurements.size(); ++i) {
      EXPECT_EQ(nominal.CheckLimits(r.measurements[i].q), "") << name;
      for (size_t j = 0; j < i; ++j) {
        EXPECT_FALSE(r.measurements[i].q.isApprox(r.measurements[j].q, 0.0)) << name;
      }
    }
    EXPECT_LT(r.curve.back().position_rms, r.initial.position_rms) << name;
  }
}

TEST(CalibratorTest, BatchOfOneEqualsSequentialGpUcb) {
  const RunResult sequential = RunStrategy("gp-ucb", kSeed, 12);
  const RunResult batch = RunStrategy("batch-ucb", kSeed, 12, 1);
  ASSERT_EQ(sequential.measurements.size(), batch.measurements.size());
  for (size_t i = 0; i < batch.measurements.size(); ++i) {
    EXPECT_TRUE(batch.measurements[i].q.isApprox(sequential.measurements[i].q, 0.0)) << i;
  }
  EXPECT_EQ(batch.curve.back().position_rms, sequential.curve.back().position_rms);
}

TEST(CalibratorTest, UnsafeCandidatesAreNeverSelected) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  auto safe = [](const Eigen::VectorXd& q) { return q[0] < 0.5 && std::abs(q[1]) > 0.3; };
  PerturbedArm arm(PerturbedPlanar(nominal, kSeed), safe);
  for (const std::string& name : StrategyNames()) {
    Calibrator calibrator(nominal, SmallOptions(15, kSeed));
    StrategyOptions so;
    so.name = name;
    auto strategy = MakeStrategy(so);
    const RunResult r = calibrator.Run(arm, *strategy, MakeTestSet(arm.truth(), 50, 1));
    EXPECT_GT(r.pool_rejected_unsafe, 0);
    for (const Measurement& m : r.measurements) EXPECT_TRUE(safe(m.q)) << name;
    EXPECT_EQ(r.commanded_unsafe, 0) << name;
    EXPECT_EQ(r.commanded_out_of_limits, 0) << name;
  }
}

TEST(CalibratorTest, SameSeedSameResult) {
  const RunResult a = RunStrategy("gp-ucb", kSeed, 10);
  const RunResult b = RunStrategy("gp-ucb", kSeed, 10);
  EXPECT_EQ(a.curve.back().position_rms, b.curve.back().position_rms);
}

// float32 V matrices hold half the bytes; the selections they rank stay those of float64
// here (no near tie on these seeds), so the error agrees to the rounding of the variances.
TEST(CalibratorTest, Float32PoolStorageHalvesTheVAndKeepsTheResult) {
  constexpr double kRelativeTolerance = 1e-4;
  for (int s = 0; s < 3; ++s) {
    const RunResult f64 = RunStrategy("gp-ucb", kSeed + s, 20);
    const RunResult f32 = RunStrategy("gp-ucb", kSeed + s, 20, 1, ModelKind::kNonparametric,
                                      PoolStorage::kFloat32);
    EXPECT_GT(f64.pool_posterior_bytes, 0u);
    EXPECT_EQ(f32.pool_posterior_bytes * 2, f64.pool_posterior_bytes);
    const double rms64 = f64.curve.back().position_rms;
    EXPECT_NEAR(f32.curve.back().position_rms, rms64, kRelativeTolerance * rms64);
  }
}

TEST(CalibratorTest, SavedModelPredictsAsTheCalibrator) {
  constexpr double kSaveLoadTolerance = 1e-9;  // m and rad: refactorisation rounding
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  for (ModelKind kind : {ModelKind::kNonparametric, ModelKind::kHybrid}) {
    PerturbedArm arm(PerturbedPlanar(nominal, kSeed));
    CalibratorOptions o = SmallOptions(20, kSeed);
    o.model = kind;
    Calibrator calibrator(nominal, o);
    auto strategy = MakeStrategy(StrategyOptions{});
    const TestSet test = MakeTestSet(arm.truth(), 20, 3);
    calibrator.Run(arm, *strategy, test);
    const std::string path =
        std::string(TWINCAL_BINARY_DIR) + "/saved_model_" + ToString(kind) + ".yaml";
    SaveCorrectedModel(calibrator, path);
    const CorrectedModel loaded = CorrectedModel::Load(path);
    for (const Eigen::VectorXd& q : test.q) {
      EXPECT_TRUE(testing::PoseNear(loaded.Predict(q).X_meas_tool,
                                    calibrator.Predict(q).X_meas_tool, kSaveLoadTolerance,
                                    kSaveLoadTolerance));
    }
  }
}

// Pool refinement on: the options every refinement test starts from.
CalibratorOptions RefineOptions(int budget, uint64_t seed, double radius) {
  CalibratorOptions o = SmallOptions(budget, seed);
  o.pool.refine.enabled = true;
  o.pool.refine.centers = 4;
  o.pool.refine.per_center = 8;
  o.pool.refine.radius = radius;
  return o;
}

bool InPool(const Eigen::MatrixXd& pool, const Eigen::VectorXd& q) {
  for (Eigen::Index j = 0; j < pool.cols(); ++j) {
    if (pool.col(j).isApprox(q, 0.0)) return true;
  }
  return false;
}

// Refines by GP-UCB but always picks the newest untaken candidate: once the model has data
// every pick is a refined candidate, so that the refinement's filters are what keeps the
// measured poses safe and inside the limits.
class NewestCandidateFirst : public Strategy {
 public:
  std::string name() const override { return "newest-first"; }
  std::vector<int> Select(const SelectionContext& ctx, int k) override {
    std::vector<int> out;
    for (int i = static_cast<int>(ctx.taken->size()) - 1; i >= 0 && k > 0; --i) {
      if (!(*ctx.taken)[i]) out.push_back(i), --k;
    }
    return out;
  }
  bool has_acquisition() const override { return true; }
  std::optional<Eigen::VectorXd> Acquisition(const SelectionContext& ctx) const override {
    return gp_ucb_->Acquisition(ctx);
  }

 private:
  std::unique_ptr<Strategy> gp_ucb_ = MakeStrategy(StrategyOptions{});
};

TEST(CalibratorRefineTest, RefinedSelectionsAreSafeAndInsideTheLimits) {
  constexpr int kBudget = 15;
  constexpr double kWideRadius = 0.25;  // of each joint range: many draws leave the limits
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  auto safe = [](const Eigen::VectorXd& q) { return q[0] < 0.5 && std::abs(q[1]) > 0.3; };
  PerturbedArm arm(PerturbedPlanar(nominal, kSeed), safe);  // Measure throws on unsafe poses
  for (const std::string name : {"gp-ucb", "ei", "batch-ucb", "ivr", "newest-first"}) {
    CalibratorOptions o = RefineOptions(kBudget, kSeed, kWideRadius);
    o.batch_size = name == "batch-ucb" || name == "ivr" ? 3 : 1;
    Calibrator calibrator(nominal, o);
    StrategyOptions so;
    so.name = name;
    std::unique_ptr<Strategy> strategy =
        name == "newest-first" ? std::make_unique<NewestCandidateFirst>() : MakeStrategy(so);
    const RunResult r = calibrator.Run(arm, *strategy, MakeTestSet(arm.truth(), 50, 1));
    ASSERT_EQ(r.measurements.size(), static_cast<size_t>(kBudget)) << name;
    EXPECT_GT(r.refined_added, 0) << name;
    EXPECT_GT(r.refined_rejected_unsafe, 0) << name;
    EXPECT_GT(r.refined_rejected_out_of_limits, 0) << name;
    EXPECT_EQ(r.refined_drawn,
              r.refined_added + r.refined_rejected_unsafe + r.refined_rejected_out_of_limits);
    const Eigen::MatrixXd halton = MakeCandidatePool(nominal, o.pool, safe).q;
    int refined_picks = 0;
    for (size_t i = 0; i < r.measurements.size(); ++i) {
      const Eigen::VectorXd& q = r.measurements[i].q;
      EXPECT_TRUE(safe(q)) << name << " " << q.transpose();
      EXPECT_EQ(nominal.CheckLimits(q), "") << name;
      for (size_t j = 0; j < i; ++j) EXPECT_FALSE(q.isApprox(r.measurements[j].q, 0.0)) << name;
      refined_picks += !InPool(halton, q);
    }
    EXPECT_EQ(r.refined_selected, refined_picks) << name;
    std::cout << name << ": " << r.refined_added << " refined candidates added, "
              << r.refined_rejected_out_of_limits << " out of limits, " << r.refined_rejected_unsafe
              << " unsafe; " << refined_picks << " of " << kBudget << " picks refined\n";
    // Every pick after the first (no data, no refinement yet) was a refined candidate.
    if (name == "newest-first") EXPECT_EQ(refined_picks, kBudget - 1);
  }
}

TEST(CalibratorRefineTest, NeedsAStrategyWithAnAcquisition) {
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  PerturbedArm arm(PerturbedPlanar(nominal, kSeed));
  for (const std::string name : {"random", "d-optimal"}) {
    Calibrator calibrator(nominal, RefineOptions(5, kSeed, 0.05));
    StrategyOptions so;
    so.name = name;
    auto strategy = MakeStrategy(so);
    EXPECT_FALSE(strategy->has_acquisition());
    EXPECT_FALSE(StrategyHasAcquisition(name));
    EXPECT_THROW(calibrator.Run(arm, *strategy, MakeTestSet(arm.truth(), 5, 1)),
                 std::invalid_argument)
        << name;
  }
  for (const std::string& name : StrategyNames()) {
    StrategyOptions so;
    so.name = name;
    EXPECT_EQ(MakeStrategy(so)->has_acquisition(), StrategyHasAcquisition(name)) << name;
  }
  EXPECT_THROW(Calibrator(nominal, RefineOptions(5, kSeed, 0.0)), std::invalid_argument);
  CalibratorOptions no_centers = RefineOptions(5, kSeed, 0.05);
  no_centers.pool.refine.centers = 0;
  EXPECT_THROW(Calibrator(nominal, no_centers), std::invalid_argument);
}

// What a resumed run does: the first measurements come from the journal (replay), and every
// choice, refined candidates included, must be bit-identical to the uninterrupted run's.
TEST(CalibratorRefineTest, ReplayedRunChoosesTheSamePoses) {
  constexpr int kBudget = 16, kReplayed = 7;
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  for (const std::string name : {"gp-ucb", "ei", "ivr"}) {
    auto run = [&](const std::vector<Measurement>& replay) {
      PerturbedArm arm(PerturbedPlanar(nominal, kSeed));
      Calibrator calibrator(nominal, RefineOptions(kBudget, kSeed, 0.05));
      StrategyOptions so;
      so.name = name;
      so.seed = kSeed;
      auto strategy = MakeStrategy(so);
      return calibrator.Run(arm, *strategy, MakeTestSet(arm.truth(), 30, 2), {}, {},
                            RecordedRun{replay, {}});
    };
    const RunResult full = run({});
    const RunResult resumed = run(
        std::vector<Measurement>(full.measurements.begin(), full.measurements.begin() + kReplayed));
    ASSERT_EQ(full.measurements.size(), resumed.measurements.size()) << name;
    for (size_t i = 0; i < full.measurements.size(); ++i) {
      EXPECT_TRUE(full.measurements[i].q.isApprox(resumed.measurements[i].q, 0.0))
          << name << " " << i;
    }
    EXPECT_GT(full.refined_added, 0) << name;
    EXPECT_EQ(full.refined_added, resumed.refined_added) << name;
    EXPECT_EQ(full.curve.back().position_rms, resumed.curve.back().position_rms) << name;
  }
}

// Appending refined candidates leaves every existing candidate's posterior (hence score)
// untouched, so the best untaken GP-UCB score can only rise; measured here over a run.
TEST(CalibratorRefineTest, GpUcbRefinementNeverLowersTheBestAcquisition) {
  constexpr int kRounds = 20;
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  PerturbedArm arm(PerturbedPlanar(nominal, kSeed));
  const CalibratorOptions o = RefineOptions(kRounds, kSeed, 0.05);
  ResidualModel model(nominal, o.residual);
  PoolPosterior posterior(MakeCandidatePool(nominal, o.pool, {}).q);
  std::vector<bool> taken(posterior.num_candidates(), false);
  const Eigen::MatrixXd box = PoolBox(nominal, o.pool.range_fraction);
  StrategyOptions so;
  auto strategy = MakeStrategy(so);
  auto best_untaken = [&](const Eigen::VectorXd& score) {
    double best = -std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < score.size(); ++i)
      if (!taken[i]) best = std::max(best, score[i]);
    return best;
  };
  int rose = 0;
  for (int t = 1; t <= kRounds; ++t) {
    SelectionContext ctx;
    ctx.model = &model;
    ctx.posterior = model.size() > 0 ? &posterior : nullptr;
    ctx.pool = &posterior.candidates();
    ctx.taken = &taken;
    ctx.t = t;
    ctx.domain_side = (box.col(1) - box.col(0)).maxCoeff();
    if (ctx.posterior != nullptr) {
      const Eigen::VectorXd before = *strategy->Acquisition(ctx);
      EXPECT_EQ(before, UcbScores(ctx, so.beta, so.mean_term));
      const RefinedCandidates add = RefineCandidates(posterior.candidates(), before, taken, box,
                                                     o.pool.refine, o.pool.seed, t, {});
      ASSERT_TRUE(posterior.AddCandidates(add.q, *model.gp()).ok);
      taken.resize(posterior.num_candidates(), false);
      const Eigen::VectorXd after = *strategy->Acquisition(ctx);
      ASSERT_EQ(after.size(), before.size() + add.q.cols());
      EXPECT_EQ(after.head(before.size()), before) << "round " << t;
      EXPECT_GE(best_untaken(after), best_untaken(before)) << "round " << t;
      rose += best_untaken(after) > best_untaken(before);
    }
    const std::vector<int> pick = strategy->Select(ctx, 1);
    ASSERT_EQ(pick.size(), 1u);
    taken[pick[0]] = true;
    model.Add(arm.Measure(posterior.candidates().col(pick[0])));
    if (t % o.refit_every == 0) model.RefitHyperparameters();
    ASSERT_TRUE(posterior.Update(*model.gp()).ok);
  }
  std::cout << "refinement raised the best GP-UCB score in " << rose << " of " << kRounds - 1
            << " rounds\n";
  EXPECT_GT(rose, 0);
}

TEST(StrategyTest, UnknownNameIsRejected) {
  StrategyOptions so;
  so.name = "gp-ucbb";
  try {
    MakeStrategy(so);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "unknown strategy \"gp-ucbb\"; expected one of: gp-ucb, ei, random, d-optimal, "
                 "batch-ucb, ivr");
  }
}

TEST(StrategyTest, BetaScheduleFollowsThePaper) {
  BetaSchedule beta;
  // t = 1, d = 2, r = 6: 2 log(2 pi^2 / 0.3) + 4 log(2 * 6 * sqrt(log(80))).
  const double expected =
      2 * std::log(2 * M_PI * M_PI / 0.3) + 4 * std::log(2 * 6 * std::sqrt(std::log(80.0)));
  EXPECT_NEAR(beta(1, 2, 6.0), expected, 1e-12);
  EXPECT_GT(beta(10, 2, 6.0), beta(1, 2, 6.0));
}

}  // namespace
}  // namespace twincal::calib

namespace twincal::calib {
namespace {

// The arm of PerturbedArm that gives no measurement in narrow stripes of q[0] (a twin that
// does not settle there: about 30% of the range), or nowhere at all.
class StripedUnmeasurableArm : public PerturbedArm {
 public:
  StripedUnmeasurableArm(kinematics::RobotModel truth, bool everywhere)
      : PerturbedArm(std::move(truth)), everywhere_(everywhere) {}
  Measurement Measure(const Eigen::VectorXd& q) override {
    if (everywhere_ || Unmeasurable(q)) throw MeasurementFailed("did not settle at q0 = " +
                                                         std::to_string(q[0]));
    return PerturbedArm::Measure(q);
  }
  static bool Unmeasurable(const Eigen::VectorXd& q) { return std::sin(20 * q[0]) > 0.6; }

 private:
  bool everywhere_;
};

// A pose that cannot be measured is skipped (reported, counted, another candidate taken):
// the run still takes its budget of measurements, all in the measurable half; a replay of
// the recorded measurements and failures chooses the same poses.
TEST(CalibratorFailedPoseTest, UnmeasurablePosesAreSkippedAndReplayedIdentically) {
  constexpr int kBudget = 12;
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  auto run = [&](const RecordedRun& replay, RecordedRun* recorded) {
    StripedUnmeasurableArm arm(PerturbedPlanar(nominal, kSeed), false);
    Calibrator calibrator(nominal, SmallOptions(kBudget, kSeed));
    StrategyOptions so;
    so.seed = kSeed;
    auto strategy = MakeStrategy(so);
    return calibrator.Run(
        arm, *strategy, MakeTestSet(arm.truth(), 30, 2),
        [&](int, const Measurement& m) { recorded->measurements.push_back(m); }, {}, replay,
        [&](const FailedPose& f) { recorded->failures.push_back(f); });
  };
  RecordedRun full;
  const RunResult a = run({}, &full);
  ASSERT_EQ(a.measurements.size(), static_cast<size_t>(kBudget));
  for (const Measurement& m : a.measurements) EXPECT_FALSE(StripedUnmeasurableArm::Unmeasurable(m.q));
  ASSERT_GT(a.failed_poses.failed, 0);
  EXPECT_EQ(a.failed_poses.failed, static_cast<int>(full.failures.size()));
  EXPECT_NE(a.failed_poses.last_failure.find("did not settle"), std::string::npos);
  for (const FailedPose& f : full.failures) EXPECT_TRUE(StripedUnmeasurableArm::Unmeasurable(f.q));

  // Resumed after 5 measurements: what was recorded before them is replayed, the rest live.
  RecordedRun head;
  head.measurements.assign(full.measurements.begin(), full.measurements.begin() + 5);
  for (const FailedPose& f : full.failures)
    if (f.after <= 5) head.failures.push_back(f);
  RecordedRun tail;
  const RunResult b = run(head, &tail);
  EXPECT_EQ(a.failed_poses.failed, b.failed_poses.failed);
  EXPECT_EQ(static_cast<size_t>(a.failed_poses.failed), head.failures.size() + tail.failures.size());
  ASSERT_EQ(a.measurements.size(), b.measurements.size());
  for (size_t i = 0; i < a.measurements.size(); ++i)
    EXPECT_TRUE(a.measurements[i].q.isApprox(b.measurements[i].q, 0.0)) << i;
  EXPECT_EQ(a.curve.back().position_rms, b.curve.back().position_rms);
}

// A source that never measures ends the run after MaxConsecutiveFailures(budget) failures in
// a row (a run-time failure naming the count and the last message), each one reported.
TEST(CalibratorFailedPoseTest, TooManyFailuresInARowEndTheRun) {
  constexpr int kBudget = 4;
  const kinematics::RobotModel nominal =
      kinematics::LoadRobot(testing::DataPath("urdf/planar2r.dh.yaml"));
  StripedUnmeasurableArm arm(PerturbedPlanar(nominal, kSeed), true);
  Calibrator calibrator(nominal, SmallOptions(kBudget, kSeed));
  auto strategy = MakeStrategy(StrategyOptions{});
  int reported = 0;
  try {
    calibrator.Run(arm, *strategy, MakeTestSet(arm.truth(), 5, 1), {}, {}, {},
                   [&](const FailedPose&) { ++reported; });
    FAIL() << "expected MeasurementFailed";
  } catch (const MeasurementFailed& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(MaxConsecutiveFailures(kBudget)) +
                                         " poses in a row could not be measured"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("did not settle"), std::string::npos) << e.what();
  }
  EXPECT_EQ(reported, MaxConsecutiveFailures(kBudget));
}

}  // namespace
}  // namespace twincal::calib
