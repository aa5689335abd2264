# SPDX-License-Identifier: MIT
# Accuracy regression tests (label `regression`): reduced runs of the paper's scenarios and of
# the twin's non-DH distortions through the twincal executable, asserting hold-out accuracy
# thresholds set from measured values (see the constants in each source). `ctest -L regression`
# runs them (about three minutes on 2 cores). TWINCAL_REGRESSION_STRATEGY=random replaces GP-UCB to
# show that the thresholds catch a regression.
foreach(t planar2r_regression_test wam7_hybrid_regression_test lander_hybrid_regression_test
          wam7_real_regression_test)
  twincal_add_test(${t} SOURCES ${t}.cc LIBS nlohmann_json::nlohmann_json LABELS regression
                   TIMEOUT 600)
  add_dependencies(${t} twincal)
  target_compile_definitions(${t} PRIVATE TWINCAL_EXE="$<TARGET_FILE:twincal>")
endforeach()
