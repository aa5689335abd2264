// SPDX-License-Identifier: MIT
// What `twincal tell` reads: measurements as JSON lines, or the measurement CSV of
// docs/calibration.md (calib/measurement_csv.h), told to a session.
//
// A JSON line (one object per line, '#' lines and blank lines ignored):
//   {"q": [q1, ..., qn],                 joint values (rad, m for prismatic joints)
//    "position": [x, y, z],              m, measurement frame
//    "quaternion_wxyz": [w, x, y, z],    unit (norm within 1e-3 of 1, normalised), or
//    "rotation": [r11, r12, ..., r33],   the rotation matrix, row-major (orthonormal within
//                                        1e-6, det +1); one of the two for a pose sensor,
//                                        optional for a position-only one
//    "sigma_position": s, "sigma_rotation": s,   optional (m, rad); default: the scenario's
//    "unplanned": true}                  optional: a pose the session did not ask for
// or, for a pending pose the arm could not measure (unreachable, the tracker lost the marker,
// the arm did not settle):
//   {"q": [q1, ..., qn], "failed": "why"}    a non-empty message of at most 500 characters
// Every value is checked (finite numbers, sizes); errors name the source and the line.
#pragma once

#include <string>
#include <vector>

#include "scenario.h"
#include "twincal/calib/measurement.h"

namespace twincal::app {

struct ToldMeasurement {
  calib::Measurement m;
  bool unplanned = false;
  /// Non-empty: the pose at m.q could not be measured, and why (m holds only q).
  std::string failed;
  int line = 0;  ///< line number in the input (1-based)
};

/// Parses JSON lines (first significant character '{') or CSV. Sensor type, default sigmas
/// from `scenario`; CSV lines are unplanned when `all_unplanned`. Throws kinematics::
/// ModelError "source:line: field: what was expected".
std::vector<ToldMeasurement> ParseTellInput(const std::string& text, const Scenario& scenario,
                                            int num_joints, const std::string& source,
                                            bool all_unplanned);

}  // namespace twincal::app
