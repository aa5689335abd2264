// SPDX-License-Identifier: MIT
#include "progress.h"

#include <unistd.h>

#include <cmath>

namespace twincal::app {

Progress::Mode Progress::DetectMode(std::FILE* out, bool quiet) {
  if (quiet) return Mode::kQuiet;
  return isatty(fileno(out)) ? Mode::kLive : Mode::kPlain;
}

Progress::Progress(Mode mode, int budget, std::FILE* out, int plain_every)
    : mode_(mode), budget_(budget), out_(out), plain_every_(plain_every) {}

std::string Progress::Format(const calib::Metrics& m, int budget, double eta) {
  char buf[160];
  std::string eta_text = "--:--";
  if (std::isfinite(eta) && eta >= 0) {
    const long s = std::lround(eta);
    char t[32];
    std::snprintf(t, sizeof t, "%ld:%02ld", s / 60, s % 60);
    eta_text = t;
  }
  std::snprintf(buf, sizeof buf, "%d/%d  pos RMS %.4f mm  rot RMS %.4f mrad  ETA %s",
                m.num_measurements, budget, m.position_rms * 1e3, m.rotation_rms * 1e3,
                eta_text.c_str());
  return buf;
}

void Progress::Update(const calib::Metrics& m) {
  if (mode_ == Mode::kQuiet) return;
  const auto now = std::chrono::steady_clock::now();
  if (first_count_ < 0) {
    first_count_ = m.num_measurements;
    first_time_ = now;
  }
  double eta = NAN;
  const int done = m.num_measurements - first_count_;
  if (done > 0) {
    const double per = std::chrono::duration<double>(now - first_time_).count() / done;
    eta = per * (budget_ - m.num_measurements);
  }
  const std::string text = Format(m, budget_, eta);
  if (mode_ == Mode::kLive) {
    std::fprintf(out_, "\r\033[K%s", text.c_str());
    line_open_ = true;
  } else if (m.num_measurements - last_plain_ >= plain_every_ || m.num_measurements >= budget_) {
    std::fprintf(out_, "%s\n", text.c_str());
    last_plain_ = m.num_measurements;
  }
  std::fflush(out_);
}

void Progress::Note(const std::string& text) {
  if (mode_ == Mode::kQuiet) return;
  if (line_open_) std::fprintf(out_, "\r\033[K");
  std::fprintf(out_, "%s\n", text.c_str());
  line_open_ = false;
  std::fflush(out_);
}

void Progress::Finish() {
  if (line_open_) std::fprintf(out_, "\n");
  line_open_ = false;
  std::fflush(out_);
}

}  // namespace twincal::app
