// SPDX-License-Identifier: MIT
#include "journal.h"

#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "test_support.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::path(TWINCAL_BINARY_DIR) / "tests/app/tmp" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

JournalIdentity Id() {
  JournalIdentity id;
  id.scenario_hash = "0123456789abcdef";
  id.seed = 3;
  id.budget = 10;
  id.strategy = "gp-ucb";
  return id;
}

calib::Measurement M(int k) {
  calib::Measurement m;
  m.q = Eigen::Vector3d(0.1 * k, 1.0 / 3.0, -k * M_PI);
  m.X_meas_tool = Eigen::AngleAxisd(0.3 + k, Eigen::Vector3d(1, 2, 3).normalized()) *
                  Eigen::Translation3d(1e-7 * k, 2.0 / 7.0, 3.0);
  m.sigma_position = 1e-5;
  m.position_only = k % 2;
  return m;
}

std::string Bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

TEST(JournalTest, RoundTripIsBitwise) {
  const fs::path path = TempDir("roundtrip") / Journal::kFileName;
  {
    Journal j = Journal::Create(path.string(), Id(), "t", "name: t\n");
    for (int k = 0; k < 5; ++k) j.Append(k, M(k));
  }
  std::vector<calib::Measurement> got;
  Journal j = Journal::Resume(path.string(), Id(), &got);
  ASSERT_EQ(got.size(), 5u);
  EXPECT_EQ(j.size(), 5);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(got[k].q, M(k).q);
    EXPECT_EQ(got[k].X_meas_tool.matrix(), M(k).X_meas_tool.matrix());
    EXPECT_EQ(got[k].position_only, M(k).position_only);
    EXPECT_EQ(got[k].sigma_position, M(k).sigma_position);
  }
  j.Append(5, M(5));
  EXPECT_EQ(Journal::Inspect(path.string()).measurements.size(), 6u);
  EXPECT_EQ(Journal::Inspect(path.string()).scenario_text, "name: t\n");
}

TEST(JournalTest, CreateRefusesExistingFile) {
  const fs::path path = TempDir("exists") / Journal::kFileName;
  std::ofstream(path) << "something";
  try {
    Journal::Create(path.string(), Id(), "t", "");
    FAIL() << "expected JournalError";
  } catch (const JournalError& e) {
    EXPECT_THAT(e.what(), HasSubstr("a journal already exists"));
  }
  EXPECT_EQ(Bytes(path), "something");
}

TEST(JournalTest, CorruptJournalRefusedAndUntouched) {
  const fs::path path = TempDir("corrupt") / Journal::kFileName;
  std::ofstream(path, std::ios::binary) << std::string(4096, '\x5a');
  const std::string before = Bytes(path);
  try {
    std::vector<calib::Measurement> got;
    Journal::Resume(path.string(), Id(), &got);
    FAIL() << "expected JournalError";
  } catch (const JournalError& e) {
    EXPECT_THAT(e.what(), HasSubstr("corrupt or foreign journal"));
    EXPECT_THAT(e.what(), HasSubstr("left untouched"));
  }
  EXPECT_EQ(Bytes(path), before);
}

TEST(JournalTest, TruncatedJournalRefused) {
  const fs::path dir = TempDir("truncated");
  const fs::path path = dir / Journal::kFileName;
  {
    Journal j = Journal::Create(path.string(), Id(), "t", std::string(20000, 'x'));
    for (int k = 0; k < 50; ++k) j.Append(k, M(k));
  }
  // Checkpointed into the main file; now cut it in half.
  fs::remove(dir / "journal.sqlite-wal");
  fs::remove(dir / "journal.sqlite-shm");
  fs::resize_file(path, fs::file_size(path) / 2);
  const std::string before = Bytes(path);
  EXPECT_THROW(Journal::Inspect(path.string()), JournalError);
  EXPECT_EQ(Bytes(path), before);
}

TEST(JournalTest, ForeignJournalRefused) {
  const fs::path path = TempDir("foreign") / Journal::kFileName;
  { Journal j = Journal::Create(path.string(), Id(), "t", ""); }
  JournalIdentity other = Id();
  other.seed = 4;
  try {
    Journal::Resume(path.string(), other, nullptr);
    FAIL() << "expected JournalError";
  } catch (const JournalError& e) {
    EXPECT_THAT(e.what(), HasSubstr("belongs to another run"));
    EXPECT_THAT(e.what(), HasSubstr("seed 3"));
  }
}

void ExecSql(const fs::path& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sql;
  sqlite3_close(db);
}

std::string InspectError(const fs::path& path) {
  try {
    Journal::Inspect(path.string());
  } catch (const JournalError& e) {
    return e.what();
  }
  return "no error";
}

TEST(JournalTest, BadHeaderIntegerNamesTheField) {
  const fs::path path = TempDir("header-abc") / Journal::kFileName;
  { Journal j = Journal::Create(path.string(), Id(), "t", ""); }
  ExecSql(path, "UPDATE header SET value = 'abc' WHERE key = 'budget'");
  EXPECT_THAT(InspectError(path),
              HasSubstr("header field budget: expected an integer in [1, 1000000], got 'abc'"));
  ExecSql(path, "UPDATE header SET value = '99999999999' WHERE key = 'budget'");
  EXPECT_THAT(InspectError(path), HasSubstr("header field budget"));
}

TEST(JournalTest, NonFiniteRowIsCorruptNotForeign) {
  const fs::path path = TempDir("nan-row") / Journal::kFileName;
  {
    Journal j = Journal::Create(path.string(), Id(), "t", "");
    calib::Measurement m = M(0);
    m.X_meas_tool.translation().x() = std::numeric_limits<double>::quiet_NaN();
    j.Append(0, m);
  }
  EXPECT_THAT(InspectError(path), HasSubstr("measurement row 0: a non-finite or negative value"));
}

TEST(JournalTest, RowWhoseRotationIsNotARotationIsRefused) {
  const fs::path path = TempDir("zero-rotation") / Journal::kFileName;
  {
    Journal j = Journal::Create(path.string(), Id(), "t", "");
    j.Append(0, M(0));
    calib::Measurement m = M(1);
    m.X_meas_tool.linear().setZero();  // finite, but no rotation (a damaged or edited row)
    j.Append(1, m);
  }
  EXPECT_THAT(InspectError(path), HasSubstr("measurement row 1: the measured pose's rotation"));
}

TEST(JournalTest, CreateLeavesNoTemporary) {
  const fs::path dir = TempDir("no-temporary");
  { Journal j = Journal::Create((dir / Journal::kFileName).string(), Id(), "t", ""); }
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename());
  for (const auto& n : names) EXPECT_EQ(n.find(".creating"), std::string::npos) << n;
  EXPECT_NO_THROW(Journal::Inspect((dir / Journal::kFileName).string()));
}

}  // namespace
}  // namespace twincal::app

namespace twincal::app {
namespace {

// Failed poses round-trip bitwise with their place among the measurements; a journal written
// before the failed_poses table existed reads as having none, and resuming it adds the table.
TEST(JournalTest, FailedPosesRoundTripAndOldJournalsHaveNone) {
  const fs::path path = TempDir("failed-poses") / Journal::kFileName;
  {
    Journal j = Journal::Create(path.string(), Id(), "t", "name: t\n");
    j.Append(0, M(0));
    j.AppendFailure({1, M(7).q, "the arm did not settle"});
    j.AppendFailure({1, M(8).q, "again"});
    j.Append(1, M(1));
  }
  std::vector<calib::Measurement> got;
  std::vector<calib::FailedPose> failed;
  {
    Journal j = Journal::Resume(path.string(), Id(), &got, &failed);
    ASSERT_EQ(failed.size(), 2u);
    EXPECT_EQ(failed[0].after, 1);
    EXPECT_EQ(failed[0].q, M(7).q);
    EXPECT_EQ(failed[1].message, "again");
    j.AppendFailure({2, M(9).q, "third"});
  }
  EXPECT_EQ(Journal::Inspect(path.string()).failed_poses.size(), 3u);
  ExecSql(path, "DROP TABLE failed_poses");
  EXPECT_TRUE(Journal::Inspect(path.string()).failed_poses.empty());
  {
    Journal j = Journal::Resume(path.string(), Id(), &got, &failed);
    EXPECT_TRUE(failed.empty());
    j.AppendFailure({2, M(9).q, "after the upgrade"});
  }
  EXPECT_EQ(Journal::Inspect(path.string()).failed_poses.size(), 1u);
  // A failure placed after more measurements than the journal has is refused.
  ExecSql(path, "UPDATE failed_poses SET after = 5");
  EXPECT_THAT(InspectError(path), HasSubstr("bad failed pose row 0"));
}

}  // namespace
}  // namespace twincal::app
