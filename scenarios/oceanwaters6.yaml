# The paper's OceanWATERS lander arm (6 DOF) with its Table I DH bounds, 600 measurements.
name: oceanwaters6
description: "OceanWATERS arm, Table I geometric errors, pose sensor, GP-UCB, 600 measurements"
robot:
  file: ../urdf/oceanwaters6.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../urdf/oceanwaters6.bounds.yaml
sensor:
  kind: pose
  sigma_position: 1.0e-5
  sigma_rotation: 1.0e-5
calibrator:
  model: nonparametric
  outputs: position-rotation
  refit_every: 10
  refit_until: 300
  # One kernel for the six outputs: more accurate here than one per output (10 paired seeds,
  # docs/performance.md) and one pool posterior instead of six. The refit gate skips refits
  # that would not move the likelihood by 1 nat: within 1-2% of the result, 2.5x faster.
  shared_kernel: true
  refit_gate: 1
  # float32 V: 48 MB instead of 96 MB (600 x 20000); same result to 1e-6 on seed 1 and to 6
  # digits on 10 WAM seeds (docs/performance.md).
  pool: {size: 20000, range_fraction: 0.8, storage: float32}
strategy:
  name: gp-ucb
budget: 600
test_set:
  size: 500
  line: {points: 50, length: 0.4, center_q: [0.05, 0.67, 0.14, -0.26, 1.35, -2.4]}
seed: 1
