// SPDX-License-Identifier: MIT
#include "session_journal.h"

#include <cstring>
#include <map>
#include <string>

namespace twincal::app {
namespace {

// One statement or script; throws std::runtime_error naming the journal.
void Exec(sqlite3* db, const std::string& sql, const std::string& path) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : sqlite3_errmsg(db);
    sqlite3_free(err);
    throw std::runtime_error(path + ": journal: " + sql.substr(0, 40) + ": " + msg);
  }
}

// A prepared statement that finalises itself.
struct Statement {
  sqlite3_stmt* st = nullptr;
  Statement(sqlite3* db, const char* sql, const std::string& path) {
    if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK)
      throw JournalError(path + ": journal: session tables: " + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(st); }
};

// Rolls back an explicit transaction unless Commit was reached.
struct Transaction {
  sqlite3* db;
  const std::string& path;
  bool done = false;
  Transaction(sqlite3* d, const std::string& p) : db(d), path(p) {
    Exec(db, "BEGIN IMMEDIATE", path);
  }
  void Commit() {
    Exec(db, "COMMIT", path);
    done = true;
  }
  ~Transaction() {
    if (!done) sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
  }
};

}  // namespace

SessionJournal::SessionJournal(Journal* journal) : journal_(journal) {
  Exec(journal_->handle(),
       "CREATE TABLE IF NOT EXISTS asks (round INTEGER NOT NULL, slot INTEGER NOT NULL, after "
       "INTEGER NOT NULL, requested INTEGER NOT NULL, candidate INTEGER NOT NULL, q BLOB NOT "
       "NULL, PRIMARY KEY (round, slot));"
       "CREATE TABLE IF NOT EXISTS tells (idx INTEGER PRIMARY KEY, round INTEGER NOT NULL, "
       "slot INTEGER NOT NULL);",
       journal_->path());
}

void SessionJournal::Load(std::vector<AskedRound>* rounds, std::vector<TellRow>* tells) const {
  const std::string& path = journal_->path();
  sqlite3* db = journal_->handle();
  auto bad = [&](const std::string& what) {
    return JournalError(path + ": corrupt session journal (" + what +
                        "); the journal is left untouched");
  };
  rounds->clear();
  tells->clear();
  {
    Statement s(db,
                "SELECT round, slot, after, requested, candidate, q FROM asks ORDER BY round, "
                "slot",
                path);
    while (sqlite3_step(s.st) == SQLITE_ROW) {
      const int round = sqlite3_column_int(s.st, 0);
      const int slot = sqlite3_column_int(s.st, 1);
      if (rounds->empty() || rounds->back().round != round) {
        if (slot != 0 || (!rounds->empty() && round <= rounds->back().round))
          throw bad("asked round " + std::to_string(round) + " does not start at slot 0");
        AskedRound r;
        r.round = round;
        r.after = sqlite3_column_int(s.st, 2);
        r.requested = sqlite3_column_int(s.st, 3);
        rounds->push_back(r);
      } else if (slot != static_cast<int>(rounds->back().poses.size())) {
        throw bad("asked round " + std::to_string(round) + " skips a slot");
      }
      calib::PendingPose p;
      p.round = round;
      p.slot = slot;
      p.candidate = sqlite3_column_int(s.st, 4);
      const int bytes = sqlite3_column_bytes(s.st, 5);
      if (bytes <= 0 || bytes % 8 != 0) throw bad("asked pose with a bad q");
      p.q.resize(bytes / 8);
      std::memcpy(p.q.data(), sqlite3_column_blob(s.st, 5), bytes);
      rounds->back().poses.push_back(std::move(p));
    }
  }
  {
    Statement s(db, "SELECT idx, round, slot FROM tells ORDER BY idx", path);
    while (sqlite3_step(s.st) == SQLITE_ROW) {
      if (sqlite3_column_int(s.st, 0) != static_cast<int>(tells->size()))
        throw bad("tell rows not contiguous");
      tells->push_back({sqlite3_column_int(s.st, 1), sqlite3_column_int(s.st, 2)});
    }
  }
  if (static_cast<int>(tells->size()) != journal_->size())
    throw bad(std::to_string(journal_->size()) + " measurements but " +
              std::to_string(tells->size()) + " tell rows");
}

void SessionJournal::RecordAsk(const AskedRound& round) {
  const std::string& path = journal_->path();
  sqlite3* db = journal_->handle();
  Transaction tx(db, path);
  Statement s(db,
              "INSERT INTO asks (round, slot, after, requested, candidate, q) VALUES (?1, ?2, "
              "?3, ?4, ?5, ?6)",
              path);
  for (const calib::PendingPose& p : round.poses) {
    sqlite3_reset(s.st);
    sqlite3_bind_int(s.st, 1, round.round);
    sqlite3_bind_int(s.st, 2, p.slot);
    sqlite3_bind_int(s.st, 3, round.after);
    sqlite3_bind_int(s.st, 4, round.requested);
    sqlite3_bind_int(s.st, 5, p.candidate);
    sqlite3_bind_blob(s.st, 6, p.q.data(), static_cast<int>(p.q.size() * sizeof(double)),
                      SQLITE_TRANSIENT);
    if (sqlite3_step(s.st) != SQLITE_DONE)
      throw std::runtime_error(path + ": journal: cannot record asked round " +
                               std::to_string(round.round) + ": " + sqlite3_errmsg(db));
  }
  tx.Commit();
}

void SessionJournal::RecordTell(int index, const calib::Measurement& m, const TellRow& tell) {
  const std::string& path = journal_->path();
  sqlite3* db = journal_->handle();
  Transaction tx(db, path);
  journal_->Append(index, m);  // inside the transaction: committed with the tell row
  Statement s(db, "INSERT INTO tells (idx, round, slot) VALUES (?1, ?2, ?3)", path);
  sqlite3_bind_int(s.st, 1, index);
  sqlite3_bind_int(s.st, 2, tell.round);
  sqlite3_bind_int(s.st, 3, tell.slot);
  if (sqlite3_step(s.st) != SQLITE_DONE)
    throw std::runtime_error(path + ": journal: cannot record tell " + std::to_string(index) +
                             ": " + sqlite3_errmsg(db));
  tx.Commit();
}

}  // namespace twincal::app
