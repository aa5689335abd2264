# OceanWATERS arm with gear backlash in the shoulder and elbow (Bullet twin).
name: lander_backlash
description: "lander arm, backlash on joints 2-4 (Bullet twin), pose sensor"
robot:
  file: ../urdf/oceanwaters6.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../urdf/oceanwaters6.bounds.yaml
  backlash:
    joints: [0, 0.002, 0.002, 0.001, 0, 0]
sensor:
  kind: pose
  sigma_position: 1.0e-5
  sigma_rotation: 1.0e-5
calibrator:
  model: nonparametric
  pool: {size: 5000, range_fraction: 0.8}
strategy:
  name: gp-ucb
budget: 150
test_set:
  size: 200
  line: {points: 50, length: 0.4, center_q: [0.05, 0.67, 0.14, -0.26, 1.35, -2.4]}
seed: 1
