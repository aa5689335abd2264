# SPDX-License-Identifier: MIT
# libFuzzer harnesses for every reader of user files (TWINCAL_BUILD_FUZZERS=ON, clang only).
# Run them with scripts/fuzz.sh; seed corpora come from the shipped files (fuzz.sh).
set(fuzz_libs_urdf twincal::kinematics)
set(fuzz_libs_dh_yaml twincal::kinematics)
set(fuzz_libs_measurement_csv twincal::calib)
set(fuzz_libs_model_file twincal::calib)
set(fuzz_libs_scenario twincal_app_core)
set(fuzz_libs_journal twincal_app_core)
foreach(name urdf dh_yaml scenario measurement_csv model_file journal)
  add_executable(fuzz_${name} fuzz_${name}.cc)
  target_link_libraries(fuzz_${name} PRIVATE twincal_options ${fuzz_libs_${name}})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE TWINCAL_SOURCE_DIR="${TWINCAL_SOURCE_DIR}")
endforeach()
