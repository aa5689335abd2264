// SPDX-License-Identifier: MIT
// twincal: robot-arm kinematic calibration with a digital twin. Entry point.
#include <iostream>
#include <map>

#include "commands.h"
#include "twincal/kinematics/check.h"
#include "twincal/kinematics/error.h"

int main(int argc, char** argv) {
  using namespace twincal::app;
  CLI::App app{
      "twincal: robot-arm kinematic calibration (Bullet digital twin + Gaussian processes).\n"
      "Exit codes: 0 done, 1 failure at run time, 2 bad input, 70 internal error (a bug)."};
  app.require_subcommand(1);
  std::map<CLI::App*, CommandRunner> runners;
  auto add = [&](CommandRunner (*reg)(CLI::App*)) {
    const size_t before = app.get_subcommands({}).size();
    CommandRunner r = reg(&app);
    runners[app.get_subcommands({}).at(before)] = std::move(r);
  };
  add(&RegisterFk);
  add(&RegisterMeasure);
  add(&RegisterRun);
  add(&RegisterValidate);
  add(&RegisterSweep);
  add(&RegisterSweepTask);
  add(&RegisterReport);
  add(&RegisterCalibrate);
  add(&RegisterPredict);
  add(&RegisterSession);
  add(&RegisterAsk);
  add(&RegisterTell);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  try {
    for (auto* sub : app.get_subcommands()) return runners.at(sub)();
  } catch (const twincal::kinematics::InternalError& e) {
    std::cerr << "twincal: " << e.what() << "\n";
    return twincal::kinematics::kExitInternalError;
  } catch (const twincal::kinematics::ModelError& e) {
    std::cerr << "twincal: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "twincal: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "twincal: failure: " << e.what() << "\n";
    return kExitRuntimeFailure;
  }
  return kExitOk;
}
