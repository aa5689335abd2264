# SPDX-License-Identifier: MIT
# twincal_app_core: scenario files, journal, simulated sources, test sets, results (also
# linked by tests/app).
add_library(twincal_app_core STATIC src/scenario.cc src/journal.cc src/progress.cc
            src/results.cc src/sim_source.cc src/test_set.cc src/twin_source.cc
            src/run_options.cc src/session_journal.cc src/live_session.cc src/tell_input.cc)
target_include_directories(twincal_app_core PUBLIC src)
target_link_libraries(twincal_app_core PUBLIC twincal_options twincal::kinematics twincal::calib
                      yaml-cpp::yaml-cpp SQLite::SQLite3 nlohmann_json::nlohmann_json
                      twincal::twin)
target_compile_definitions(twincal_app_core PUBLIC
                           TWINCAL_VERSION_STRING="${PROJECT_VERSION}"
                           TWINCAL_SOURCE_DIR="${TWINCAL_SOURCE_DIR}")

add_executable(twincal src/main.cc src/fk_command.cc src/measure_command.cc src/q_parse.cc src/run_command.cc
               src/validate_command.cc src/sweep_command.cc src/report_command.cc
               src/calibrate_command.cc src/robot_args.cc src/session_command.cc)
target_include_directories(twincal PRIVATE src)
target_link_libraries(twincal PRIVATE twincal::kinematics twincal_app_core CLI11::CLI11
                      nlohmann_json::nlohmann_json)
