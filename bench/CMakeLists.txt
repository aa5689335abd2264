# SPDX-License-Identifier: MIT
twincal_add_benchmark(kinematics_bench SOURCES kinematics_bench.cc LIBS twincal::kinematics)
twincal_add_benchmark(gp_bench SOURCES gp_bench.cc LIBS twincal::calib)
twincal_add_benchmark(twin_bench SOURCES twin_bench.cc LIBS twincal::twin)
twincal_add_benchmark(calib_bench SOURCES calib_bench.cc LIBS twincal::calib)
