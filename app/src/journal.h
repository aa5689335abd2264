// SPDX-License-Identifier: MIT
// The measurement journal: a SQLite database in the run directory that every measurement
// reaches durably (WAL, synchronous=FULL, one transaction each) before the model uses it, so
// that a run killed at any moment can be resumed with the same result.
//
// Tables:
//   header(key TEXT PRIMARY KEY, value TEXT): format, identity (hash of the scenario text,
//     seed, budget), scenario name, twincal version, creation time, the scenario text itself;
//   measurements(idx INTEGER PRIMARY KEY, q BLOB, X_meas_tool BLOB, position_only INTEGER,
//     sigma_position REAL, sigma_rotation REAL): q as n native doubles, the pose as 12
//     doubles (translation, then the rotation matrix column-major): bitwise round trips;
//   failed_poses(idx INTEGER PRIMARY KEY, after INTEGER, q BLOB, message TEXT): the poses
//     that could not be measured (calib::FailedPose; `after` measurements had been taken),
//     in the order they happened, so that a resumed run skips them again identically.
//     Journals written before this table existed read as having none.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "twincal/calib/calibrator.h"
#include "twincal/calib/measurement.h"

namespace twincal::app {

/// A journal that cannot be used: corrupt, from another scenario, or already present.
/// Derives from invalid_argument: bad input, exit code 2.
class JournalError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// What a run is: a journal only resumes the run it was created for.
struct JournalIdentity {
  std::string scenario_hash;  ///< HashHex(scenario text)
  std::uint64_t seed = 0;
  int budget = 0;
  std::string strategy;
  int pool_size = 0;
  int test_size = 0;
  /// One string for comparisons and messages.
  std::string Key() const;
};

/// What Inspect finds in a journal (read-only).
struct JournalContents {
  JournalIdentity identity;
  std::string scenario_name;
  std::string scenario_text;
  std::string scenario_path;  ///< the scenario file the run was started from (absolute)
  std::vector<calib::Measurement> measurements;
  std::vector<calib::FailedPose> failed_poses;  ///< in order; `after` never decreases
};

class Journal {
 public:
  static constexpr const char* kFileName = "journal.sqlite";

  /// Creates a new journal at path; refuses (JournalError) if the file already exists.
  static Journal Create(const std::string& path, const JournalIdentity& identity,
                        const std::string& scenario_name, const std::string& scenario_text,
                        const std::string& scenario_path = "");
  /// Opens the journal read-only and checks it: integrity, format, contiguous rows.
  /// Throws JournalError naming the file and the problem; never writes.
  static JournalContents Inspect(const std::string& path);
  /// Inspects (read-only), checks that it belongs to `identity`, then opens it for appending.
  /// `recorded` receives the measurements already journaled, in order; `failed` (may be
  /// null) the failed poses.
  static Journal Resume(const std::string& path, const JournalIdentity& identity,
                        std::vector<calib::Measurement>* recorded,
                        std::vector<calib::FailedPose>* failed = nullptr);

  Journal(Journal&& other) noexcept;
  Journal& operator=(Journal&&) = delete;
  Journal(const Journal&) = delete;
  ~Journal();

  /// Appends measurement `index` (0-based, must be the next one) and commits it durably.
  /// Throws std::runtime_error on an I/O failure.
  void Append(int index, const calib::Measurement& m);
  /// Appends a pose that could not be measured (after the size() measurements so far) and
  /// commits it durably. Throws std::runtime_error on an I/O failure.
  void AppendFailure(const calib::FailedPose& f);
  int size() const { return size_; }
  /// The open database, for tables kept beside the measurements (session_journal.h), which
  /// may share a transaction with Append.
  sqlite3* handle() const { return db_; }
  const std::string& path() const { return path_; }

 private:
  Journal(sqlite3* db, std::string path, int size);
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  std::string path_;
  int size_ = 0;
  int failures_ = 0;  // failed_poses rows
};

}  // namespace twincal::app
