# The paper's 7-DOF Barrett WAM with its Table I DH bounds, pose sensor, GP-UCB.
name: wam7
description: "BarretC WAM, Table I geometric errors, pose sensor, GP-UCB, 300 measurements"
robot:
  file: ../urdf/wam7.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../urdf/wam7ÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ.bounds.yaml
sensor:
  type: pose
  position_noise: 1.0e-5
  rotation_noise: 1.0
  name: gp-ucb
budget: 300
test_set:
  size: 500
  line: {points: 50, length: 0.4, center_q: [0. 0.6, 0, 1.6, 0, 0.4, 0]}
seed: 1
