// SPDX-License-Identifier: MIT
// The twincal subcommands. Each Register* adds its subcommand to the app and returns the
// function that runs it; exit codes: 0 done, 1 failure at run time, 2 bad input.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace twincal::app {

constexpr int kExitOk = 0;
constexpr int kExitRuntimeFailure = 1;
constexpr int kExitBadInput = 2;

using CommandRunner = std::function<int()>;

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
