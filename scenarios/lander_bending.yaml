# OceanWATERS arm with compliant links (Bullet twin): sag under gravity that no DH table
# models, plus Table I geometric errors.
name: lander_bending
description: "lander arm, bending links (Bullet twin), geometric errors, pose sensor"
robot:
  file: ../urdf/oceanwaters6.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../urdf/oceanwaters6.bounds.yaml
  bending:
    stiffness: [0, 2.0e4, 2.0e4, 1.0e4, 0, 0]
sensor:
  kind: pose
  sigma_position: 1.0e-5
  sigma_rotation: 1.0e-5
calibrator:
  model: hybrid
  pool: {size: 5000, range_fraction: 0.8}
strategy:
  name: gp-ucb
budget: 150
test_set:
  size: 200
  line: {points: 50, length: 0.4, center_q: [0.05, 0.67, 0.14, -0.26, 1.35, -2.4]}
seed: 1
