# SPDX-License-Identifier: MIT
# scenarios/lander_bending.yaml with the physical model (as scripts/reproduce.sh runs it), ivr
# in batches of 5, 60 measurements: the case whose fit fell into a distant payload basin.
# OceanWATERS arm with compliant links (Bullet twin): sag under gravity that no DH table
# models, plus Table I geometric errors.
name: lander_bending_physical
description: "lander arm, bending links (Bullet twin), geometric errors, pose sensor"
robot:
  file: ../../../urdf/oceanwaters6.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../../../urdf/oceanwaters6.bounds.yaml
  bending:
    stiffness: [0, 2.0e4, 2.0e4, 1.0e4, 0, 0]
sensor:
  kind: pose
  sigma_position: 1.0e-5
  sigma_rotation: 1.0e-5
calibrator:
  model: hybrid
  physics: [link_bending, payload, backlash]
  priors: {enabled: true, bounds: ../../../urdf/oceanwaters6.bounds.yaml}
  parametric_every: 5
  pool: {size: 5000, range_fraction: 0.8}
strategy:
  name: ivr
  batch_size: 5
budget: 60
test_set:
  size: 200
  line: {points: 50, length: 0.4, center_q: [0.05, 0.67, 0.14, -0.26, 1.35, -2.4]}
seed: 1
