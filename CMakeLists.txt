# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.25)
project(twincal VERSION 0.1.0 LANGUAGES CXX)

if(CMAKE_PROJECT_NAME STREQUAL PROJECT_NAME)
  set(TWINCAL_TOP_LEVEL ON)
else()
  set(TWINCAL_TOP_LEVEL OFF)
endif()

option(TWINCAL_BUILD_TESTS "Build the GoogleTest suites" ${TWINCAL_TOP_LEVEL})
option(TWINCAL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${TWINCAL_TOP_LEVEL})
option(TWINCAL_WITH_SANITIZERS "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TWINCAL_BUILD_FUZZERS "Build the libFuzzer harnesses of tests/fuzz (needs clang)" OFF)


# The Python module (python/) is built for Debian's /usr/bin/python3, the interpreter
# Debian's pybind11 and python3-numpy are for (not a python3 that comes first on PATH).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG QUIET)
set(TWINCAL_PYTHON_DEFAULT OFF)
if(pybind11_FOUND AND NOT TWINCAL_WITH_SANITIZERS)  # a sanitized module needs a preloaded ASan
  set(TWINCAL_PYTHON_DEFAULT ON)
endif()
option(TWINCAL_BUILD_PYTHON "Build the Python module twincal (pybind11)" ${TWINCAL_PYTHON_DEFAULT})
if(TWINCAL_BUILD_PYTHON)
  # The static libraries are linked into the module, a shared object.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TwincalDependencies)
include(TwincalHelpers)

# Fixture and data folders, found through compile definitions, never the working directory.
set(TWINCAL_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(kinematics)
add_subdirectory(twin)
add_subdirectory(calib)
add_subdirectory(app)
if(TWINCAL_BUILD_PYTHON)
  if(NOT pybind11_FOUND)
    twincal_missing("pybind11 (pybind11Config.cmake)" "pybind11-dev")
  endif()
  add_subdirectory(python)
endif()

if(TWINCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TWINCAL_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(TWINCAL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
