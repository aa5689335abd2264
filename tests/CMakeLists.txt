# SPDX-License-Identifier: MIT
add_subdirectory(kinematics)
