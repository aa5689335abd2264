// SPDX-License-Identifier: MIT
// Benchmarks of the GP engine: pool update, warm refit, update scaling, peak memory.
//
//   gp_bench [google benchmark flags]       the benchmarks below
//   gp_bench --rss=float32|shared           peak RSS at N = 1500, M = 1e5, 7 outputs
//   gp_bench --compare=DIR N M D P          times update and refit on data written by
//                                           bench/gp_vs_sklearn (raw float64 files in DIR);
//                                           writes the fitted hyperparameters there
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "twincal/calib/hyperparameter_fit.h"
#include "twincal/calib/large_buffer.h"
#include "twincal/calib/multi_output_gp.h"
#include "twincal/calib/pool_posterior.h"

namespace twincal::calib {
namespace {

constexpr int kDim = 6;
constexpr std::uint64_t kSeed = 5;

Eigen::MatrixXd Uniform(int rows, int cols, std::mt19937_64& rng, double range) {
  std::uniform_real_distribution<double> u(-range, range);
  Eigen::MatrixXd A(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) A(i, j) = u(rng);
  return A;
}

Eigen::MatrixXd Targets(const Eigen::MatrixXd& X, int P, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1e-5);
  Eigen::MatrixXd Y(X.cols(), P);
  for (int j = 0; j < X.cols(); ++j)
    for (int o = 0; o < P; ++o)
      Y(j, o) = 1e-3 * (std::sin((1.0 + 0.3 * o) * X(0, j)) * std::cos(X(1, j)) +
                        0.5 * X(2, j) * std::sin(X(3, j) + 0.1 * o)) +
                g(rng);
  return Y;
}

Kernel DefaultKernel() {
  Kernel k = Kernel::SquaredExponential(kDim, true);
  k.SetLengthscale(1.5);
  k.SetNoiseStd(0.01);
  return k;
}

// One update: GP Add plus the pool refresh. The state grows by one point per iteration, so
// the run starts at N - iterations*repetitions/2 to centre the measured N on the label.
void RunUpdate(benchmark::State& state, int n, int m, int outputs, bool shared, PoolStorage storage,
               int threads, int total_updates) {
  std::mt19937_64 rng(kSeed);
  const int n0 = n - total_updates / 2;
  const Eigen::MatrixXd X = Uniform(kDim, n0 + total_updates + 8, rng, 2.0);
  const Eigen::MatrixXd Y = Targets(X, outputs, rng);
  MultiOutputGpOptions gopt;
  gopt.shared_kernel = shared;
  static std::unique_ptr<MultiOutputGp> gp;
  static std::unique_ptr<PoolPosterior> pool;
  static int next = 0;
  if (state.thread_index() == 0) {
    gp = std::make_unique<MultiOutputGp>(DefaultKernel(), outputs, gopt);
    gp->Fit(X.leftCols(n0), Y.topRows(n0));
    gp->Reserve(X.cols());  // as a calibration loop reserves its budget: no growth is timed
    PoolPosteriorOptions popt;
    popt.storage = storage;
    popt.num_threads = threads;
    popt.capacity = n0 + total_updates + 8;
    pool = std::make_unique<PoolPosterior>(Uniform(kDim, m, rng, 2.0), popt);
    pool->Rebuild(*gp);
    next = n0;
  }
  for (auto _ : state) {
    if (next >= X.cols()) break;
    gp->Add(X.col(next), Y.row(next).transpose());
    const PoolUpdateReport r = pool->Update(*gp);
    benchmark::DoNotOptimize(pool->mean().data());
    if (r.rebuilt) state.SkipWithError("unexpected rebuild");
    ++next;
  }
  state.counters["N"] = gp->size();
  state.counters["M"] = m;
  state.counters["V_MB"] = pool->storage_bytes() / 1e6;
}

void BM_Update600(benchmark::State& state) {
  const bool f32 = state.range(0) == 1;
  const bool shared = state.range(1) == 1;
  RunUpdate(state, 600, 20000, 7, shared, f32 ? PoolStorage::kFloat32 : PoolStorage::kFloat64,
            static_cast<int>(state.range(2)), 20);
}
// args: float32?, shared kernel?, threads
BENCHMARK(BM_Update600)
    ->ArgNames({"f32", "shared", "threads"})
    ->Args({0, 0, 1})
    ->Args({0, 0, 2})
    ->Args({1, 0, 2})
    ->Args({0, 1, 2})
    ->Iterations(5)
    ->Repetitions(4)
    ->Unit(benchmark::kMillisecond)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

// Full rebuild of V after new hyperparameters at N = 600, M = 20000, 7 outputs (float64).
void BM_Rebuild600(benchmark::State& state) {
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = Uniform(kDim, 600, rng, 2.0);
  const Eigen::MatrixXd Y = Targets(X, 7, rng);
  MultiOutputGp gp(DefaultKernel(), 7);
  gp.Fit(X, Y);
  PoolPosteriorOptions popt;
  popt.num_threads = static_cast<int>(state.range(0));
  PoolPosterior pool(Uniform(kDim, 20000, rng, 2.0), popt);
  for (auto _ : state) benchmark::DoNotOptimize(pool.Rebuild(gp).ok);
}
BENCHMARK(BM_Rebuild600)
    ->ArgNames({"threads"})
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->Repetitions(3)
    ->Unit(benchmark::kMillisecond)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

// Scaling of one update (one group, 2 threads) in N (M = 1e4) and in M (N = 400).
void BM_UpdateScaling(benchmark::State& state) {
  RunUpdate(state, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 1, false,
            PoolStorage::kFloat64, 2, 30);
}
BENCHMARK(BM_UpdateScaling)
    ->ArgNames({"N", "M"})
    ->Args({100, 10000})
    ->Args({200, 10000})
    ->Args({400, 10000})
    ->Args({800, 10000})
    ->Args({1500, 10000})
    ->Args({400, 30000})
    ->Args({400, 100000})
    ->Iterations(10)
    ->Repetitions(3)
    ->Unit(benchmark::kMillisecond)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

// Warm-started refit at N = 600 with 7 outputs (one start per output, from the previous fit,
// after 10 new observations), per-output fits on 2 threads.
void BM_WarmRefit600(benchmark::State& state) {
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = Uniform(kDim, 600, rng, 2.0);
  const Eigen::MatrixXd Y = Targets(X, 7, rng);
  MultiOutputGp gp(DefaultKernel(), 7);
  gp.Fit(X.leftCols(590), Y.topRows(590));
  HyperparameterFitOptions cold;
  cold.num_starts = 2;
  FitHyperparameters(gp, cold);
  for (int j = 590; j < 600; ++j) gp.Add(X.col(j), Y.row(j).transpose());
  std::vector<Kernel> start;
  for (int g = 0; g < gp.num_groups(); ++g) start.push_back(gp.group(g).kernel());
  HyperparameterFitOptions warm;
  warm.num_starts = 1;
  int evaluations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    gp.SetKernels(start);
    state.ResumeTiming();
    const auto results = FitHyperparameters(gp, warm);
    evaluations = 0;
    for (const auto& r : results) evaluations += r.evaluations;
  }
  state.counters["evals"] = evaluations;
}
BENCHMARK(BM_WarmRefit600)
    ->Iterations(1)
    ->Repetitions(3)
    ->Unit(benchmark::kMillisecond)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

long PeakRssKiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

int RunRss(const std::string& mode) {
  constexpr int kN = 1500, kM = 100000, kP = 7;
  std::mt19937_64 rng(kSeed);
  const Eigen::MatrixXd X = Uniform(kDim, kN, rng, 2.0);
  const Eigen::MatrixXd Y = Targets(X, kP, rng);
  MultiOutputGpOptions gopt;
  gopt.shared_kernel = mode == "shared" || mode == "shared64";
  MultiOutputGp gp(DefaultKernel(), kP, gopt);
  gp.Fit(X.leftCols(kN - 1), Y.topRows(kN - 1));
  PoolPosteriorOptions popt;
  popt.storage = mode == "shared64" ? PoolStorage::kFloat64 : PoolStorage::kFloat32;
  popt.capacity = kN;
  popt.num_threads = 2;
  PoolPosterior pool(Uniform(kDim, kM, rng, 2.0), popt);
  const auto t0 = std::chrono::steady_clock::now();
  pool.Rebuild(gp);
  const auto t1 = std::chrono::steady_clock::now();
  gp.Add(X.col(kN - 1), Y.row(kN - 1).transpose());
  pool.Update(gp);
  const auto t2 = std::chrono::steady_clock::now();
  std::printf(
      "rss_mode: %s\nN: %d\nM: %d\noutputs: %d\nV_bytes: %zu\nrebuild_s: %.2f\n"
      "update_ms: %.1f\npeak_rss_GiB: %.3f\n",
      mode.c_str(), gp.size(), kM, kP, pool.storage_bytes(),
      std::chrono::duration<double>(t1 - t0).count(),
      std::chrono::duration<double, std::milli>(t2 - t1).count(), PeakRssKiB() / (1024.0 * 1024.0));
  return 0;
}

Eigen::MatrixXd ReadMatrix(const std::string& path, int rows, int cols) {
  // Row-major float64 rows x cols as numpy tofile() writes it.
  std::ifstream in(path, std::ios::binary);
  std::vector<double> buf(static_cast<std::size_t>(rows) * cols);
  in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(buf.size() * 8));
  if (!in) throw std::runtime_error("cannot read " + path);
  Eigen::MatrixXd A(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) A(i, j) = buf[static_cast<std::size_t>(i) * cols + j];
  return A;
}

void WriteMatrix(const std::string& path, const Eigen::MatrixXd& A) {
  // Row-major float64, as numpy fromfile() reads it.
  std::ofstream out(path, std::ios::binary);
  for (Eigen::Index i = 0; i < A.rows(); ++i)
    for (Eigen::Index j = 0; j < A.cols(); ++j)
      out.write(reinterpret_cast<const char*>(&A(i, j)), sizeof(double));
  if (!out) throw std::runtime_error("cannot write " + path);
}

// The compare data's GP: the first n observations, one kernel per output from theta.
std::unique_ptr<MultiOutputGp> CompareGp(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y,
                                         const Eigen::MatrixXd& theta, int n) {
  const int d = static_cast<int>(X.rows()), p = static_cast<int>(Y.cols());
  auto gp = std::make_unique<MultiOutputGp>(Kernel::SquaredExponential(d, true), p);
  gp->Fit(X.leftCols(n), Y.topRows(n));
  std::vector<Kernel> kernels;
  for (int o = 0; o < p; ++o) {
    Kernel k = Kernel::SquaredExponential(d, true);
    k.set_log_params(theta.row(o).transpose());
    kernels.push_back(k);
  }
  gp->SetKernels(kernels);
  return gp;
}

struct UpdateTiming {
  double rebuild_s = 0.0;
  double update_s = 0.0;  // median of 5
  double add_s = 0.0;     // of which MultiOutputGp::Add (7 groups, 2 threads), median of 5
  double maxerr = 0.0;    // pool's mean and variance against GaussianProcess::Predict, relative
};

// GP Add plus pool update at N = n .. n + 4 (the first new point is the data's point n), wall
// time, 2 threads, V in `storage`.
UpdateTiming TimeUpdates(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y,
                         const Eigen::MatrixXd& theta, const Eigen::MatrixXd& pool_x, int n,
                         PoolStorage storage) {
  using Clock = std::chrono::steady_clock;
  const int d = static_cast<int>(X.rows());
  auto gp = CompareGp(X, Y, theta, n);
  gp->Reserve(n + 8);
  PoolPosteriorOptions popt;
  popt.num_threads = 2;
  popt.capacity = n + 8;
  popt.storage = storage;
  PoolPosterior pool(pool_x, popt);
  UpdateTiming out;
  auto t0 = Clock::now();
  pool.Rebuild(*gp);
  out.rebuild_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::vector<double> times, add_times;
  std::mt19937_64 rng(kSeed);
  for (int r = 0; r < 5; ++r) {
    const Eigen::VectorXd x = r == 0 ? Eigen::VectorXd(X.col(n)) : Uniform(d, 1, rng, 2.0).col(0);
    const Eigen::VectorXd y = Y.row(n).transpose();
    t0 = Clock::now();
    gp->Add(x, y, /*num_threads=*/2);
    const auto t1 = Clock::now();
    pool.Update(*gp);
    times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    add_times.push_back(std::chrono::duration<double>(t1 - t0).count());
  }
  std::sort(times.begin(), times.end());
  std::sort(add_times.begin(), add_times.end());
  out.update_s = times[2];
  out.add_s = add_times[2];
  // Agreement with a direct prediction on a subset, as a sanity check of what was timed.
  const MultiOutputPrediction direct = gp->Predict(pool_x.leftCols(200));
  const double mean_err = (direct.mean - pool.mean().topRows(200)).cwiseAbs().maxCoeff() /
                          direct.mean.cwiseAbs().maxCoeff();
  const double var_err = (direct.variance - pool.variance().topRows(200)).cwiseAbs().maxCoeff() /
                         direct.variance.cwiseAbs().maxCoeff();
  out.maxerr = std::max(mean_err, var_err);
  return out;
}

// Sum of p[0, n) in 32 independent lanes (vectorisable without reassociation).
template <typename T>
__attribute__((target_clones("avx2", "default"))) T StreamSum(const T* p, std::size_t n) {
  constexpr int kLanes = 32;
  T lanes[kLanes] = {};
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (int k = 0; k < kLanes; ++k) lanes[k] += p[i + k];
  for (; i < n; ++i) lanes[0] += p[i];
  T s = 0;
  for (T v : lanes) s += v;
  return s;
}

// The machine's read ceiling for the update: wall time (median of 5) to read `count` values
// of T once, contiguously, split over 2 threads, from a buffer as the pool allocates V
// (LargeBuffer: 2 MiB aligned, transparent huge pages advised). No update can read its V
// faster than this.
template <typename T>
double ReadCeilingSeconds(std::size_t count) {
  using Clock = std::chrono::steady_clock;
  LargeBuffer<T> buffer(count);
  T* p = buffer.get();
  for (std::size_t i = 0; i < count; ++i) p[i] = static_cast<T>(i % 7) * static_cast<T>(1e-3);
  std::vector<double> times;
  T sink = 0;
  for (int r = 0; r < 5; ++r) {
    T part[2] = {0, 0};
    const std::size_t half = count / 2;
    const auto t0 = Clock::now();
    std::thread other([&] { part[1] = StreamSum(p + half, count - half); });
    part[0] = StreamSum(p, half);
    other.join();
    times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    sink += part[0] + part[1];
  }
  if (!(sink >= 0)) std::printf("read ceiling: unexpected sum %g\n", static_cast<double>(sink));
  std::sort(times.begin(), times.end());
  return times[2];
}

// Same work as bench/gp_vs_sklearn does with scikit-learn, on its data: the update at N = n
// (float64 and float32 V), and the refit of the first n observations from theta, whose
// fitted log-hyperparameters go to DIR/theta_fit.bin (P x (D + 2)) for the script to score
// with scikit-learn's own marginal likelihood.
int RunCompare(const std::string& dir, int n, int m, int d, int p) {
  using Clock = std::chrono::steady_clock;
  const Eigen::MatrixXd X = ReadMatrix(dir + "/X.bin", n + 1, d).transpose();  // d x (N+1)
  const Eigen::MatrixXd Y = ReadMatrix(dir + "/Y.bin", n + 1, p);
  const Eigen::MatrixXd pool_x = ReadMatrix(dir + "/pool.bin", m, d).transpose();
  const Eigen::MatrixXd theta =
      ReadMatrix(dir + "/theta.bin", p, d + 2);  // log l.., log sf, log sn
  const UpdateTiming u64 = TimeUpdates(X, Y, theta, pool_x, n, PoolStorage::kFloat64);
  const UpdateTiming u32 = TimeUpdates(X, Y, theta, pool_x, n, PoolStorage::kFloat32);
  // What the update reads per step: every group's V, P x (n + 2) x m values at the median step.
  const std::size_t v_values = static_cast<std::size_t>(p) * (n + 2) * m;
  const double read64 = ReadCeilingSeconds<double>(v_values);
  const double read32 = ReadCeilingSeconds<float>(v_values);
  // Refit on exactly the n observations scikit-learn refits, from the same start, with
  // scipy's L-BFGS-B stopping rules as scikit-learn calls it: projected gradient (max norm)
  // <= 1e-5, relative decrease <= factr * eps = 1e7 * 2.2e-16.
  auto gp = CompareGp(X, Y, theta, n);
  HyperparameterFitOptions warm;
  warm.num_starts = 1;
  warm.gradient_tolerance = 1e-5;
  warm.relative_decrease = 1e7 * std::numeric_limits<double>::epsilon();
  auto t0 = Clock::now();
  const auto results = FitHyperparameters(*gp, warm);
  const double refit = std::chrono::duration<double>(Clock::now() - t0).count();
  int evals = 0;
  double nlml = 0.0;
  Eigen::MatrixXd fitted(p, d + 2);
  for (int o = 0; o < p; ++o) {
    evals += results[o].evaluations;
    nlml += results[o].nlml;
    fitted.row(o) = results[o].kernel.log_params().transpose();
  }
  WriteMatrix(dir + "/theta_fit.bin", fitted);
  std::printf(
      "cpp_rebuild_s: %.4f\ncpp_update_s: %.6f\ncpp_update_check_relerr: %.3g\n"
      "cpp_update_f32_s: %.6f\ncpp_update_f32_check_relerr: %.3g\n"
      "cpp_update_add_s: %.6f\ncpp_update_f32_add_s: %.6f\n"
      "cpp_read_ceiling_s: %.6f\ncpp_read_ceiling_f32_s: %.6f\n"
      "cpp_refit_s: %.4f\ncpp_refit_evaluations: %d\ncpp_refit_nlml_sum: %.6f\n",
      u64.rebuild_s, u64.update_s, u64.maxerr, u32.update_s, u32.maxerr, u64.add_s, u32.add_s,
      read64, read32, refit, evals, nlml);
  return 0;
}

}  // namespace
}  // namespace twincal::calib

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--rss=", 0) == 0) return twincal::calib::RunRss(a.substr(6));
    if (a.rfind("--compare=", 0) == 0 && i + 4 < argc) {
      return twincal::calib::RunCompare(a.substr(10), std::stoi(argv[i + 1]),
                                        std::stoi(argv[i + 2]), std::stoi(argv[i + 3]),
                                        std::stoi(argv[i + 4]));
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
