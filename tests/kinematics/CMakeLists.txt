# SPDX-License-Identifier: MIT
foreach(name pose_test so3_test check_test robot_model_test jacobian_test urdf_io_test dh_yaml_test
        yaml_reader_test)
  twincal_add_test(kinematics_${name} SOURCES ${name}.cc LIBS twincal::kinematics)
  target_include_directories(kinematics_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endforeach()
