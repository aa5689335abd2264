// SPDX-License-Identifier: MIT
// Time of one Twin::Measure, settling from the previous pose (random configurations).
#include <benchmark/benchmark.h>

#include <random>

#include "twincal/kinematics/robot_io.h"
#include "twincal/twin/twin.h"

namespace {

using namespace twincal;

kinematics::RobotModel Load(const std::string& stem) {
  kinematics::LoadOptions lo;
  lo.require_meshes = true;
  return kinematics::LoadRobot(std::string(TWINCAL_SOURCE_DIR) + "/urdf/" + stem + ".urdf", lo);
}

void RunMeasure(benchmark::State& state, const std::string& stem, const twin::TwinOptions& o) {
  const kinematics::RobotModel model = Load(stem);
  twin::Twin tw(model, o, 1);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::VectorXd> qs(256, Eigen::VectorXd(model.num_joints()));
  for (auto& q : qs) {
    for (int i = 0; i < q.size(); ++i) {
      q[i] = 0.9 * (model.joints()[i].lower +
                    (model.joints()[i].upper - model.joints()[i].lower) * u(rng));
    }
  }
  size_t k = 0;
  long steps = 0, dynamic_steps = 0;
  for (auto _ : state) {
    const twin::Measurement m = tw.Measure(qs[k++ % qs.size()]);
    steps += m.settle_steps;
    dynamic_steps += m.dynamic_steps;
    benchmark::DoNotOptimize(m.X_base_tool_truth);
  }
  state.counters["steps_per_measure"] = static_cast<double>(steps) / state.iterations();
  state.counters["dynamic_steps_per_measure"] =
      static_cast<double>(dynamic_steps) / state.iterations();
}

void BM_MeasureWamRigid(benchmark::State& state) { RunMeasure(state, "wam7", {}); }
BENCHMARK(BM_MeasureWamRigid)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly();

void BM_MeasurePlanarBending(benchmark::State& state) {
  twin::TwinOptions o;
  o.simulation.gravity = Eigen::Vector3d(0, -9.81, 0);
  o.bending.push_back({"*", 0, 7e10, 1e-7, 0});
  RunMeasure(state, "planar2r", o);
}
BENCHMARK(BM_MeasurePlanarBending)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly();

void BM_MeasureWamBendingBacklash(benchmark::State& state) {
  twin::TwinOptions o;
  o.bending.push_back({"*", 0, 7e10, 1.7e-7, 0});
  o.backlash.push_back({"*", 2e-3, 0.05, 0.5});
  o.simulation.settle_threshold = 1e-7;  // m per step, from the previous pose
  try {
    RunMeasure(state, "wam7", o);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}
BENCHMARK(BM_MeasureWamBendingBacklash)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly();

// simulation.settle dynamic: the quasi-static solve, then Bullet dynamics until still.
twin::TwinOptions Dynamic(twin::TwinOptions o) {
  o.simulation.settle = twin::SimulationOptions::Settle::kDynamic;
  return o;
}

void BM_MeasureWamRigidDynamic(benchmark::State& state) { RunMeasure(state, "wam7", Dynamic({})); }
BENCHMARK(BM_MeasureWamRigidDynamic)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly();

void BM_MeasurePlanarBendingDynamic(benchmark::State& state) {
  twin::TwinOptions o;
  o.simulation.gravity = Eigen::Vector3d(0, -9.81, 0);
  o.bending.push_back({"*", 0, 7e10, 1e-7, 0});
  RunMeasure(state, "planar2r", Dynamic(o));
}
BENCHMARK(BM_MeasurePlanarBendingDynamic)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly();

void BM_MeasureWamBendingBacklashDynamic(benchmark::State& state) {
  twin::TwinOptions o;
  o.bending.push_back({"*", 0, 7e10, 1.7e-7, 0});
  o.backlash.push_back({"*", 2e-3, 0.05, 0.5});
  try {
    RunMeasure(state, "wam7", Dynamic(o));
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}
BENCHMARK(BM_MeasureWamBendingBacklashDynamic)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->ReportAggregatesOnly();

}  // namespace

BENCHMARK_MAIN();
