// SPDX-License-Identifier: MIT
// Export of a calibrated model as a corrected URDF, and a note of what a URDF cannot carry.
#pragma once

#include <string>

#include "twincal/calib/nonlinear_calibration.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib {

/// URDF text of a calibrated model: its joint origins (and tool transform) carry the
/// calibrated geometry with encoder offsets folded in (kinematics::ExportUrdf), so that any
/// URDF consumer reproduces the calibrated FK (within 1e-9 m / rad); no <calibration> tags.
/// Compliance and the measurement frame are not part of it.
std::string ExportCalibratedUrdf(const kinematics::RobotModel& calibrated);
/// Same with an XML comment after the declaration, e.g. what the URDF cannot carry
/// (UncarriedTerms); an empty comment adds nothing.
std::string ExportCalibratedUrdf(const kinematics::RobotModel& calibrated,
                                 const std::string& comment);
/// What a URDF of the estimate leaves out: its non-zero physical terms (names and values) and
/// that the tracker frame and marker are folded in. Empty for a rigid estimate.
std::string UncarriedTerms(const NonlinearCalibrationResult& estimate);
/// Writes ExportCalibratedUrdf to `path`; throws std::runtime_error if it cannot be written.
void WriteCalibratedUrdf(const kinematics::RobotModel& calibrated, const std::string& path);

}  // namespace twincal::calib
