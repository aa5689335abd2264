// SPDX-License-Identifier: MIT
// Fuzzes the URDF loader: any input either loads or throws kinematics::ModelError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "twincal/kinematics/error.h"
#include "twincal/kinematics/robot_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    twincal::kinematics::LoadUrdfString(xml, {}, "fuzz.urdf", TWINCAL_SOURCE_DIR "/urdf");
  } catch (const twincal::kinematics::ModelError&) {
  }
  return 0;
}
