// SPDX-License-Identifier: MIT
// twincal validate: parse and check a scenario, reporting every problem at once.
#include <iostream>
#include <memory>

#include "commands.h"
#include "scenario.h"
#include "twincal/calib/calibrator.h"

namespace twincal::app {

CommandRunner RegisterValidate(CLI::App* app) {
  auto path = std::make_shared<std::string>();
  CLI::App* cmd = app->add_subcommand(
      "validate",
      "Check a scenario file: every problem is printed as FILE:LINE: FIELD: message; exit "
      "code 0 when valid, 2 otherwise");
  cmd->add_option("scenario", *path, "Scenario YAML file (docs/scenarios.md)")->required();
  return [path]() {
    try {
      const Scenario s = LoadScenario(*path);
      std::cout << *path << ": valid: scenario '" << s.name << "', robot " << s.robot_file
                << ", simulator " << s.simulator << ", model "
                << calib::ToString(s.calibrator.model) << ", strategy " << s.strategy.name
                << ", budget " << s.calibrator.budget << ", seed " << s.seed << "\n";
      return kExitOk;
    } catch (const ScenarioError& e) {
      for (const auto& p : e.problems()) std::cerr << p << "\n";
      std::cerr << e.problems().size() << (e.problems().size() == 1 ? " problem" : " problems")
                << " in " << *path << "\n";
      return kExitBadInput;
    }
  };
}

}  // namespace twincal::app
