# SPDX-License-Identifier: MIT
# The Python module's tests (label `python`): pytest against the CLI, and the example of
# docs/python_example.py, both with the system python3 the module is built for.
set(TWINCAL_PY_ENV "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "TWINCAL_CLI=$<TARGET_FILE:twincal>"
    "TWINCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "PYTHONDONTWRITEBYTECODE=1")
add_test(NAME python_bindings_test
         COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                 ${CMAKE_CURRENT_SOURCE_DIR})
set(TWINCAL_EXAMPLE_OUT ${CMAKE_CURRENT_BINARY_DIR}/example_run)
add_test(NAME python_example_test
         COMMAND sh -c "rm -rf '${TWINCAL_EXAMPLE_OUT}' && exec '${Python_EXECUTABLE}' \
                        '${PROJECT_SOURCE_DIR}/docs/python_example.py' '${TWINCAL_EXAMPLE_OUT}'")
set_tests_properties(python_bindings_test python_example_test PROPERTIES LABELS python
                     TIMEOUT 600 ENVIRONMENT "${TWINCAL_PY_ENV}")
