// SPDX-License-Identifier: MIT
// End-to-end tests of the twincal executable: shipped scenarios with a reduced budget, resume
// after kill -9, corrupt and foreign journals refused.
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>
#include <utility>
#include <vector>

#include "test_support.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::path(TWINCAL_BINARY_DIR) / "tests/app/tmp" / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}

std::string Scenario(const std::string& name) {
  return std::string(TWINCAL_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
}

struct Output {
  int code = -1;
  std::string text;
};

// Runs twincal with args (a shell-quoted string), stdout and stderr together.
Output Twincal(const std::string& args) {
  const std::string cmd = std::string(TWINCAL_EXE) + " " + args + " 2>&1";
  Output out;
  std::FILE* p = popen(cmd.c_str(), "r");
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out.text += buf;
  const int status = pclose(p);
  out.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

nlohmann::json Results(const fs::path& dir) {
  std::ifstream in(dir / "results.json");
  return nlohmann::json::parse(in);
}

// Final metrics without wall-clock times.
nlohmann::json FinalMetrics(const nlohmann::json& r) {
  nlohmann::json f = r["final"];
  f.erase("seconds");
  return f;
}

int JournalRows(const fs::path& path) {
  sqlite3* db = nullptr;
  int rows = -1;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_busy_timeout(db, 200);
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db, "SELECT COUNT(*) FROM measurements", -1, &st, nullptr) ==
            SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
      rows = sqlite3_column_int(st, 0);
    sqlite3_finalize(st);
  }
  sqlite3_close(db);
  return rows;
}

// Every journaled measurement as raw bytes, one string per row in index order: the command
// q, the reported pose, the position-only flag and both sigmas.
std::vector<std::string> JournalMeasurementBytes(const fs::path& path) {
  std::vector<std::string> rows;
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db,
                           "SELECT q, X_meas_tool, position_only, sigma_position, sigma_rotation "
                           "FROM measurements ORDER BY idx",
                           -1, &st, nullptr) == SQLITE_OK) {
      while (sqlite3_step(st) == SQLITE_ROW) {
        std::string row;
        for (int c = 0; c < 2; ++c)
          row.append(static_cast<const char*>(sqlite3_column_blob(st, c)),
                     sqlite3_column_bytes(st, c));
        row += std::to_string(sqlite3_column_int(st, 2));
        for (int c = 3; c < 5; ++c) {
          const double v = sqlite3_column_double(st, c);
          row.append(reinterpret_cast<const char*>(&v), sizeof v);
        }
        rows.push_back(row);
      }
    }
    sqlite3_finalize(st);
  }
  sqlite3_close(db);
  return rows;
}

std::string Bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// The small flags every end-to-end run uses.
const std::string kSmall = " --quiet --no-plots --pool-size 300 --test-size 20";

class ShippedScenarioTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedScenarioTest, RunsWithReducedBudget) {
  const fs::path dir = TempDir("scenario-" + GetParam());
  const Output o =
      Twincal("run " + Scenario(GetParam()) + " --out " + dir.string() + " --budget 4" + kSmall);
  if (o.code == 1 && o.text.find("has no Bullet twin") != std::string::npos)
    GTEST_SKIP() << "this build has no Bullet twin";
  ASSERT_EQ(o.code, 0) << o.text;
  const nlohmann::json r = Results(dir);
  EXPECT_EQ(r["final"]["num_measurements"], 4);
  EXPECT_EQ(JournalRows(dir / "journal.sqlite"), 4);
  EXPECT_TRUE(fs::exists(dir / "curve.csv"));
  EXPECT_TRUE(fs::exists(dir / "errors.csv"));
  EXPECT_TRUE(fs::exists(dir / "scenario.yaml"));
  EXPECT_GT(r["initial"]["position_rms"].get<double>(), 0.0);
  ASSERT_TRUE(r.contains("parametric_steps"));
  EXPECT_EQ(r["parametric_steps"]["failed"], 0) << r["parametric_steps"].dump();
}

INSTANTIATE_TEST_SUITE_P(Shipped, ShippedScenarioTest,
                         ::testing::Values("planar2r", "wam7", "oceanwaters6", "lander_tracker",
                                           "lander_ground", "lander_bending", "lander_backlash",
                                           "lander_payload"));

// planar2r.yaml with each (from, to) replacement made once, written with absolute paths to
// dir/name.yaml.
std::string PlanarScenarioWith(const fs::path& dir, const std::string& name,
                               const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string text = Bytes(Scenario("planar2r"));
  auto replace = [&](const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    if (at == std::string::npos) throw std::runtime_error("planar2r.yaml has no " + from);
    text.replace(at, from.size(), to);
  };
  replace("name: planar2r", "name: " + name);
  for (const auto& [from, to] : edits) replace(from, to);
  const std::string urdf = std::string(TWINCAL_SOURCE_DIR) + "/urdf/";
  for (size_t at; (at = text.find("../urdf/")) != std::string::npos;) text.replace(at, 8, urdf);
  fs::create_directories(dir);
  const fs::path path = dir / (name + ".yaml");
  std::ofstream(path) << text;
  return path.string();
}

// planar2r.yaml with the pool refined around its best candidates (calibrator.pool.refine).
std::string RefinedPlanarScenario(const fs::path& dir) {
  return PlanarScenarioWith(
      dir, "planar2r_refine",
      {{"pool: {size: 2000}",
        "pool: {size: 2000, refine: {centers: 4, per_center: 8, radius: 0.05}}"}});
}

// Runs `scenario` uninterrupted and again killed (SIGKILL) after a few journaled
// measurements then resumed; both must end with the same results.
void ExpectResumeAfterKillMatches(const std::string& scenario, const std::string& tag,
                                  nlohmann::json* full_results = nullptr) {
  constexpr int kBudget = 24;
  const std::string flags = " --budget " + std::to_string(kBudget) + kSmall;
  const fs::path full = TempDir("resume-full" + tag);
  ASSERT_EQ(Twincal("run " + scenario + " --out " + full.string() + flags).code, 0);

  const fs::path dir = TempDir("resume-killed" + tag);
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string out = dir.string();
    execl(TWINCAL_EXE, "twincal", "run", scenario.c_str(), "--out", out.c_str(), "--budget",
          std::to_string(kBudget).c_str(), "--quiet", "--no-plots", "--pool-size", "300",
          "--test-size", "20", static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it once the journal has some rows but before the end.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  int rows = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (fs::exists(dir / "journal.sqlite")) rows = JournalRows(dir / "journal.sqlite");
    if (rows >= 6) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status))
      << "the run ended before it could be killed (rows " << rows << ")";
  rows = JournalRows(dir / "journal.sqlite");
  ASSERT_GT(rows, 0);
  ASSERT_LT(rows, kBudget);
  EXPECT_FALSE(fs::exists(dir / "results.json"));

  const Output o = Twincal("run --resume " + dir.string() + " --quiet --no-plots");
  ASSERT_EQ(o.code, 0) << o.text;
  const nlohmann::json a = Results(full), b = Results(dir);
  if (full_results) *full_results = a;
  EXPECT_GT(b["journal"]["replayed"].get<int>(), 0);
  EXPECT_EQ(FinalMetrics(a), FinalMetrics(b))
      << "uninterrupted: " << a["final"].dump() << "\nresumed: " << b["final"].dump();
  EXPECT_EQ(a["pool"], b["pool"]);  // the same refinements, in the same rounds
  EXPECT_EQ(a["failed_poses"], b["failed_poses"]);  // the same poses skipped
  ASSERT_EQ(a["curve"].size(), b["curve"].size());
  for (size_t i = 0; i < a["curve"].size(); ++i) {
    EXPECT_EQ(a["curve"][i]["position_rms"], b["curve"][i]["position_rms"]) << i;
  }
  EXPECT_EQ(Bytes(full / "errors.csv"), Bytes(dir / "errors.csv"));
}

TEST(RunTest, ResumeAfterKillMatchesUninterruptedRun) {
  ExpectResumeAfterKillMatches(Scenario("planar2r"), "");
}

TEST(RunTest, ResumeAfterKillWithPoolRefinementMatchesUninterruptedRun) {
  const std::string scenario = RefinedPlanarScenario(TempDir("resume-refine-scenario"));
  nlohmann::json full;
  ExpectResumeAfterKillMatches(scenario, "-refine", &full);
  ASSERT_TRUE(full["pool"]["refine"]["enabled"].get<bool>());
  EXPECT_GT(full["pool"]["refine"]["added"].get<int>(), 0);  // the refinement did happen
}

// A twin whose bent links need 7 to 9 static sweeps, capped at 8 steps (simulation.max_steps):
// some poses do not settle. The run records and skips them (results.json failed_poses),
// still takes its budget, leaves the hold-out poses without a settled truth out of the score
// (test_set.truth_failed), and a run killed and resumed skips the same poses: bit-identical.
TEST(RunTest, UnsettledPosesAreSkippedAndResumeIdentically) {
  const std::string scenario = PlanarScenarioWith(
      TempDir("unsettled-scenario"), "planar2r_unsettled",
      {{"bounds: ../urdf/planar2r.bounds.yaml",
        "bounds: ../urdf/planar2r.bounds.yaml\n  bending: {stiffness: [2000, 2000]}"},
       {"seed: 1", "simulation: {max_steps: 8}\nseed: 1"}});
  nlohmann::json full;
  ExpectResumeAfterKillMatches(scenario, "-unsettled", &full);
  EXPECT_EQ(full["measurements"], 24);
  EXPECT_GT(full["failed_poses"]["failed"].get<int>(), 0) << full["failed_poses"].dump();
  EXPECT_THAT(full["failed_poses"]["last_failure"].get<std::string>(),
              HasSubstr("did not settle within 8 steps"));
  EXPECT_GT(full["test_set"]["truth_failed"].get<int>(), 0) << full["test_set"].dump();
  EXPECT_EQ(full["test_set"]["size"].get<int>() + full["test_set"]["truth_failed"].get<int>(),
            20 + 50);
}

// Hold-out scoring draws nothing from the measurement stream (issue 15 item 4): the same
// scenario with 5 and with 40 random test configurations gives the calibrator bit-identical
// measurements. With the Bullet twin, sensor noise is one sequential stream and backlash
// makes each pose depend on the previous command, so a truth taken from the measuring twin
// would shift both (checked: a truth taken from the measuring twin, or a hold-out set built
// with Measure, fails every row). The kinematic simulator draws from the twin's noise stream
// too but has no history; its truth (FK) draws nothing.
void ExpectTestSetSizeChangesNoMeasurement(const std::string& simulator) {
  constexpr int kBudget = 10;
  std::vector<std::pair<std::string, std::string>> edits = {
      {"sigma_position: 1.0e-5", "sigma_position: 1.0e-4"},
      {"line: {points: 50,", "line: {points: 5,"}};
  if (simulator == "bullet") {
    edits.push_back({"    bounds: ../urdf/planar2r.bounds.yaml\n",
                     "    bounds: ../urdf/planar2r.bounds.yaml\n  backlash:\n"
                     "    joints: [0.002, 0.001]\n"});
  } else {
    edits.push_back({"simulator: bullet", "simulator: " + simulator});
  }
  const std::string scenario = PlanarScenarioWith(TempDir("holdout-" + simulator + "-scenario"),
                                                  "planar2r_holdout_" + simulator, edits);
  std::vector<std::string> rows[2];
  const int test_sizes[2] = {5, 40};
  for (int k = 0; k < 2; ++k) {
    const fs::path dir = TempDir("holdout-" + simulator + "-" + std::to_string(test_sizes[k]));
    const Output o = Twincal("run " + scenario + " --out " + dir.string() + " --budget " +
                             std::to_string(kBudget) + " --quiet --no-plots --pool-size 200" +
                             " --test-size " + std::to_string(test_sizes[k]));
    if (o.code == 1 && o.text.find("has no Bullet twin") != std::string::npos)
      GTEST_SKIP() << "this build has no Bullet twin";
    ASSERT_EQ(o.code, 0) << o.text;
    rows[k] = JournalMeasurementBytes(dir / "journal.sqlite");
  }
  ASSERT_EQ(rows[0].size(), static_cast<size_t>(kBudget));
  ASSERT_EQ(rows[1].size(), rows[0].size());
  for (size_t i = 0; i < rows[0].size(); ++i)
    EXPECT_EQ(rows[0][i], rows[1][i]) << "measurement " << i << " differs";
}

TEST(RunTest, TestSetSizeChangesNoTwinMeasurement) {
  ExpectTestSetSizeChangesNoMeasurement("bullet");
}

TEST(RunTest, TestSetSizeChangesNoKinematicMeasurement) {
  ExpectTestSetSizeChangesNoMeasurement("kinematic");
}

TEST(RunTest, PoolRefinementWithoutAnAcquisitionIsRefused) {
  const std::string scenario = RefinedPlanarScenario(TempDir("refine-random"));
  const Output o = Twincal("run " + scenario + " --strategy random" + kSmall);
  EXPECT_EQ(o.code, 2) << o.text;
  EXPECT_THAT(o.text, HasSubstr("needs a strategy with an acquisition"));
}

TEST(RunTest, CorruptJournalIsRefusedAndNotOverwritten) {
  const fs::path dir = TempDir("corrupt");
  fs::create_directories(dir);
  fs::copy_file(Scenario("planar2r"), dir / "scenario.yaml");
  std::ofstream(dir / "journal.sqlite", std::ios::binary) << std::string(8192, '\x13');
  const std::string before = Bytes(dir / "journal.sqlite");
  const Output o = Twincal("run --resume " + dir.string() + " --quiet");
  EXPECT_EQ(o.code, 2) << o.text;
  EXPECT_THAT(o.text, HasSubstr("corrupt or foreign journal"));
  EXPECT_THAT(o.text, HasSubstr("left untouched"));
  EXPECT_EQ(Bytes(dir / "journal.sqlite"), before);
}

TEST(RunTest, JournalOfAnotherScenarioIsRefused) {
  const fs::path dir = TempDir("foreign");
  ASSERT_EQ(
      Twincal("run " + Scenario("planar2r") + " --out " + dir.string() + " --budget 2" + kSmall)
          .code,
      0);
  const std::string before = Bytes(dir / "journal.sqlite");
  const Output o =
      Twincal("run " + Scenario("lander_tracker") + " --resume " + dir.string() + " --quiet");
  EXPECT_EQ(o.code, 2) << o.text;
  EXPECT_THAT(o.text, HasSubstr("belongs to another run"));
  EXPECT_EQ(Bytes(dir / "journal.sqlite"), before);
}

TEST(RunTest, NewRunRefusesExistingJournal) {
  const fs::path dir = TempDir("exists");
  ASSERT_EQ(
      Twincal("run " + Scenario("planar2r") + " --out " + dir.string() + " --budget 2" + kSmall)
          .code,
      0);
  const Output o = Twincal("run " + Scenario("planar2r") + " --out " + dir.string() + kSmall);
  EXPECT_EQ(o.code, 2) << o.text;
  EXPECT_THAT(o.text, HasSubstr("a journal already exists"));
}

TEST(RunTest, ValidateReportsProblemsWithExitCode2) {
  const fs::path dir = TempDir("validate");
  fs::create_directories(dir);
  std::ofstream(dir / "bad.yaml") << "name: x\nrobot: {file: nope.urdf}\nbudget: abc\n";
  const Output o = Twincal("validate " + (dir / "bad.yaml").string());
  EXPECT_EQ(o.code, 2);
  EXPECT_THAT(o.text, HasSubstr("bad.yaml:2: robot.file: no such file"));
  EXPECT_THAT(o.text, HasSubstr("bad.yaml:3: budget: expected a positive number of "
                                "measurements, got \"abc\""));
  EXPECT_EQ(Twincal("validate " + Scenario("planar2r")).code, 0);
}

TEST(RunTest, SweepAndReport) {
  const fs::path dir = TempDir("sweep");
  const Output o = Twincal("sweep " + Scenario("planar2r") +
                           " --strategies gp-ucb,random "
                           "--seeds 2 --jobs 2 --budget 3 --no-plots --quiet --out " +
                           dir.string());
  ASSERT_EQ(o.code, 0) << o.text;
  std::ifstream in(dir / "sweep.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_EQ(s["strategies"]["gp-ucb"]["runs_ok"], 2);
  EXPECT_EQ(s["strategies"]["random"]["runs_ok"], 2);
  const Output r = Twincal("report " + dir.string() + " --no-plots");
  EXPECT_EQ(r.code, 0) << r.text;
  EXPECT_THAT(r.text, HasSubstr("gp-ucb"));
}

// A 2R log whose true arm has a1 = 1.05 m, a2 = 0.97 m and a joint-2 offset of 0.01 rad.
std::string PlanarLog(int rows) {
  std::ostringstream os;
  os.precision(17);
  os << "q1,q2,x,y,z,qw,qx,qy,qz\n";
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int k = 0; k < rows; ++k) {
    const double q1 = u(rng), q2 = u(rng), t2 = q1 + q2 + 0.01;
    const double x = 1.05 * std::cos(q1) + 0.97 * std::cos(t2);
    const double y = 1.05 * std::sin(q1) + 0.97 * std::sin(t2);
    os << q1 << "," << q2 << "," << x << "," << y << ",0," << std::cos(t2 / 2) << ",0,0,"
       << std::sin(t2 / 2) << "\n";
  }
  return os.str();
}

// `twincal calibrate --model hybrid` (plus `flags`) of a fresh 40-row PlanarLog in dir, the
// model written to dir / out.
Output CalibratePlanarLog(const fs::path& dir, const std::string& flags,
                          const std::string& out = "cal") {
  fs::create_directories(dir);
  std::ofstream(dir / "log.csv") << PlanarLog(40);
  return Twincal("calibrate --robot " + std::string(TWINCAL_SOURCE_DIR) +
                 "/urdf/planar2r.dh.yaml --data " + (dir / "log.csv").string() +
                 " --model hybrid " + flags + " --out " + (dir / out).string());
}

TEST(CalibrateCommandTest, OfflineHybridFitsAndPredictReadsTheModel) {
  constexpr double kFitRms = 1e-6;  // m: noise-free DH errors
  const fs::path dir = TempDir("calibrate");
  const Output out = CalibratePlanarLog(dir, "");
  ASSERT_EQ(out.code, 0) << out.text;
  const nlohmann::json j = nlohmann::json::parse(out.text);
  EXPECT_LT(j["fit_rms_position_m"].get<double>(), kFitRms);
  // The fit's outcome summary: every row used, the identification and the GP fits done.
  EXPECT_EQ(j["fit"]["rows"], 40) << j["fit"].dump();
  EXPECT_EQ(j["fit"]["parametric_steps"]["run"], 1);
  EXPECT_EQ(j["fit"]["parametric_steps"]["failed"], 0);
  EXPECT_GT(j["fit"]["hyperparameter_fits"]["run"].get<int>(), 0);
  EXPECT_EQ(j["fit"]["hyperparameter_fits"]["failed"], 0);
  EXPECT_THAT(j["fit"]["message"].get<std::string>(), HasSubstr("40 rows"));
  EXPECT_EQ(j["gp"]["coarse_rows"], 0) << j["gp"].dump();  // 40 rows < 3 x 300
  EXPECT_TRUE(fs::exists(dir / "cal/corrected.urdf"));
  const Output pred =
      Twincal("predict --model " + (dir / "cal/model.yaml").string() + " --q \"0.5 0.5\"");
  ASSERT_EQ(pred.code, 0) << pred.text;
  const nlohmann::json p = nlohmann::json::parse(pred.text);
  const double x = 1.05 * std::cos(0.5) + 0.97 * std::cos(1.01);
  EXPECT_NEAR(p["position"][0].get<double>(), x, 1e-4);
}

// --shared-kernel: one kernel for all six residual outputs of a pose log, recorded in the
// summary and in the model file (`shared: true`), which loads and predicts.
TEST(CalibrateCommandTest, SharedKernelIsOneKernelInTheModelFile) {
  constexpr double kFitRms = 1e-6;  // m: noise-free DH errors
  const fs::path dir = TempDir("calibrate_shared");
  const Output out = CalibratePlanarLog(dir, "--shared-kernel");
  ASSERT_EQ(out.code, 0) << out.text;
  const nlohmann::json j = nlohmann::json::parse(out.text);
  EXPECT_EQ(j["gp"]["approximation"], "exact") << j["gp"].dump();
  EXPECT_EQ(j["gp"]["shared_kernel"], true) << j["gp"].dump();
  EXPECT_LT(j["fit_rms_position_m"].get<double>(), kFitRms);
  EXPECT_THAT(Bytes(dir / "cal/model.yaml"), HasSubstr("shared: true"));
  const Output pred =
      Twincal("predict --model " + (dir / "cal/model.yaml").string() + " --q \"0.5 0.5\"");
  ASSERT_EQ(pred.code, 0) << pred.text;
  const nlohmann::json p = nlohmann::json::parse(pred.text);
  EXPECT_EQ(p["residual_stddev"].size(), 6u);
  const double x = 1.05 * std::cos(0.5) + 0.97 * std::cos(1.01);
  EXPECT_NEAR(p["position"][0].get<double>(), x, 1e-4);

  const Output per_output = CalibratePlanarLog(dir, "", "cal2");
  ASSERT_EQ(per_output.code, 0) << per_output.text;
  EXPECT_EQ(nlohmann::json::parse(per_output.text)["gp"]["shared_kernel"], false);
}

// --coarse-rows C: the hyperparameter starts run on C rows first when the fit has >= 3 C
// rows, and the summary says which C was used; a negative C is refused before any fit.
TEST(CalibrateCommandTest, CoarseRowsAreUsedFromThreeTimesTheirNumber) {
  const fs::path dir = TempDir("calibrate_coarse");
  const Output bad = CalibratePlanarLog(dir, "--coarse-rows -1", "cal3");
  EXPECT_EQ(bad.code, 2) << bad.text;
  EXPECT_THAT(bad.text, HasSubstr("--coarse-rows"));
  const Output coarse = CalibratePlanarLog(dir, "--coarse-rows 12");
  ASSERT_EQ(coarse.code, 0) << coarse.text;
  const nlohmann::json j = nlohmann::json::parse(coarse.text);
  EXPECT_EQ(j["gp"]["fit_rows"], 40) << j["gp"].dump();
  EXPECT_EQ(j["gp"]["coarse_rows"], 12) << j["gp"].dump();
  EXPECT_EQ(j["fit"]["hyperparameter_fits"]["failed"], 0);
  const Output too_many = CalibratePlanarLog(dir, "--coarse-rows 14", "cal2");  // 42 > 40
  ASSERT_EQ(too_many.code, 0) << too_many.text;
  EXPECT_EQ(nlohmann::json::parse(too_many.text)["gp"]["coarse_rows"], 0);
}

// predict --q - takes the lines waiting on stdin in batches (one batched GP prediction each):
// the answers equal one predict per configuration, in order, and a bad line still leaves
// every earlier answer printed before the error names its line.
TEST(CalibrateCommandTest, PredictFromStdinBatchesAndKeepsEarlierAnswers) {
  constexpr double kSamePrediction = 1e-12;  // m: batched and single GP prediction, rounding
  constexpr int kLines = 1200;               // more than one batch of 512
  const fs::path dir = TempDir("predict_batch");
  ASSERT_EQ(CalibratePlanarLog(dir, "").code, 0);
  const std::string model = (dir / "cal/model.yaml").string();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<std::string> qs;
  {
    std::ofstream in(dir / "q.txt");
    for (int k = 0; k < kLines; ++k) {
      qs.push_back(std::to_string(u(rng)) + " " + std::to_string(u(rng)));
      in << qs.back() << "\n";
      if (k == 600) in << "# a comment line\n\n";
    }
  }
  const Output all = Twincal("predict --model " + model + " --q - < " + (dir / "q.txt").string());
  ASSERT_EQ(all.code, 0) << all.text.substr(0, 500);
  std::istringstream lines(all.text);
  std::string line;
  int k = 0;
  for (; std::getline(lines, line); ++k) {
    ASSERT_LT(k, kLines);
    if (k % 397 != 0) continue;  // a few against one predict per configuration
    const Output one = Twincal("predict --model " + model + " --q \"" + qs[k] + "\"");
    ASSERT_EQ(one.code, 0) << one.text;
    const nlohmann::json a = nlohmann::json::parse(line), b = nlohmann::json::parse(one.text);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(a["position"][i].get<double>(), b["position"][i].get<double>(),
                  kSamePrediction)
          << "line " << k;
  }
  EXPECT_EQ(k, kLines);

  std::ofstream(dir / "bad.txt") << qs[0] << "\n" << qs[1] << "\n0.1 abc\n" << qs[2] << "\n";
  const Output bad = Twincal("predict --model " + model + " --q - < " + (dir / "bad.txt").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(std::count(bad.text.begin(), bad.text.end(), '\n'), 3) << bad.text;
  EXPECT_THAT(bad.text, HasSubstr("<stdin>:3: expected a joint value"));
}

TEST(CalibrateCommandTest, BadLogIsRefusedWithItsLine) {
  const fs::path dir = TempDir("calibrate_bad");
  fs::create_directories(dir);
  std::ofstream(dir / "log.csv") << PlanarLog(3) << "0.1,0.2,abc,0,0,1,0,0,0\n";
  const Output out = Twincal("calibrate --robot " + std::string(TWINCAL_SOURCE_DIR) +
                             "/urdf/planar2r.dh.yaml --data " + (dir / "log.csv").string());
  EXPECT_EQ(out.code, 2);
  EXPECT_THAT(out.text, HasSubstr("log.csv:5: column 'x': expected a finite number, got \"abc\""));
}

TEST(MeasureCommandTest, TwinMeasurementsAreBitIdenticalAcrossProcesses) {
  const fs::path dir = TempDir("measure_determinism");
  fs::create_directories(dir);
  std::ofstream(dir / "twin.yaml")
      << "encoder_offsets: {bound: 0.005}\n"
         "bending: [{link: \"*\", youngs_modulus: 7.0e10, second_moment: 2.0e-8}]\n"
         "backlash: [{joint: \"*\", width: 0.002}]\n"
         "payload: {mass: 1.0}\n"
         "sensor: {sigma_position: 1.0e-5, sigma_rotation: 1.0e-5}\n";
  std::ofstream(dir / "q.txt") << "0.1 0.5 -0.2 1.2 0.3 -0.4 0.5\n0 0.3 0 1.5 0 0.2 0\n"
                                  "-0.4 0.8 0.3 0.9 -0.2 0.6 0.1\n";
  const std::string args = "measure --robot " + std::string(TWINCAL_SOURCE_DIR) +
                           "/urdf/wam7.urdf --twin " + (dir / "twin.yaml").string() +
                           " --seed 7 --q - < " + (dir / "q.txt").string();
  const Output first = Twincal(args);
  const Output second = Twincal(args);
  ASSERT_EQ(first.code, 0) << first.text;
  EXPECT_EQ(std::count(first.text.begin(), first.text.end(), '\n'), 3);
  EXPECT_EQ(first.text, second.text);  // shortest round-trip doubles: equal text, equal bits
  const Output other_seed =
      Twincal("measure --robot " + std::string(TWINCAL_SOURCE_DIR) + "/urdf/wam7.urdf --twin " +
              (dir / "twin.yaml").string() + " --seed 8 --q - < " + (dir / "q.txt").string());
  EXPECT_NE(first.text, other_seed.text);
}

}  // namespace
}  // namespace twincal::app
