# OceanWATERS arm above the ground (z = -0.3 m in the base frame) with a keep-out box for
# the lander's deck: unsafe candidates are never proposed.
name: lander_ground
description: "lander arm over a ground plane and a keep-out box, geometric errors"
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
environment:
  ground_height: -0.3
  keep_out:
    - {min: [-0.6, -0.6, -0.3], max: [-0.15, 0.6, 0.1]}
calibrator:
  model: nonparametric
  pool: {size: 10000, range_fraction: 0.8}
strategy:
  name: gp-ucb
budget: 200
test_set:
  size: 300
  line: {points: 50, length: 0.4, center_q: [0.05, 0.67, 0.14, -0.26, 1.35, -2.4]}
seed: 1
