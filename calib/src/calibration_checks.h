// SPDX-License-Identifier: MIT
// Argument checks shared by the parametric calibrators (private): measurements, masks and
// bounds against the model's sizes. They throw std::invalid_argument naming `who`.
#pragma once

#include <string>
#include <vector>

#include "twincal/calib/measurement.h"
#include "twincal/calib/parameter_bounds.h"
#include "twincal/kinematics/robot_model.h"

namespace twincal::calib::internal {

/// Non-empty, every q of size n and finite, finite poses, sigmas >= 0.
void CheckMeasurements(const kinematics::RobotModel& model,
                       const std::vector<Measurement>& measurements, const char* who);
/// Empty: all true; else the size must be `size`.
std::vector<bool> CheckMask(const std::vector<bool>& mask, int size, const char* who);
/// Empty: unbounded; else valid and of size `size`.
ParameterBounds CheckBounds(const ParameterBounds& bounds, int size, const char* who);
/// names[idx[0]], names[idx[1]], ...
std::vector<std::string> Subset(const std::vector<std::string>& names, const std::vector<int>& idx);

}  // namespace twincal::calib::internal
