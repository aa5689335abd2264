# SPDX-License-Identifier: MIT
# `twincal sweep --slurm` on a real single-node Slurm cluster started on localhost (label
# `slurm`, about a minute): installs slurm-wlm and munge when missing (root), and exits 77
# (skipped) where Slurm cannot be installed or started. RUN_SERIAL: its tasks use both cores.
add_test(NAME slurm_sweep_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_sweep_test.sh $<TARGET_FILE:twincal>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(slurm_sweep_test PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 1200
                     RUN_SERIAL TRUE)
