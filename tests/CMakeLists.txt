# SPDX-License-Identifier: MIT
add_subdirectory(kinematics)
add_subdirectory(twin)
add_subdirectory(calib)
add_subdirectory(app)
add_subdirectory(regression)
add_subdirectory(browser)
add_subdirectory(badinput)
