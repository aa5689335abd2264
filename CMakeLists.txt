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
