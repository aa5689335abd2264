// SPDX-License-Identifier: MIT
// Where users wait in calibration: hold-out scoring (batched vs one pose at a time) and the
// offline fit of `twincal calibrate` against the number of log rows.
//
// Data: the 7-DOF WAM (urdf/wam7.dh.yaml) with its DH parameters perturbed (+-2 mm, +-2 mrad,
// seeded), measured by a position-only sensor with 50 um Gaussian noise at uniformly drawn
// configurations inside the joint limits: the shape of Kalibrot's KUKA log (6477 rows, 7
// joints, positions only). Wall time (UseRealTime): the hyperparameter fit runs on threads.
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "twincal/calib/calibrator.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::calib {
namespace {

constexpr std::uint64_t kSeed = 3;

const kinematics::RobotModel& Wam() {
  static const kinematics::RobotModel wam =
      kinematics::LoadRobot(std::string(TWINCAL_SOURCE_DIR) + "/urdf/wam7.dh.yaml");
  return wam;
}

Eigen::VectorXd RandomConfiguration(const kinematics::RobotModel& robot, std::mt19937_64& rng) {
  Eigen::VectorXd q(robot.num_joints());
  for (int i = 0; i < q.size(); ++i) {
    const auto& j = robot.joints()[i];
    q[i] = std::uniform_real_distribution<double>(j.lower, j.upper)(rng);
  }
  return q;
}

// `rows` position-only measurements of the perturbed WAM (see the file comment).
// The WAM with every DH parameter moved by up to +-2 mm / +-2 mrad, drawn first from rng.
kinematics::RobotModel PerturbedWam(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  kinematics::RobotModel truth = Wam();
  Eigen::VectorXd p = truth.DhParameters();
  for (Eigen::Index i = 0; i < p.size(); ++i) p[i] += 2e-3 * u(rng);
  truth.SetDhParameters(p);
  return truth;
}

std::vector<Measurement> SyntheticLog(int rows, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 5e-5);
  const kinematics::RobotModel truth = PerturbedWam(rng);
  std::vector<Measurement> log;
  for (int r = 0; r < rows; ++r) {
    Measurement m;
    m.q = RandomConfiguration(truth, rng);
    m.X_meas_tool = truth.ToolPose(m.q);
    m.X_meas_tool.translation() += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    m.position_only = true;
    log.push_back(m);
  }
  return log;
}

CalibratorOptions PositionOnly(ModelKind model) {
  CalibratorOptions o;
  o.model = model;
  o.residual.outputs = ResidualOutputs::kPosition;
  o.max_gp_rows = 0;  // the benchmark chooses its sizes
  return o;
}

// Scoring a 550-pose hold-out set (the WAM scenario's) with a nonparametric model of N
// measurements: Calibrator::Score (one batched mean-only prediction) against the former
// path, one Calibrator::Predict (mean and variance) per pose.
void RunScore(benchmark::State& state, bool batched) {
  const int n = static_cast<int>(state.range(0));
  CalibratorOptions o = PositionOnly(ModelKind::kNonparametric);
  o.residual.outputs = ResidualOutputs::kPositionRotation;
  Calibrator calibrator(Wam(), o);
  std::vector<Measurement> log = SyntheticLog(n, kSeed);
  for (Measurement& m : log) m.position_only = false;
  calibrator.FitOffline(log);
  TestSet test;
  std::mt19937_64 rng(kSeed + 1);
  for (int k = 0; k < 550; ++k) {
    test.q.push_back(RandomConfiguration(Wam(), rng));
    test.X_meas_tool_true.push_back(Wam().ToolPose(test.q.back()));
  }
  for (auto _ : state) {
    if (batched) {
      benchmark::DoNotOptimize(calibrator.Score(test).position_rms);
    } else {
      double s = 0;
      for (const Eigen::VectorXd& q : test.q) s += calibrator.Predict(q).X_meas_tool(0, 3);
      benchmark::DoNotOptimize(s);
    }
  }
}
void BM_ScoreBatched(benchmark::State& state) { RunScore(state, true); }
void BM_ScorePerPose(benchmark::State& state) { RunScore(state, false); }
BENCHMARK(BM_ScoreBatched)->ArgName("N")->Arg(100)->Arg(300)->Arg(600)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ScorePerPose)->ArgName("N")->Arg(100)->Arg(300)->Arg(600)->Unit(benchmark::kMillisecond)->UseRealTime();

// Calibrator::FitOffline on `rows` log rows (what `twincal calibrate` spends besides I/O).
void RunOffline(benchmark::State& state, ModelKind model) {
  const std::vector<Measurement> log = SyntheticLog(static_cast<int>(state.range(0)), kSeed);
  for (auto _ : state) {
    Calibrator calibrator(Wam(), PositionOnly(model));
    calibrator.FitOffline(log);
    benchmark::DoNotOptimize(calibrator.parametric().DhParameters());
  }
}
void BM_OfflineParametric(benchmark::State& state) { RunOffline(state, ModelKind::kParametric); }

// The hybrid's hyperparameter fit on at most `fit_rows` strided rows
// (ResidualModelOptions::fit_max_rows), with one kernel per position output or (shared = 1)
// one for all three, on a log whose arm also has a smooth encoder nonlinearity the DH model
// cannot express (q_true = q + 1 mrad sin 2q per joint), so the GP has a residual to learn.
// Counter holdout_um: position RMS on 550 fresh poses. inducing = m > 0: the GP over all rows
// is the inducing-point one with m inducing rows (ResidualModelOptions::approximation);
// 0: the exact GP. pivot = 1: the inducing rows by pivoted Cholesky
// (ResidualModelOptions::inducing_selection), 0: strided. threads: fit.num_threads, the
// threads over which the output groups are fitted and factorised (default 2). coarse:
// fit.coarse_rows, the strided rows every start of that fit runs on first (default 300;
// 0: every start on all fit_rows).
void BM_OfflineHybridFitRows(benchmark::State& state) {
  const int rows = static_cast<int>(state.range(0));
  std::vector<Measurement> log = SyntheticLog(rows, kSeed);
  std::mt19937_64 dh_rng(kSeed);  // the same DH draw as SyntheticLog's
  const kinematics::RobotModel truth = PerturbedWam(dh_rng);
  const auto encoder = [](const Eigen::VectorXd& q) -> Eigen::VectorXd {
    return q + 1e-3 * (2.0 * q.array()).sin().matrix();
  };
  for (Measurement& m : log) {
    const Eigen::Vector3d noise = m.X_meas_tool.translation() - truth.ToolPose(m.q).translation();
    m.X_meas_tool = truth.ToolPose(encoder(m.q));
    m.X_meas_tool.translation() += noise;
  }
  TestSet test;
  std::mt19937_64 rng(kSeed + 7);
  for (int k = 0; k < 550; ++k) {
    test.q.push_back(RandomConfiguration(Wam(), rng));
    test.X_meas_tool_true.push_back(truth.ToolPose(encoder(test.q.back())));
  }
  double holdout = 0;
  for (auto _ : state) {
    CalibratorOptions o = PositionOnly(ModelKind::kHybrid);
    o.residual.fit_max_rows = static_cast<int>(state.range(1));
    o.residual.gp.shared_kernel = state.range(2) != 0;
    o.residual.fit.num_threads = static_cast<int>(state.range(5));
    o.residual.fit.coarse_rows = static_cast<int>(state.range(6));
    if (state.range(3) > 0) {
      o.residual.approximation = GpApproximation::kInducing;
      o.residual.inducing_points = static_cast<int>(state.range(3));
      if (state.range(4) != 0)
        o.residual.inducing_selection = InducingSelection::kPivotedCholesky;
    }
    Calibrator calibrator(Wam(), o);
    calibrator.FitOffline(log);
    holdout = calibrator.Score(test).position_rms;
  }
  state.counters["holdout_um"] = holdout * 1e6;
}
void BM_OfflineHybrid(benchmark::State& state) { RunOffline(state, ModelKind::kHybrid); }
BENCHMARK(BM_OfflineParametric)
    ->ArgName("rows")
    ->Arg(1000)
    ->Arg(6477)
    ->Arg(20000)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_OfflineHybridFitRows)
    ->ArgNames({"rows", "fit_rows", "shared", "inducing", "pivot", "threads", "coarse"})
    ->Args({1000, 1000, 0, 0, 0, 2, 300})
    ->Args({1000, 300, 0, 0, 0, 2, 300})
    ->Args({6477, 1000, 0, 0, 0, 2, 300})
    ->Args({6477, 1000, 0, 0, 0, 2, 0})
    ->Args({6477, 1000, 0, 0, 0, 1, 300})
    ->Args({6477, 1000, 0, 1000, 0, 2, 300})
    ->Args({6477, 1000, 0, 1000, 0, 2, 0})
    ->Args({6477, 300, 0, 0, 0, 2, 300})
    ->Args({6477, 300, 0, 0, 0, 1, 300})
    ->Args({6477, 300, 0, 500, 0, 2, 300})
    ->Args({6477, 300, 0, 1000, 0, 2, 300})
    ->Args({6477, 300, 0, 1500, 0, 2, 300})
    ->Args({6477, 300, 0, 2000, 0, 2, 300})
    ->Args({6477, 300, 0, 3000, 0, 2, 300})
    ->Args({6477, 300, 0, 500, 1, 2, 300})
    ->Args({6477, 300, 0, 1000, 1, 2, 300})
    ->Args({6477, 300, 0, 1500, 1, 2, 300})
    ->Args({6477, 300, 0, 2000, 1, 2, 300})
    ->Args({6477, 1000, 1, 0, 0, 2, 300})
    ->Args({6477, 300, 1, 0, 0, 2, 300})
    ->Iterations(1)
    ->Repetitions(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_OfflineHybrid)
    ->ArgName("rows")
    ->Arg(1000)
    ->Arg(6477)
    ->Iterations(1)
    ->Repetitions(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace twincal::calib

BENCHMARK_MAIN();
