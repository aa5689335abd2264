# SPDX-License-Identifier: MIT
# The Python module `twincal` (pybind11): robots, FK and Jacobians as NumPy arrays, the
# twin, ask/tell sessions, corrected models. Built into build/python/; scripts/install_python.sh points the
# system python3 at it (a .pth file).
pybind11_add_module(twincal_python MODULE src/module.cc src/bind_robot.cc src/bind_twin.cc
                    src/bind_model.cc src/bind_session.cc src/numpy_io.cc)
set_target_properties(twincal_python PROPERTIES OUTPUT_NAME twincal
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_include_directories(twincal_python PRIVATE src)
target_link_libraries(twincal_python PRIVATE twincal_app_core twincal::kinematics
                      twincal::calib twincal::twin)
