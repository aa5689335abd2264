// SPDX-License-Identifier: MIT
#include "journal.h"

#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "version.h"

namespace twincal::app {
namespace {

constexpr const char* kFormat = "twincal-journal-1";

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

JournalError Refuse(const std::string& path, const std::string& why) {
  return JournalError(path + ": " + why + "; the journal is left untouched");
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
    : db_(o.db_), insert_(o.insert_), path_(std::move(o.path_)), size_(o.size_) {
  o.db_ = nullptr;
  o.insert_ = nullptr;
}

Journal::~Journal() {
  if (insert_) sqlite3_finalize(insert_);
  if (db_) sqlite3_close(db_);
}

Journal Journal::Create(const std::string& path, const JournalIdentity& identity,
                        const std::string& scenario_name, const std::string& scenario_text,
                        const std::string& scenario_path) {
  if (std::filesystem::exists(path))
    throw Refuse(path,
                 "a journal already exists (resume it with --resume, or choose another "
                 "--out)");
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string msg = SqliteMessage(db);
    sqlite3_close(db);
    throw std::runtime_error(path + ": cannot create the journal: " + msg);
  }
  try {
    Exec(db, "PRAGMA journal_mode=WAL", path);
    Exec(db, "PRAGMA synchronous=FULL", path);
    Exec(db,
         "BEGIN; CREATE TABLE header (key TEXT PRIMARY KEY, value TEXT NOT NULL);"
         "CREATE TABLE measurements (idx INTEGER PRIMARY KEY, q BLOB NOT NULL, X_meas_tool BLOB "
         "NOT NULL, position_only INTEGER NOT NULL, sigma_position REAL NOT NULL, sigma_rotation "
         "REAL NOT NULL);",
         path);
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
    Exec(db, "COMMIT", path);
  } catch (...) {
    sqlite3_close(db);
    throw;
  }
  return Journal(db, path, 0);
}

JournalContents Journal::Inspect(const std::string& path) {
  if (!std::filesystem::exists(path)) throw JournalError(path + ": no journal here");
  Db d;
  if (sqlite3_open_v2(path.c_str(), &d.db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
    throw Refuse(path, "cannot open the journal read-only: " + SqliteMessage(d.db));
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
    std::string format;
    while (sqlite3_step(st) == SQLITE_ROW) {
      const std::string k = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
      const auto* vt = sqlite3_column_text(st, 1);
      const std::string v = vt ? reinterpret_cast<const char*>(vt) : "";
      if (k == "format")
        format = v;
      else if (k == "scenario_hash")
        out.identity.scenario_hash = v;
      else if (k == "seed")
        out.identity.seed = std::stoull(v);
      else if (k == "budget")
        out.identity.budget = std::stoi(v);
      else if (k == "strategy")
        out.identity.strategy = v;
      else if (k == "pool_size")
        out.identity.pool_size = std::stoi(v);
      else if (k == "test_size")
        out.identity.test_size = std::stoi(v);
      else if (k == "scenario_name")
        out.scenario_name = v;
      else if (k == "scenario_text")
        out.scenario_text = v;
      else if (k == "scenario_path")
        out.scenario_path = v;
    }
    sqlite3_finalize(st);
    if (format != kFormat) throw fail("format '" + format + "', expected '" + kFormat + "'");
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
      out.measurements.push_back(std::move(m));
      ++expected;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) throw fail(SqliteMessage(d.db));
  }
  return out;
}

Journal Journal::Resume(const std::string& path, const JournalIdentity& identity,
                        std::vector<calib::Measurement>* recorded) {
  JournalContents c = Inspect(path);
  if (c.identity.Key() != identity.Key())
    throw Refuse(path, "the journal belongs to another run (" + c.identity.Key() +
                           "), not to this one (" + identity.Key() + ")");
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    const std::string msg = SqliteMessage(db);
    sqlite3_close(db);
    throw std::runtime_error(path + ": cannot open the journal for appending: " + msg);
  }
  Exec(db, "PRAGMA journal_mode=WAL", path);
  Exec(db, "PRAGMA synchronous=FULL", path);
  const int n = static_cast<int>(c.measurements.size());
  if (recorded) *recorded = std::move(c.measurements);
  return Journal(db, path, n);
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
