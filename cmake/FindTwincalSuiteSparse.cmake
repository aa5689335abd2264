# SPDX-License-Identifier: MIT
# Finds SuiteSparse's CHOLMOD and SPQR, for which Debian 12 ships neither a CMake config
# nor pkg-config files. Defines TwincalSuiteSparse_FOUND and the imported targets
# SuiteSparse::cholmod and SuiteSparse::spqr.
find_path(SuiteSparse_INCLUDE_DIR NAMES cholmod.h PATH_SUFFIXES suitesparse)
find_library(SuiteSparse_CHOLMOD_LIBRARY NAMES cholmod)
find_library(SuiteSparse_SPQR_LIBRARY NAMES spqr)
find_library(SuiteSparse_CONFIG_LIBRARY NAMES suitesparseconfig)

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(TwincalSuiteSparse
  REQUIRED_VARS SuiteSparse_INCLUDE_DIR SuiteSparse_CHOLMOD_LIBRARY SuiteSparse_SPQR_LIBRARY
                SuiteSparse_CONFIG_LIBRARY)

if(TwincalSuiteSparse_FOUND AND NOT TARGET SuiteSparse::cholmod)
  add_library(SuiteSparse::config UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::config PROPERTIES
    IMPORTED_LOCATION "${SuiteSparse_CONFIG_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_INCLUDE_DIR}")
  add_library(SuiteSparse::cholmod UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::cholmod PROPERTIES
    IMPORTED_LOCATION "${SuiteSparse_CHOLMOD_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES SuiteSparse::config)
  add_library(SuiteSparse::spqr UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::spqr PROPERTIES
    IMPORTED_LOCATION "${SuiteSparse_SPQR_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "SuiteSparse::cholmod;SuiteSparse::config")
endif()
mark_as_advanced(SuiteSparse_INCLUDE_DIR SuiteSparse_CHOLMOD_LIBRARY SuiteSparse_SPQR_LIBRARY
                 SuiteSparse_CONFIG_LIBRARY)
