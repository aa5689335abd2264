// SPDX-License-Identifier: MIT
// Fuzzes the DH YAML robot loader: any input either loads or throws kinematics::ModelError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  try {
    twincal::kinematics::LoadDhYamlString(yaml, {}, TWINCAL_SOURCE_DIR "/urdf/fuzz.dh.yaml");
  } catch (const twincal::kinematics::ModelError&) {
  }
  return 0;
}
