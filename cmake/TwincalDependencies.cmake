# SPDX-License-Identifier: MIT
# Finds every dependency through its own CMake config or pkg-config. A missing one stops
# the configuration with the Debian package that provides it and the set-up command.

set(TWINCAL_SETUP_HINT "run 'bash scripts/setup.sh' (as root, or with sudo) to install it")

macro(twincal_missing what debian_package)
  message(FATAL_ERROR
    "twincal: ${what} not found. It comes from the Debian package '${debian_package}': "
    "${TWINCAL_SETUP_HINT}.")
endmacro()

find_package(PkgConfig QUIET)
if(NOT PkgConfig_FOUND)
  twincal_missing("pkg-config" "pkg-config")
endif()

find_package(Threads REQUIRED)

find_package(Eigen3 3.4 QUIET NO_MODULE)
if(NOT TARGET Eigen3::Eigen)
  twincal_missing("Eigen 3.4 (Eigen3Config.cmake)" "libeigen3-dev")
endif()

# urdfdom 3.0 ships no version file: find it without a version.
find_package(urdfdom QUIET)
if(NOT TARGET urdfdom::urdfdom_model)
  twincal_missing("urdfdom (urdfdom-config.cmake)" "liburdfdom-dev")
endif()

pkg_check_modules(TINYXML QUIET IMPORTED_TARGET tinyxml)
if(NOT TINYXML_FOUND)
  twincal_missing("TinyXML (pkg-config tinyxml)" "libtinyxml-dev")
endif()

# Double precision Bullet: plain find_package(Bullet) silently gives single precision.
pkg_check_modules(BULLET QUIET IMPORTED_TARGET bullet-float64)
if(NOT BULLET_FOUND)
  twincal_missing("Bullet double precision (pkg-config bullet-float64)" "libbullet-dev")
endif()

find_package(assimp QUIET)
if(NOT TARGET assimp::assimp)
  twincal_missing("assimp (assimpConfig.cmake)" "libassimp-dev")
endif()

find_package(TwincalSuiteSparse)
if(NOT TwincalSuiteSparse_FOUND)
  twincal_missing("SuiteSparse CHOLMOD and SPQR (headers and libraries)" "libsuitesparse-dev")
endif()

find_package(Ceres QUIET)
if(NOT TARGET Ceres::ceres)
  twincal_missing("Ceres Solver (CeresConfig.cmake)" "libceres-dev")
endif()

# LBFGS++ is header-only and ships no CMake config.
find_path(LBFGSPP_INCLUDE_DIR NAMES LBFGSB.h)
if(NOT LBFGSPP_INCLUDE_DIR)
  twincal_missing("LBFGS++ (LBFGSB.h)" "liblbfgspp-dev")
endif()
if(NOT TARGET LBFGSpp::LBFGSpp)
  add_library(LBFGSpp::LBFGSpp INTERFACE IMPORTED)
  set_target_properties(LBFGSpp::LBFGSpp PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${LBFGSPP_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES Eigen3::Eigen)
endif()

# OpenBLAS (LAPACK potrf/potri) for the marginal-likelihood factorisations: runtime CPU
# dispatch gives AVX2/AVX-512 kernels without building twincal for one processor.
pkg_check_modules(OPENBLAS QUIET IMPORTED_TARGET openblas)
if(NOT OPENBLAS_FOUND)
  twincal_missing("OpenBLAS (pkg-config openblas)" "libopenblas-pthread-dev")
endif()

find_package(CLI11 QUIET CONFIG)
if(NOT TARGET CLI11::CLI11)
  twincal_missing("CLI11 (CLI11Config.cmake)" "libcli11-dev")
endif()

find_package(yaml-cpp QUIET)
if(NOT yaml-cpp_FOUND)
  twincal_missing("yaml-cpp (yaml-cpp-config.cmake)" "libyaml-cpp-dev")
endif()
if(NOT TARGET yaml-cpp::yaml-cpp)
  add_library(yaml-cpp::yaml-cpp INTERFACE IMPORTED)
  set_target_properties(yaml-cpp::yaml-cpp PROPERTIES INTERFACE_LINK_LIBRARIES yaml-cpp)
endif()

find_package(nlohmann_json 3.11 QUIET)
if(NOT TARGET nlohmann_json::nlohmann_json)
  twincal_missing("nlohmann-json 3.11 (nlohmann_jsonConfig.cmake)" "nlohmann-json3-dev")
endif()

find_package(SQLite3 QUIET)
if(NOT TARGET SQLite::SQLite3)
  twincal_missing("SQLite3" "libsqlite3-dev")
endif()

find_package(spdlog QUIET)
if(NOT TARGET spdlog::spdlog)
  twincal_missing("spdlog (spdlogConfig.cmake)" "libspdlog-dev")
endif()

if(TWINCAL_BUILD_TESTS)
  find_package(GTest QUIET CONFIG)
  if(NOT TARGET GTest::gtest_main)
    twincal_missing("GoogleTest (GTestConfig.cmake)" "libgtest-dev")
  endif()
endif()
if(TWINCAL_BUILD_BENCHMARKS)
  find_package(benchmark QUIET CONFIG)
  if(NOT TARGET benchmark::benchmark)
    twincal_missing("Google Benchmark (benchmarkConfig.cmake)" "libbenchmark-dev")
  endif()
endif()
