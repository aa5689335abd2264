// SPDX-License-Identifier: MIT
// The progress display of a run: one live line on a terminal (rewritten in place), plain
// lines otherwise (one per `plain_every` measurements and the last), nothing when quiet.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

#include "twincal/calib/calibrator.h"

namespace twincal::app {

class Progress {
 public:
  enum class Mode { kLive, kPlain, kQuiet };
  /// kLive when `out` is a terminal, kPlain otherwise, kQuiet when quiet.
  static Mode DetectMode(std::FILE* out, bool quiet);

  Progress(Mode mode, int budget, std::FILE* out = stderr, int plain_every = 10);
  /// After each scored iteration.
  void Update(const calib::Metrics& m);
  /// A message that must not be garbled by the live line.
  void Note(const std::string& text);
  /// Ends the live line.
  void Finish();

  /// "12/30  pos RMS 1.234 mm  rot RMS 0.456 mrad  ETA 0:45": the line's text.
  static std::string Format(const calib::Metrics& m, int budget, double eta_seconds);

 private:
  Mode mode_;
  int budget_;
  std::FILE* out_;
  int plain_every_;
  int last_plain_ = 0;
  bool line_open_ = false;
  int first_count_ = -1;
  std::chrono::steady_clock::time_point first_time_;
};

}  // namespace twincal::app
