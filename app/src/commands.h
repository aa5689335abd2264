// SPDX-License-Identifier: MIT
// The twincal subcommands. Each Register* adds its subcommand to the app and returns the
// function that runs it; exit codes: 0 done, 1 failure at run time, 2 bad input, 70 an
// internal error (kinematics::InternalError from TWINCAL_CHECK, check.h: a bug).
#pragma once

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

namespace twincal::app {

constexpr int kExitOk = 0;
constexpr int kExitRuntimeFailure = 1;
constexpr int kExitBadInput = 2;

using CommandRunner = std::function<int()>;

/// A decimal integer in [lo, hi] for a numeric flag. Stricter than CLI11's own conversion,
/// which reads "-1" as 2^64 - 1 for an unsigned option and an overflowing number as the
/// largest value: here an overflow, a sign on an unsigned range, hex, a fraction, "nan" and
/// "inf" are all refused, with the allowed range in the message.
inline CLI::Validator IntegerIn(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        errno = 0;
        char* end = nullptr;
        const long long v = std::strtoll(s.c_str(), &end, 10);
        const bool digits = !s.empty() && s.find_first_not_of("+-0123456789") == std::string::npos;
        if (!digits || end != s.c_str() + s.size() || errno == ERANGE || v < lo || v > hi)
          return "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                 "], got '" + s.substr(0, 40) + "'";
        return {};
      },
      "INT in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

/// Creates the output directory `dir` given by `flag` (and its parents); a bad input
/// (std::invalid_argument naming the flag, exit 2) when it exists as a file or cannot be made.
inline void CreateOutputDirectory(const std::string& flag, const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw std::invalid_argument(flag + ": " + dir + " exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec)
    throw std::invalid_argument(flag + ": cannot create the directory " + dir + ": " +
                                ec.message());
}

CommandRunner RegisterFk(CLI::App* app);
CommandRunner RegisterMeasure(CLI::App* app);
CommandRunner RegisterRun(CLI::App* app);
CommandRunner RegisterValidate(CLI::App* app);
CommandRunner RegisterSweep(CLI::App* app);
CommandRunner RegisterSweepTask(CLI::App* app);
CommandRunner RegisterReport(CLI::App* app);
CommandRunner RegisterCalibrate(CLI::App* app);
CommandRunner RegisterPredict(CLI::App* app);
CommandRunner RegisterSession(CLI::App* app);
CommandRunner RegisterAsk(CLI::App* app);
CommandRunner RegisterTell(CLI::App* app);

}  // namespace twincal::app
