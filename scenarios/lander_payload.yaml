# OceanWATERS arm carrying a 2 kg sampling tool 10 cm off the flange (Bullet twin, bending).
name: lander_payload
description: "lander arm, 2 kg payload on compliant links (Bullet twin), pose sensor"
robot:
  file: ../urdf/oceanwaters6.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../urdf/oceanwaters6.bounds.yaml
  bending:
    stiffness: [0, 4.0e4, 4.0e4, 2.0e4, 0, 0]
  payload:
    mass: 2.0
    p_tool_com: [0.1, 0, 0]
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
