# SPDX-License-Identifier: MIT
twincal_add_test(app_scenario_test SOURCES scenario_test.cc LIBS twincal_app_core LABELS app)
twincal_add_test(app_scenario_twin_test SOURCES scenario_twin_test.cc LIBS twincal_app_core
                 LABELS app)
twincal_add_test(app_journal_test SOURCES journal_test.cc LIBS twincal_app_core LABELS app)
twincal_add_test(app_run_time_test SOURCES run_time_test.cc LIBS twincal_app_core LABELS app)
# End-to-end runs of the twincal executable: every shipped scenario with a reduced budget,
# resume after kill -9, a corrupt or foreign journal refused.
twincal_add_test(app_run_test SOURCES run_test.cc LIBS twincal_app_core LABELS app TIMEOUT 1200)
add_dependencies(app_run_test twincal)
target_compile_definitions(app_run_test PRIVATE TWINCAL_EXE="$<TARGET_FILE:twincal>")
# The HTML report's data on a real run (the page in Chromium: tests/browser).
twincal_add_test(app_report_html_test SOURCES report_html_test.cc LIBS twincal_app_core
                 LABELS app)
add_dependencies(app_report_html_test twincal)
target_compile_definitions(app_report_html_test PRIVATE TWINCAL_EXE="$<TARGET_FILE:twincal>")
# kill -9 at each fault point of Journal::Create (21 kills), then resume or a new run.
twincal_add_test(app_journal_kill_test SOURCES journal_kill_test.cc LIBS twincal_app_core
                 LABELS app TIMEOUT 1200)
add_dependencies(app_journal_kill_test twincal)
target_compile_definitions(app_journal_kill_test PRIVATE TWINCAL_EXE="$<TARGET_FILE:twincal>")
foreach(t app_scenario_test app_scenario_twin_test app_journal_test app_run_test app_report_html_test
          app_journal_kill_test)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endforeach()
# Ask/tell sessions through the CLI with `twincal measure --scenario` as the robot: results
# bit-identical to `twincal run`, also with 25 SIGKILLs of either side at random moments
# (docs/live.md). Debian's interpreter: the tests need nothing beyond the standard library.
if(EXISTS /usr/bin/python3)
  set(TWINCAL_TEST_PYTHON /usr/bin/python3)
else()
  find_program(TWINCAL_TEST_PYTHON python3 REQUIRED)
endif()
set(session_test ${CMAKE_CURRENT_SOURCE_DIR}/session_cli_test.py)
add_test(NAME app_session_planar2r_test
         COMMAND ${TWINCAL_TEST_PYTHON} ${session_test} $<TARGET_FILE:twincal>
                 ${PROJECT_SOURCE_DIR}/scenarios/planar2r.yaml --refusals)
add_test(NAME app_session_kill_test
         COMMAND ${TWINCAL_TEST_PYTHON} ${session_test} $<TARGET_FILE:twincal>
                 ${PROJECT_SOURCE_DIR}/scenarios/planar2r.yaml --seed 3 --kills 25)
add_test(NAME app_session_lander_test
         COMMAND ${TWINCAL_TEST_PYTHON} ${session_test} $<TARGET_FILE:twincal>
                 ${PROJECT_SOURCE_DIR}/scenarios/lander_tracker.yaml --budget 12)
# The live-style lander calibration with either side killed 20 times (issue 14's check).
add_test(NAME app_session_lander_kill_test
         COMMAND ${TWINCAL_TEST_PYTHON} ${session_test} $<TARGET_FILE:twincal>
                 ${PROJECT_SOURCE_DIR}/scenarios/lander_tracker.yaml --budget 30 --kills 20
                 --seed 3)
# Poses that do not settle (bent links, an 8-step cap): the robot reports them failed, the
# session skips them as twincal run does, with 10 kills in between.
add_test(NAME app_session_unsettled_test
         COMMAND ${TWINCAL_TEST_PYTHON} ${session_test} $<TARGET_FILE:twincal>
                 ${PROJECT_SOURCE_DIR}/scenarios/planar2r.yaml --kills 10
                 --edit "bounds: ../urdf/planar2r.bounds.yaml"
                        "bounds: ../urdf/planar2r.bounds.yaml\\n  bending: {stiffness: [2000, 2000]}"
                 --edit "seed: 1" "simulation: {max_steps: 8}\\nseed: 1" --expect-failures)
set_tests_properties(app_session_planar2r_test app_session_kill_test app_session_lander_test
                     app_session_lander_kill_test app_session_unsettled_test PROPERTIES LABELS "app;session" TIMEOUT 1500)
