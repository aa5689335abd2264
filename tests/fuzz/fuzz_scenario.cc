// SPDX-License-Identifier: MIT
// Fuzzes the scenario parser (without loading the robot, which fuzz_urdf and fuzz_dh_yaml
// cover): any input either parses or throws ScenarioError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    twincal::app::LoadScenarioString(text, "fuzz.yaml", TWINCAL_SOURCE_DIR "/scenarios",
                                     /*check_robot=*/false);
  } catch (const twincal::app::ScenarioError&) {
  }
  return 0;
}
