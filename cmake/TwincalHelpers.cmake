# SPDX-License-Identifier: MIT
# Compile options shared by every twincal target, and one-line helpers for tests and benchmarks.

add_library(twincal_options INTERFACE)
target_compile_features(twincal_options INTERFACE cxx_std_20)
target_compile_options(twincal_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wno-deprecated-copy)
if(TWINCAL_WITH_SANITIZERS)
  target_compile_options(twincal_options INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(twincal_options INTERFACE -fsanitize=address,undefined)
endif()
if(TWINCAL_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TWINCAL_BUILD_FUZZERS needs clang (CXX=clang++)")
  endif()
  # Coverage feedback for libFuzzer in every twincal library; the harnesses link the driver.
  target_compile_options(twincal_options INTERFACE -fsanitize=fuzzer-no-link)
endif()

# twincal_add_library(NAME MODULE_DIR SOURCES... DEPS ...): twincal::NAME from MODULE_DIR/src
# with public headers under MODULE_DIR/include.
function(twincal_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(twincal_${name} ${ARG_SOURCES})
  add_library(twincal::${name} ALIAS twincal_${name})
  target_include_directories(twincal_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(twincal_${name} PUBLIC twincal_options ${ARG_PUBLIC_DEPS}
                        PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# twincal_add_test(NAME SOURCES... LIBS ... [LABELS ...]): a GoogleTest program registered in
# ctest. Tests find shipped data through TWINCAL_SOURCE_DIR.
function(twincal_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE twincal_options ${ARG_LIBS} GTest::gtest GTest::gmock
                        GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE TWINCAL_SOURCE_DIR="${TWINCAL_SOURCE_DIR}"
                             TWINCAL_BINARY_DIR="${CMAKE_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  # ASan + UBSan at -O1 run the numerical tests 3 to 10 times slower (calib_calibrator_test:
  # over 600 s on 2 loaded cores): the sanitizer build gets four times the time.
  if(TWINCAL_WITH_SANITIZERS)
    math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * 4")
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  if(ARG_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()

# twincal_add_benchmark(NAME SOURCES... LIBS ...): a Google Benchmark program (not in ctest).
function(twincal_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE twincal_options ${ARG_LIBS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE TWINCAL_SOURCE_DIR="${TWINCAL_SOURCE_DIR}")
endfunction()
