// SPDX-License-Identifier: MIT
// Forward kinematics and parameter Jacobian of the 7-DOF WAM (DH YAML model).
#include <benchmark/benchmark.h>

#include <random>

#include "twincal/kinematics/robot_io.h"

namespace {

using twincal::kinematics::RobotModel;

const RobotModel& Wam() {
  static const RobotModel model =
      twincal::kinematics::LoadRobot(std::string(TWINCAL_SOURCE_DIR) + "/urdf/wam7.dh.yaml");
  return model;
}

std::vector<Eigen::VectorXd> Configurations(int count) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  std::vector<Eigen::VectorXd> qs(count, Eigen::VectorXd(7));
  for (auto& q : qs) {
    for (int i = 0; i < 7; ++i) q[i] = u(rng);
  }
  return qs;
}

void BM_WamToolPose(benchmark::State& state) {
  const RobotModel& model = Wam();
  const auto qs = Configurations(64);
  size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.ToolPose(qs[k++ & 63]));
  }
}
BENCHMARK(BM_WamToolPose);

void BM_WamGeometricJacobian(benchmark::State& state) {
  const RobotModel& model = Wam();
  const auto qs = Configurations(64);
  size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(model.GeometricJacobian(qs[k++ & 63]));
}
BENCHMARK(BM_WamGeometricJacobian);

void BM_WamDhParameterJacobian(benchmark::State& state) {
  const RobotModel& model = Wam();
  const auto qs = Configurations(64);
  size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(model.DhParameterJacobian(qs[k++ & 63]));
}
BENCHMARK(BM_WamDhParameterJacobian);

void BM_WamOriginParameterJacobian(benchmark::State& state) {
  const RobotModel& model = Wam();
  const auto qs = Configurations(64);
  size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(model.OriginParameterJacobian(qs[k++ & 63]));
}
BENCHMARK(BM_WamOriginParameterJacobian);

}  // namespace

BENCHMARK_MAIN();
