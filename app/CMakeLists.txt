# SPDX-License-Identifier: MIT
# twincal_app_core: scenario files, journal, simulated sources, test sets, results (also
# linked by tests/app).
add_library(twincal_app_core STATIC src/scenario.cc src/scenario_twin_sections.cc
            src/scenario_calibrator_section.cc
            src/scenario_strategy_section.cc src/journal.cc src/progress.cc
            src/results.cc src/report_html.cc src/run_memory.cc src/run_time.cc src/sim_source.cc
            src/test_set.cc src/twin_source.cc src/run_options.cc src/session_journal.cc
            src/live_session.cc src/tell_input.cc src/sweep_plan.cc src/sweep_summary.cc
            src/slurm_script.cc)
target_include_directories(twincal_app_core PUBLIC src)
target_link_libraries(twincal_app_core PUBLIC twincal_options twincal::kinematics twincal::calib
                      yaml-cpp::yaml-cpp SQLite::SQLite3 nlohmann_json::nlohmann_json
                      twincal::twin)
target_compile_definitions(twincal_app_core PUBLIC
                           TWINCAL_VERSION_STRING="${PROJECT_VERSION}"
                           TWINCAL_SOURCE_DIR="${TWINCAL_SOURCE_DIR}")

add_executable(twincal src/main.cc src/fk_command.cc src/measure_command.cc src/q_parse.cc src/run_command.cc
               src/validate_command.cc src/sweep_command.cc src/report_command.cc
               src/calibrate_command.cc src/robot_args.cc src/session_command.cc
               src/sweep_task_command.cc)
target_include_directories(twincal PRIVATE src)
target_link_libraries(twincal PRIVATE twincal::kinematics twincal_app_core CLI11::CLI11
                      nlohmann_json::nlohmann_json)

# The HTML report's page template (app/src/report_html.h): web/src bundled with three.js,
# urdf-loader and plotly.js from web/node_modules (`npm ci` in web/, scripts/setup.sh) by
# web/build.mjs. Without node or the installed packages twincal writes no report.html and
# says why; $TWINCAL_REPORT_TEMPLATE overrides the built file at run time.
set(TWINCAL_WEB_DIR ${TWINCAL_SOURCE_DIR}/web)
set(TWINCAL_REPORT_TEMPLATE_BUILT ${CMAKE_BINARY_DIR}/web/report-template.html)
find_program(TWINCAL_NODE node)
if(TWINCAL_NODE AND EXISTS ${TWINCAL_WEB_DIR}/node_modules/esbuild)
  file(GLOB TWINCAL_WEB_SOURCES CONFIGURE_DEPENDS ${TWINCAL_WEB_DIR}/src/*)
  add_custom_command(
    OUTPUT ${TWINCAL_REPORT_TEMPLATE_BUILT}
    COMMAND ${TWINCAL_NODE} ${TWINCAL_WEB_DIR}/build.mjs ${TWINCAL_REPORT_TEMPLATE_BUILT}
    DEPENDS ${TWINCAL_WEB_SOURCES} ${TWINCAL_WEB_DIR}/build.mjs
            ${TWINCAL_WEB_DIR}/package-lock.json
    COMMENT "Bundling the HTML report template (web/)")
  add_custom_target(twincal_report_template ALL DEPENDS ${TWINCAL_REPORT_TEMPLATE_BUILT})
  add_dependencies(twincal twincal_report_template)
else()
  message(STATUS "twincal: no node or no web/node_modules (run scripts/setup.sh, then cmake "
                 "again): `twincal report --html` will say the template is missing")
endif()
set_source_files_properties(src/report_html.cc PROPERTIES COMPILE_DEFINITIONS
                            TWINCAL_REPORT_TEMPLATE_BUILT="${TWINCAL_REPORT_TEMPLATE_BUILT}")
