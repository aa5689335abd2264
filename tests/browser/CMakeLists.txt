# SPDX-License-Identifier: MIT
# The HTML run report opened in headless Chromium (label `browser`): twincal runs the main
# job, a WAM sweep and the WAM from its URDF, then report_page_test.mjs checks each page.
# Skipped (exit 77) without Chromium or without web/node_modules (scripts/setup.sh).
if(TWINCAL_NODE)
  add_test(NAME report_browser_test
           COMMAND ${TWINCAL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/report_page_test.mjs
                   $<TARGET_FILE:twincal> ${TWINCAL_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/report_runs)
else()
  add_test(NAME report_browser_test COMMAND sh -c "echo 'SKIP: no node'; exit 77")
endif()
set_tests_properties(report_browser_test PROPERTIES LABELS browser SKIP_RETURN_CODE 77
                     TIMEOUT 900)
