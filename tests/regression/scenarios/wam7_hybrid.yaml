# SPDX-License-Identifier: MIT
# Regression scenario: the paper's 7-DOF Barrett WAM with Table I DH errors, calibrated by
# the hybrid model (parametric DH identification + GP on the remainder), GP-UCB. The test
# reduces budget, pool and test set on the command line (tests/regression/CMakeLists.txt).
name: reg_wam7_hybrid
description: "WAM, Table I geometric errors, pose sensor, hybrid model, GP-UCB"
robot:
  file: ../../../urdf/wam7.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../../../urdf/wam7.bounds.yaml
sensor:
  kind: pose
  sigma_position: 1.0e-5
  sigma_rotation: 1.0e-5
calibrator:
  model: hybrid
  outputs: position-rotation
  refit_every: 10
  parametric_every: 10
  pool: {size: 2000, range_fraction: 0.8}
strategy:
  name: gp-ucb
budget: 40
test_set:
  size: 100
  line: {points: 50, length: 0.4, center_q: [0, 0.6, 0, 1.6, 0, 0.4, 0]}
seed: 1
