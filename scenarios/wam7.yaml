# The paper's 7-DOF Barrett WAM with its Table I DH bounds, pose sensor, GP-UCB.
name: wam7
description: "Barrett WAM, Table I geometric errors, pose sensor, GP-UCB, 300 measurements"
robot:
  file: ../urdf/wam7.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../urdf/wam7.bounds.yaml
sensor:
  kind: pose
  sigma_position: 1.0e-5
  sigma_rotation: 1.0e-5
calibrator:
  model: nonparametric
  outputs: position-rotation
  refit_every: 10
  refit_until: 200
  # One kernel for the six outputs: more accurate here than one per output (10 paired seeds,
  # docs/performance.md) and one pool posterior instead of six. The refit gate skips refits
  # that would not move the likelihood by 1 nat: within 1-2% of the result, 2.5x faster.
  shared_kernel: true
  refit_gate: 1
  pool: {size: 10000, range_fraction: 0.8}
strategy:
  name: gp-ucb
budget: 300
test_set:
  size: 500
  line: {points: 50, length: 0.4, center_q: [0, 0.6, 0, 1.6, 0, 0.4, 0]}
seed: 1
