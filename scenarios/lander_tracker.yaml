# OceanWATERS arm seen by a laser tracker: position only, 10 micrometre noise per axis, the
# tracker's frame offset from the arm's base. Geometric errors and encoder offsets.
name: lander_tracker
description: "lander arm, position-only tracker (10 um), geometric errors + encoder offsets"
robot:
  file: ../urdf/oceanwaters6.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../urdf/oceanwaters6.bounds.yaml
  encoder_offsets: [0.002, -0.001, 0.0015, 0.0, -0.002, 0.001]
sensor:
  kind: position
  sigma_position: 1.0e-5
  X_meas_base: {xyz: [2.0, 0.5, -0.3], rpy: [0, 0, 0.3]}
calibrator:
  model: hybrid
  estimate_X_meas_base: true   # the tracker's placement is unknown
  outputs: position
  pool: {size: 10000, range_fraction: 0.8}
strategy:
  name: gp-ucb
budget: 200
test_set:
  size: 300
  line: {points: 50, length: 0.4, center_q: [0.05, 0.67, 0.14, -0.26, 1.35, -2.4]}
seed: 1
