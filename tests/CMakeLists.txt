# SPDX-License-Identifier: MIT
add_subdirectory(kinematics)
add_subdirectory(calib)
