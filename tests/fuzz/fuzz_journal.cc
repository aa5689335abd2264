// SPDX-License-Identifier: MIT
// Fuzzes the journal reader (Journal::Inspect, what --resume reads first): the input is
// written as a journal file; it either reads or throws JournalError.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "journal.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/twincal_fuzz_journal_" + std::to_string(::getpid()) +
                                  ".sqlite";
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) std::remove((path + suffix).c_str());
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    twincal::app::Journal::Inspect(path);
  } catch (const twincal::app::JournalError&) {
  }
  return 0;
}
