// SPDX-License-Identifier: MIT
#include "journal.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>

#include "run_limits.h"
#include "version.h"

namespace twincal::app {
namespace {

// How long a journal connection waits for another connection's lock (a run being read by
// `session status` or a test, a resume racing a reader) before SQLITE_BUSY is an error (ms).
constexpr int kBusyTimeoutMs = 10000;

constexpr const char* kFormat = "twincal-journal-1";

// Added after the format's first journals: created when missing (Resume), read as empty when
// absent (Inspect).
constexpr const char* kFailedPosesTable =
    "CREATE TABLE IF NOT EXISTS failed_poses (idx INTEGER PRIMARY KEY, after INTEGER NOT NULL, "
    "q BLOB NOT NULL, message TEXT NOT NULL)";

std::string SqliteMessage(sqlite3* db) { return db ? sqlite3_errmsg(db) : "out of memory"; }

void Exec(sqlite3* db, const std::string& sql, const std::string& path) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : SqliteMessage(db);
    sqlite3_free(err);
    throw std::runtime_error(path + ": journal: " + sql.substr(0, 40) + ": " + msg);
  }
}

std::vector<double> PoseToDoubles(const Eigen::Isometry3d& X) {
  std::vector<double> v(12);
  for (int i = 0; i < 3; ++i) v[i] = X.translation()[i];
  const Eigen::Matrix3d R = X.linear();
  std::memcpy(v.data() + 3, R.data(), 9 * sizeof(double));
  return v;
}

Eigen::Isometry3d DoublesToPose(const double* v) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  Eigen::Matrix3d R;
  std::memcpy(R.data(), v + 3, 9 * sizeof(double));
  X.linear() = R;
  return X;
}

struct Db {
  sqlite3* db = nullptr;
  ~Db() {
    if (db) sqlite3_close(db);
  }
};

// fsync of a directory, so that a rename or link in it survives a power loss (best effort).
void SyncDirectory(const std::string& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// How far from orthonormal a journaled rotation may be (the journal stores the exact doubles
// of a rotation matrix, so only a damaged or hand-edited row is off by more).
constexpr double kRotationTolerance = 1e-9;

JournalError Refuse(const std::string& path, const std::string& why) {
  return JournalError(path + ": " + why + "; the journal is left untouched");
}

// The failed_poses rows (none when the table is absent), checked like measurement rows.
void ReadFailedPoses(sqlite3* db, const std::string& path, JournalContents* out) {
  auto fail = [&](const std::string& what) {
    return Refuse(path, "corrupt or foreign journal (" + what + ")");
  };
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db,
                         "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = "
                         "'failed_poses'",
                         -1, &st, nullptr) != SQLITE_OK)
    throw fail(SqliteMessage(db));
  const bool present = sqlite3_step(st) == SQLITE_ROW && sqlite3_column_int(st, 0) > 0;
  sqlite3_finalize(st);
  if (!present) return;
  if (sqlite3_prepare_v2(db, "SELECT idx, after, q, message FROM failed_poses ORDER BY idx", -1,
                         &st, nullptr) != SQLITE_OK)
    throw fail("failed_poses: " + SqliteMessage(db));
  const int n = static_cast<int>(out->measurements.size());
  int expected = 0, rc;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    calib::FailedPose f;
    const int idx = sqlite3_column_int(st, 0);
    f.after = sqlite3_column_int(st, 1);
    const int qbytes = sqlite3_column_bytes(st, 2);
    const int q_size = n > 0 ? static_cast<int>(out->measurements[0].q.size()) : qbytes / 8;
    const int previous = out->failed_poses.empty() ? 0 : out->failed_poses.back().after;
    if (idx != expected || qbytes == 0 || qbytes != 8 * q_size || f.after < previous ||
        f.after > n) {
      sqlite3_finalize(st);
      throw fail("bad failed pose row " + std::to_string(idx));
    }
    f.q.resize(q_size);
    std::memcpy(f.q.data(), sqlite3_column_blob(st, 2), qbytes);
    const auto* text = sqlite3_column_text(st, 3);
    f.message = text ? reinterpret_cast<const char*>(text) : "";
    if (!f.q.allFinite()) {
      sqlite3_finalize(st);
      throw fail("failed pose row " + std::to_string(idx) + ": a non-finite joint value");
    }
    out->failed_poses.push_back(std::move(f));
    ++expected;
  }
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE) throw fail(SqliteMessage(db));
}

}  // namespace

std::string JournalIdentity::Key() const {
  return "scenario " + scenario_hash + ", seed " + std::to_string(seed) + ", budget " +
         std::to_string(budget) + ", strategy " + strategy + ", pool " + std::to_string(pool_size) +
         ", test set " + std::to_string(test_size);
}

Journal::Journal(sqlite3* db, std::string path, int size)
    : db_(db), path_(std::move(path)), size_(size) {
  const char* sql =
      "INSERT INTO measurements (idx, q, X_meas_tool, position_only, sigma_position, "
      "sigma_rotation) VALUES (?1, ?2, ?3, ?4, ?5, ?6)";
  if (sqlite3_prepare_v2(db_, sql, -1, &insert_, nullptr) != SQLITE_OK) {
    const std::string msg = SqliteMessage(db_);
    sqlite3_close(db_);
    db_ = nullptr;
    throw std::runtime_error(path_ + ": journal: " + msg);
  }
}

Journal::Journal(Journal&& o) noexcept
    : db_(o.db_), insert_(o.insert_), path_(std::move(o.path_)), size_(o.size_),
      failures_(o.failures_) {
  o.db_ = nullptr;
  o.insert_ = nullptr;
}

Journal::~Journal() {
  if (insert_) sqlite3_finalize(insert_);
  if (db_) sqlite3_close(db_);
}

// Test hook for kill -9 durability (tests/app/journal_kill_test.cc): with
// TWINCAL_FAULT_JOURNAL_CREATE=N in the environment, the process kills itself (SIGKILL) at
// step N of Create. Off (a no-op) when the variable is unset.
static void FaultPoint(int step) {
  static const int kill_at = [] {
    const char* v = std::getenv("TWINCAL_FAULT_JOURNAL_CREATE");
    return v ? std::atoi(v) : 0;
  }();
  if (kill_at == step) ::raise(SIGKILL);
}

Journal Journal::Create(const std::string& path, const JournalIdentity& identity,
                        const std::string& scenario_name, const std::string& scenario_text,
                        const std::string& scenario_path) {
  namespace fs = std::filesystem;
  std::error_code exists_ec;
  if (fs::exists(path, exists_ec))
    throw Refuse(path,
                 "a journal already exists (resume it with --resume, or choose another "
                 "--out)");
  // Atomic creation: the schema and the header are built in one transaction under a
  // temporary name, synced, then linked to `path` (link fails if `path` appeared meanwhile:
  // never clobbered). A kill at any moment leaves either no journal (a new run works) or a
  // complete one with its header (--resume works); a stale temporary is replaced.
  const std::string tmp = path + ".creating";
  std::error_code ec;
  fs::remove(tmp, ec);
  fs::remove(tmp + "-journal", ec);
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(tmp.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string msg = SqliteMessage(db);
    sqlite3_close(db);
    throw std::runtime_error(path + ": cannot create the journal: " + msg);
  }
  FaultPoint(1);
  try {
    Exec(db, "PRAGMA synchronous=FULL", path);
    Exec(db,
         "BEGIN; CREATE TABLE header (key TEXT PRIMARY KEY, value TEXT NOT NULL);"
         "CREATE TABLE measurements (idx INTEGER PRIMARY KEY, q BLOB NOT NULL, X_meas_tool BLOB "
         "NOT NULL, position_only INTEGER NOT NULL, sigma_position REAL NOT NULL, sigma_rotation "
         "REAL NOT NULL);" +
             std::string(kFailedPosesTable) + ";",
         path);
    FaultPoint(2);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, "INSERT INTO header (key, value) VALUES (?1, ?2)", -1, &st, nullptr);
    const std::time_t now = std::time(nullptr);
    char when[32];
    std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    const std::pair<std::string, std::string> rows[] = {
        {"format", kFormat},
        {"identity", identity.Key()},
        {"scenario_hash", identity.scenario_hash},
        {"seed", std::to_string(identity.seed)},
        {"budget", std::to_string(identity.budget)},
        {"strategy", identity.strategy},
        {"pool_size", std::to_string(identity.pool_size)},
        {"test_size", std::to_string(identity.test_size)},
        {"scenario_name", scenario_name},
        {"scenario_text", scenario_text},
        {"scenario_path", scenario_path},
        {"twincal_version", kTwincalVersion},
        {"created", when}};
    for (const auto& [k, v] : rows) {
      sqlite3_bind_text(st, 1, k.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(st, 2, v.c_str(), -1, SQLITE_TRANSIENT);
      if (sqlite3_step(st) != SQLITE_DONE) {
        sqlite3_finalize(st);
        throw std::runtime_error(path + ": journal header: " + SqliteMessage(db));
      }
      sqlite3_reset(st);
    }
    sqlite3_finalize(st);
    FaultPoint(3);
    Exec(db, "COMMIT", path);
    FaultPoint(4);
  } catch (...) {
    sqlite3_close(db);
    fs::remove(tmp, ec);
    throw;
  }
  sqlite3_close(db);  // rollback journal mode, synchronous=FULL: the file is on disk
  if (::link(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    fs::remove(tmp, ec);
    if (err == EEXIST)
      throw Refuse(path, "a journal already exists (another run created it meanwhile)");
    throw std::runtime_error(path + ": cannot create the journal: " + std::strerror(err));
  }
  FaultPoint(5);
  fs::remove(tmp, ec);
  SyncDirectory(fs::path(path).parent_path().string());
  FaultPoint(6);
  db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    const std::string msg = SqliteMessage(db);
    sqlite3_close(db);
    throw std::runtime_error(path + ": cannot open the new journal: " + msg);
  }
  sqlite3_busy_timeout(db, kBusyTimeoutMs);  // a reader (status, report) may hold a lock
  try {
    Exec(db, "PRAGMA journal_mode=WAL", path);
    Exec(db, "PRAGMA synchronous=FULL", path);
  } catch (...) {
    sqlite3_close(db);
    throw;
  }
  FaultPoint(7);
  return Journal(db, path, 0);
}

JournalContents Journal::Inspect(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw JournalError(path + ": no journal here");
  if (::access(path.c_str(), R_OK) != 0)
    throw Refuse(path, std::string("cannot read the journal: ") + std::strerror(errno));
  Db d;
  if (sqlite3_open_v2(path.c_str(), &d.db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
    throw Refuse(path, "cannot open the journal read-only: " + SqliteMessage(d.db));
  sqlite3_busy_timeout(d.db, kBusyTimeoutMs);
  auto fail = [&](const std::string& what) {
    return Refuse(path, "corrupt or foreign journal (" + what + ")");
  };
  // Integrity first: a damaged file must be refused before anything reads it.
  {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(d.db, "PRAGMA quick_check", -1, &st, nullptr) != SQLITE_OK)
      throw fail(SqliteMessage(d.db));
    std::string verdict;
    while (sqlite3_step(st) == SQLITE_ROW) {
      const auto* t = sqlite3_column_text(st, 0);
      verdict += t ? reinterpret_cast<const char*>(t) : "";
    }
    const int rc = sqlite3_finalize(st);
    if (rc != SQLITE_OK) throw fail(SqliteMessage(d.db));
    if (verdict != "ok") throw fail("integrity check: " + verdict.substr(0, 200));
  }
  JournalContents out;
  {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(d.db, "SELECT key, value FROM header", -1, &st, nullptr) != SQLITE_OK)
      throw fail("no header table: " + SqliteMessage(d.db));
    std::map<std::string, std::string> header;
    while (sqlite3_step(st) == SQLITE_ROW) {
      const auto* kt = sqlite3_column_text(st, 0);
      const auto* vt = sqlite3_column_text(st, 1);
      header[kt ? reinterpret_cast<const char*>(kt) : ""] =
          vt ? reinterpret_cast<const char*>(vt) : "";
    }
    sqlite3_finalize(st);
    const std::string format = header["format"];
    if (format != kFormat) throw fail("format '" + format + "', expected '" + kFormat + "'");
    // A header integer inside [lo, hi], or the journal is refused naming the field.
    auto integer = [&](const std::string& key, long long lo, long long hi) {
      const std::string& v = header[key];
      errno = 0;
      char* end = nullptr;
      const long long x = std::strtoll(v.c_str(), &end, 10);
      if (v.empty() || end != v.c_str() + v.size() || errno == ERANGE || x < lo || x > hi) {
        throw fail("header field " + key + ": expected an integer in [" + std::to_string(lo) +
                   ", " + std::to_string(hi) + "], got '" + v.substr(0, 40) + "'");
      }
      return x;
    };
    out.identity.scenario_hash = header["scenario_hash"];
    out.identity.seed = static_cast<std::uint64_t>(integer("seed", 1, kMaxSeed));
    out.identity.budget = static_cast<int>(integer("budget", 1, kMaxBudget));
    out.identity.strategy = header["strategy"];
    out.identity.pool_size = static_cast<int>(integer("pool_size", 0, kMaxPoolSize));
    out.identity.test_size = static_cast<int>(integer("test_size", 0, kMaxTestSize));
    out.scenario_name = header["scenario_name"];
    out.scenario_text = header["scenario_text"];
    out.scenario_path = header["scenario_path"];
  }
  {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(d.db,
                           "SELECT idx, q, X_meas_tool, position_only, sigma_position, "
                           "sigma_rotation FROM measurements ORDER BY idx",
                           -1, &st, nullptr) != SQLITE_OK)
      throw fail("no measurements table: " + SqliteMessage(d.db));
    int expected = 0;
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
      const int idx = sqlite3_column_int(st, 0);
      const int qbytes = sqlite3_column_bytes(st, 1);
      const int xbytes = sqlite3_column_bytes(st, 2);
      if (idx != expected || qbytes % 8 != 0 || qbytes == 0 || xbytes != 12 * 8) {
        sqlite3_finalize(st);
        throw fail("bad measurement row " + std::to_string(idx));
      }
      calib::Measurement m;
      m.q.resize(qbytes / 8);
      std::memcpy(m.q.data(), sqlite3_column_blob(st, 1), qbytes);
      m.X_meas_tool = DoublesToPose(static_cast<const double*>(sqlite3_column_blob(st, 2)));
      m.position_only = sqlite3_column_int(st, 3) != 0;
      m.sigma_position = sqlite3_column_double(st, 4);
      m.sigma_rotation = sqlite3_column_double(st, 5);
      const bool same_size = out.measurements.empty() || out.measurements[0].q.size() == m.q.size();
      const Eigen::Matrix3d R = m.X_meas_tool.linear();
      if (m.X_meas_tool.matrix().allFinite() &&
          ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() >
               kRotationTolerance ||
           R.determinant() < 0)) {
        sqlite3_finalize(st);
        throw fail("measurement row " + std::to_string(idx) +
                   ": the measured pose's rotation is not a rotation matrix");
      }
      if (!m.q.allFinite() || !m.X_meas_tool.matrix().allFinite() ||
          !std::isfinite(m.sigma_position) || !std::isfinite(m.sigma_rotation) ||
          m.sigma_position < 0 || m.sigma_rotation < 0 || !same_size) {
        sqlite3_finalize(st);
        throw fail("measurement row " + std::to_string(idx) +
                   (same_size ? ": a non-finite or negative value"
                              : ": a joint vector of another size than row 0"));
      }
      out.measurements.push_back(std::move(m));
      ++expected;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) throw fail(SqliteMessage(d.db));
  }
  ReadFailedPoses(d.db, path, &out);
  return out;
}

Journal Journal::Resume(const std::string& path, const JournalIdentity& identity,
                        std::vector<calib::Measurement>* recorded,
                        std::vector<calib::FailedPose>* failed) {
  // A journal that cannot be appended to is read-only, not corrupt: say so first.
  for (const std::string& p : {path, std::filesystem::path(path).parent_path().string()}) {
    if (::access(p.empty() ? "." : p.c_str(), W_OK) != 0)
      throw Refuse(path, "the journal is read-only (" + (p == path ? p : "its folder " + p) + ": " +
                             std::strerror(errno) + "); make it writable to resume");
  }
  JournalContents c = Inspect(path);
  {
    // A creation killed after the link leaves its temporary behind: the journal is complete.
    std::error_code ec;
    std::filesystem::remove(path + ".creating", ec);
  }
  if (c.identity.Key() != identity.Key())
    throw Refuse(path, "the journal belongs to another run (" + c.identity.Key() +
                           "), not to this one (" + identity.Key() + ")");
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    const std::string msg = SqliteMessage(db);
    sqlite3_close(db);
    throw std::runtime_error(path + ": cannot open the journal for appending: " + msg);
  }
  sqlite3_busy_timeout(db, kBusyTimeoutMs);  // a reader (status, report) may hold a lock
  Exec(db, "PRAGMA journal_mode=WAL", path);
  Exec(db, "PRAGMA synchronous=FULL", path);
  Exec(db, kFailedPosesTable, path);  // a journal from before the table
  const int n = static_cast<int>(c.measurements.size());
  Journal j(db, path, n);
  j.failures_ = static_cast<int>(c.failed_poses.size());
  if (recorded) *recorded = std::move(c.measurements);
  if (failed) *failed = std::move(c.failed_poses);
  return j;
}

void Journal::Append(int index, const calib::Measurement& m) {
  if (index != size_)
    throw std::logic_error(path_ + ": journal: measurement " + std::to_string(index) +
                           " appended after " + std::to_string(size_) + " rows");
  const std::vector<double> pose = PoseToDoubles(m.X_meas_tool);
  sqlite3_reset(insert_);
  sqlite3_bind_int(insert_, 1, index);
  sqlite3_bind_blob(insert_, 2, m.q.data(), static_cast<int>(m.q.size() * sizeof(double)),
                    SQLITE_TRANSIENT);
  sqlite3_bind_blob(insert_, 3, pose.data(), static_cast<int>(pose.size() * sizeof(double)),
                    SQLITE_TRANSIENT);
  sqlite3_bind_int(insert_, 4, m.position_only ? 1 : 0);
  sqlite3_bind_double(insert_, 5, m.sigma_position);
  sqlite3_bind_double(insert_, 6, m.sigma_rotation);
  // Autocommit: one durable transaction per row (synchronous=FULL syncs the WAL).
  if (sqlite3_step(insert_) != SQLITE_DONE)
    throw std::runtime_error(path_ + ": journal: cannot append measurement " +
                             std::to_string(index) + ": " + SqliteMessage(db_));
  ++size_;
}

}  // namespace twincal::app

namespace twincal::app {

void Journal::AppendFailure(const calib::FailedPose& f) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db_,
                         "INSERT INTO failed_poses (idx, after, q, message) VALUES (?1, ?2, ?3, "
                         "?4)",
                         -1, &st, nullptr) != SQLITE_OK)
    throw std::runtime_error(path_ + ": journal: " + SqliteMessage(db_));
  sqlite3_bind_int(st, 1, failures_);
  sqlite3_bind_int(st, 2, f.after);
  sqlite3_bind_blob(st, 3, f.q.data(), static_cast<int>(f.q.size() * sizeof(double)),
                    SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 4, f.message.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(st);
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE)
    throw std::runtime_error(path_ + ": journal: cannot append failed pose " +
                             std::to_string(failures_) + ": " + SqliteMessage(db_));
  ++failures_;
}

}  // namespace twincal::app
