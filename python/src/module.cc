// SPDX-License-Identifier: MIT
// The Python module `twincal`. C++ errors become Python exceptions carrying the C++ message:
// bad input (kinematics::ModelError: twincal.ModelError; std::invalid_argument, the journal's
// errors included: ValueError) and failures at run time (std::runtime_error: RuntimeError).
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "twincal/kinematics/error.h"

PYBIND11_MODULE(twincal, m) {
  namespace py = pybind11;
  m.doc() =
      "twincal: robot-arm kinematic calibration with a digital twin (robots, FK and Jacobians "
      "as NumPy arrays, the Bullet twin, corrected models; docs/python.md)";
  m.attr("__version__") = TWINCAL_VERSION_STRING;
  py::register_exception<twincal::kinematics::ModelError>(m, "ModelError", PyExc_ValueError);
  twincal::python::BindRobot(m);
  twincal::python::BindTwin(m);
  twincal::python::BindModel(m);
  twincal::python::BindSession(m);
}
