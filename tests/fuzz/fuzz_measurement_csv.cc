// SPDX-License-Identifier: MIT
// Fuzzes the measurement CSV reader: the first byte picks the joint count (1..8), the rest
// is the file; any input either parses or throws kinematics::ModelError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "twincal/calib/measurement_csv.h"
#include "twincal/kinematics/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int joints = 1 + data[0] % 8;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    twincal::calib::ParseMeasurementsCsv(text, joints, "fuzz.csv");
  } catch (const twincal::kinematics::ModelError&) {
  }
  return 0;
}
