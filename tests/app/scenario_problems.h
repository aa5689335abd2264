// SPDX-License-Identifier: MIT
// The scenario tests' reader: the problems LoadScenarioString finds in a text (relative
// paths against urdf/).
#pragma once

#include <string>
#include <vector>

#include "scenario.h"

namespace twincal::app {

inline const std::string kUrdfDir = std::string(TWINCAL_SOURCE_DIR) + "/urdf";

/// Every problem of the scenario `text` read as "s.yaml", in file order; none: empty.
inline std::vector<std::string> Problems(const std::string& text) {
  try {
    LoadScenarioString(text, "s.yaml", kUrdfDir);
  } catch (const ScenarioError& e) {
    return e.problems();
  }
  return {};
}

}  // namespace twincal::app
