// SPDX-License-Identifier: MIT
// Shared helpers of the accuracy regression tests: run the twincal executable on a scenario
// for a list of seeds (reduced budget, pool and test set on the command line) and collect the
// final hold-out position RMS of each run from its results.json.
#pragma once

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace twincal::regression {

namespace fs = std::filesystem;

struct RunSpec {
  std::string scenario;  // path relative to the source tree
  std::string strategy = "gp-ucb";
  int budget = 0;     // 0: the scenario's
  int pool_size = 0;  // 0: the scenario's
  int test_size = 0;  // 0: the scenario's
};

// The strategy under test. TWINCAL_REGRESSION_STRATEGY replaces GP-UCB (only GP-UCB) so that
// one can show the thresholds catch a regression, e.g. TWINCAL_REGRESSION_STRATEGY=random.
inline std::string StrategyUnderTest(const std::string& s) {
  const char* env = std::getenv("TWINCAL_REGRESSION_STRATEGY");
  if (s == "gp-ucb" && env != nullptr && *env != '\0') return env;
  return s;
}

// The executable under test: TWINCAL_REGRESSION_EXE overrides the one built with the tests
// (e.g. a build with a deliberately broken kernel, to show a threshold is crossed).
inline std::string Executable() {
  const char* env = std::getenv("TWINCAL_REGRESSION_EXE");
  return env != nullptr && *env != '\0' ? std::string(env) : std::string(TWINCAL_EXE);
}

inline fs::path RunDir(const std::string& tag, const std::string& strategy, int seed) {
  return fs::path(TWINCAL_BINARY_DIR) / "tests/regression/tmp" / tag /
         (strategy + "-seed" + std::to_string(seed));
}

// Final hold-out position RMS (m) of one run; fails the test (returns a negative value) when
// the run does not complete.
inline double FinalPositionRms(const std::string& tag, const RunSpec& spec, int seed) {
  const std::string strategy = StrategyUnderTest(spec.strategy);
  const fs::path dir = RunDir(tag, strategy, seed);
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  std::string cmd = Executable() + " run '" + TWINCAL_SOURCE_DIR + "/" +
                    spec.scenario + "' --out '" + dir.string() + "' --quiet --no-plots" +
                    " --seed " + std::to_string(seed) + " --strategy " + strategy;
  if (spec.budget > 0) cmd += " --budget " + std::to_string(spec.budget);
  if (spec.pool_size > 0) cmd += " --pool-size " + std::to_string(spec.pool_size);
  if (spec.test_size > 0) cmd += " --test-size " + std::to_string(spec.test_size);
  cmd += " 2>&1";
  std::string text;
  std::FILE* p = popen(cmd.c_str(), "r");
  char buf[512];
  while (p != nullptr && std::fgets(buf, sizeof buf, p)) text += buf;
  const int status = p != nullptr ? pclose(p) : -1;
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  EXPECT_EQ(code, 0) << cmd << "\n" << text;
  if (code != 0) return -1.0;
  std::ifstream in(dir / "results.json");
  const nlohmann::json r = nlohmann::json::parse(in);
  const double rms = r.at("final").at("position_rms").get<double>();
  std::cout << "  " << spec.scenario << " " << strategy << " seed " << seed
            << ": hold-out position RMS " << rms * 1e3 << " mm (initial "
            << r.at("initial").at("position_rms").get<double>() * 1e3 << " mm)\n";
  return rms;
}

inline std::vector<double> FinalPositionRms(const std::string& tag, const RunSpec& spec,
                                            const std::vector<int>& seeds) {
  std::vector<double> out;
  for (int s : seeds) out.push_back(FinalPositionRms(tag, spec, s));
  return out;
}

inline double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  if (n == 0) return 0.0;
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Prints and checks the median and the worst of per-seed hold-out position RMS values (m).
inline void ExpectMedianAndWorst(const std::vector<double>& v, double max_median,
                                 double max_worst) {
  const double med = Median(v);
  const double worst = *std::max_element(v.begin(), v.end());
  std::cout << "median " << med * 1e6 << " um, worst " << worst * 1e6 << " um\n";
  EXPECT_LE(med, max_median) << "median hold-out position RMS (m)";
  EXPECT_LE(worst, max_worst) << "worst seed's hold-out position RMS (m)";
}

}  // namespace twincal::regression
