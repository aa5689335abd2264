# SPDX-License-Identifier: MIT
foreach(name twin_rigid_test twin_distortion_test twin_dynamic_test safety_checker_test
             mesh_loader_test twin_options_test)
  twincal_add_test(twin_${name} SOURCES ${name}.cc LIBS twincal::twin LABELS twin)
  target_include_directories(twin_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endforeach()
