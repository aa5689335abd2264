# SPDX-License-Identifier: MIT
twincal_add_benchmark(kinematics_bench SOURCES kinematics_bench.cc LIBS twincal::kinematics)
