// SPDX-License-Identifier: MIT
// Recorded measurements as CSV, so that the same calibrator runs offline on a real arm's log.
//
// Format (also in docs/calibration.md, "Files"): a header line naming the columns, then one measurement
// per line, comma-separated, '#' lines ignored:
//   q1,...,qn,x,y,z,qw,qx,qy,qz[,sigma_position,sigma_rotation]   full pose
//   q1,...,qn,x,y,z[,sigma_position]                               position only
// q in rad (m for prismatic joints), x y z in m in the measurement frame, the quaternion
// (Hamilton, w first) of the tool orientation in that frame (normalised on reading; its norm
// must be within 1e-3 of 1), sigmas in m and rad.
#pragma once

#include <string>
#include <vector>

#include "twincal/calib/measurement.h"

namespace twincal::calib {

/// Reads a measurement CSV for a robot with `num_joints` joints. Throws
/// kinematics::ModelError("file:line: column 'name': what was expected") on a missing
/// column, a non-numeric or non-finite value, a wrong column count or a bad quaternion.
std::vector<Measurement> LoadMeasurementsCsv(const std::string& path, int num_joints);
std::vector<Measurement> ParseMeasurementsCsv(const std::string& text, int num_joints,
                                              const std::string& source_name);

/// Writes measurements in the same format (full pose unless all are position-only).
std::string FormatMeasurementsCsv(const std::vector<Measurement>& measurements);

}  // namespace twincal::calib
