// SPDX-License-Identifier: MIT
// What an ask/tell session keeps beside the measurements in its journal (journal.h), so that
// every `twincal ask` and `twincal tell` can rebuild the session exactly:
//   asks(round INTEGER, slot INTEGER, after INTEGER, requested INTEGER, candidate INTEGER,
//        q BLOB, PRIMARY KEY (round, slot)): the poses each round asked for, `after`
//        measurements into the session, with the count that was requested;
//   tells(idx INTEGER PRIMARY KEY, round INTEGER, slot INTEGER): for each measurement, the
//        asked pose it answers (slot -1: unplanned).
// A round's rows are one transaction; a measurement and its tell row are one transaction.
#pragma once

#include <vector>

#include "journal.h"
#include "twincal/calib/active_session.h"

namespace twincal::app {

struct AskedRound {
  int round = 0;
  int after = 0;      ///< measurements told before it was asked
  int requested = 0;  ///< the count asked for (<= 0: the batch size)
  std::vector<calib::PendingPose> poses;
};

struct TellRow {
  int round = 0;
  int slot = -1;  ///< -1: unplanned
};

class SessionJournal {
 public:
  /// Adds the session tables to `journal` if they are missing (idempotent).
  explicit SessionJournal(Journal* journal);

  /// Reads the asked rounds (by round) and the tell rows (one per measurement, in order).
  /// Throws JournalError naming the file when they do not fit the measurements.
  void Load(std::vector<AskedRound>* rounds, std::vector<TellRow>* tells) const;

  /// Records a round durably (one transaction).
  void RecordAsk(const AskedRound& round);
  /// Appends measurement `index` and its tell row in one durable transaction.
  void RecordTell(int index, const calib::Measurement& m, const TellRow& tell);

 private:
  Journal* journal_;
};

}  // namespace twincal::app
