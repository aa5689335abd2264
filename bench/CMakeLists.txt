# SPDX-License-Identifier: MIT
twincal_add_benchmark(kinematics_bench SOURCES kinematics_bench.cc LIBS twincal::kinematics)
twincal_add_benchmark(gp_bench SOURCES gp_bench.cc LIBS twincal::calib)
twincal_add_benchmark(twin_bench SOURCES twin_bench.cc LIBS twincal::twin)
twincal_add_benchmark(calib_bench SOURCES calib_bench.cc LIBS twincal::calib)
# The linear-Gaussian bound on what pose selection can gain for the parametric model
# (design_bound.cc; docs/reproduction.md): a study program, not a benchmark.
add_executable(design_bound design_bound.cc)
target_link_libraries(design_bound PRIVATE twincal_options twincal_app_core)
