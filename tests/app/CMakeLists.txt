# SPDX-License-Identifier: MIT
twincal_add_test(app_scenario_test SOURCES scenario_test.cc LIBS twincal_app_core LABELS app)
twincal_add_test(app_journal_test SOURCES journal_test.cc LIBS twincal_app_core LABELS app)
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
foreach(t app_scenario_test app_journal_test app_run_test app_report_html_test
          app_journal_kill_test)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endforeach()
