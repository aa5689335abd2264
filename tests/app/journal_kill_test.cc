// SPDX-License-Identifier: MIT
// kill -9 inside journal creation (Journal::Create's fault points, TWINCAL_FAULT_JOURNAL_CREATE):
// after every kill either no journal exists and a new run into the same folder works, or a
// complete journal exists and --resume works; the finished run equals an uninterrupted one.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "journal.h"
#include "test_support.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;

constexpr int kFaultPoints = 7;   // FaultPoint(1..7) in journal.cc
constexpr int kRepetitions = 3;   // 21 kills in all
constexpr int kBudget = 6;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::path(TWINCAL_BINARY_DIR) / "tests/app/tmp" / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}

const std::string kScenario = std::string(TWINCAL_SOURCE_DIR) + "/scenarios/planar2r.yaml";

// Runs twincal with `args`; with fault > 0 the child has TWINCAL_FAULT_JOURNAL_CREATE=fault.
// Returns the wait status.
int RunTwincal(const std::vector<std::string>& args, int fault = 0) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (fault > 0) setenv("TWINCAL_FAULT_JOURNAL_CREATE", std::to_string(fault).c_str(), 1);
    std::vector<char*> argv = {const_cast<char*>("twincal")};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int null = ::open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    execv(TWINCAL_EXE, argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

std::vector<std::string> NewRun(const fs::path& dir) {
  return {"run", kScenario, "--out", dir.string(), "--budget", std::to_string(kBudget),
          "--quiet", "--no-plots", "--pool-size", "300", "--test-size", "20"};
}

nlohmann::json Results(const fs::path& dir) {
  std::ifstream in(dir / "results.json");
  return nlohmann::json::parse(in);
}

TEST(JournalKillTest, KillInsideCreationLosesNothing) {
  const fs::path ref = TempDir("kill-create-ref");
  ASSERT_EQ(RunTwincal(NewRun(ref)), 0);
  const nlohmann::json expected = Results(ref);
  int resumed = 0, restarted = 0;
  for (int rep = 0; rep < kRepetitions; ++rep) {
    for (int fault = 1; fault <= kFaultPoints; ++fault) {
      SCOPED_TRACE("fault point " + std::to_string(fault) + ", repetition " +
                   std::to_string(rep));
      const fs::path dir =
          TempDir("kill-create-" + std::to_string(fault) + "-" + std::to_string(rep));
      const int status = RunTwincal(NewRun(dir), fault);
      ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << status;
      const fs::path journal = dir / Journal::kFileName;
      if (fs::exists(journal)) {
        // A journal that exists is complete: its header reads, and --resume finishes it.
        EXPECT_NO_THROW(Journal::Inspect(journal.string()));
        ASSERT_EQ(RunTwincal({"run", "--resume", dir.string(), "--quiet", "--no-plots"}), 0);
        ++resumed;
      } else {
        ASSERT_EQ(RunTwincal(NewRun(dir)), 0);  // the folder is reusable for a new run
        ++restarted;
      }
      const JournalContents c = Journal::Inspect(journal.string());
      EXPECT_EQ(c.measurements.size(), static_cast<size_t>(kBudget));  // none lost or doubled
      const nlohmann::json got = Results(dir);
      EXPECT_EQ(got["final"]["position_rms"], expected["final"]["position_rms"]);
      EXPECT_EQ(got["curve"].size(), expected["curve"].size());
      for (const auto& e : fs::directory_iterator(dir))
        EXPECT_EQ(e.path().string().find(".creating"), std::string::npos) << e.path();
    }
  }
  // Points 1-4 die before the link (no journal), 5-7 after it (a complete one).
  EXPECT_EQ(restarted, 4 * kRepetitions);
  EXPECT_EQ(resumed, 3 * kRepetitions);
}

}  // namespace
}  // namespace twincal::app
