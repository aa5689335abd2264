// SPDX-License-Identifier: MIT
// The parts of the Python module, one function per concept (python/src/bind_*.cc).
#pragma once

#include <pybind11/pybind11.h>

namespace twincal::python {

/// twincal.Robot: load a URDF or DH YAML robot; FK, Jacobians, limits.
void BindRobot(pybind11::module_& m);
/// twincal.Twin (the Bullet twin of a robot) and twincal.SimulatedArm (a scenario's arm).
void BindTwin(pybind11::module_& m);
/// twincal.CorrectedModel: a model file written by `twincal run` or `calibrate`.
void BindModel(pybind11::module_& m);
/// twincal.Session: an ask/tell session directory (docs/live.md).
void BindSession(pybind11::module_& m);

}  // namespace twincal::python
