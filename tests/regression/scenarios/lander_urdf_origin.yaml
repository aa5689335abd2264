# SPDX-License-Identifier: MIT
# The OceanWATERS lander arm from its URDF (urdf/oceanwaters6.urdf, no DH table): every joint
# origin and the tool transform off by up to 1 mm and 2 mrad (uniform per seed), links that
# bend, backlash on joints 2 to 4 (as docs/repro/lander_backlash_physical.yaml), a 10 um /
# 10 urad pose sensor in the base frame. The calibrator estimates every joint origin with the
# default priors, and the physical terms.
name: lander_urdf_origin
description: "lander arm from its URDF: origin errors, bending, backlash on joints 2-4, pose sensor"
robot:
  file: ../../../urdf/oceanwaters6.urdf
simulator: bullet
distortions:
  geometric:
    origin: {length: 1.0e-3, angle: 2.0e-3}
  bending:
    stiffness: [0, 2.0e4, 2.0e4, 1.0e4, 0, 0]
  backlash:
    joints: [0, 0.002, 0.002, 0.001, 0, 0]
sensor:
  kind: pose
  sigma_position: 1.0e-5
  sigma_rotation: 1.0e-5
calibrator:
  model: hybrid
  physics: [link_bending, payload, backlash]
  priors: {enabled: true}
  parametric_every: 5
  pool: {size: 5000, range_fraction: 0.8}
strategy:
  name: gp-ucb
budget: 100
test_set:
  size: 200
  line: {points: 50, length: 0.4, center_q: [0.05, 0.67, 0.14, -0.26, 1.35, -2.4]}
seed: 1
