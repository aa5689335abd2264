# SPDX-License-Identifier: MIT
# scenarios/wam7_real.yaml with the links stiff and no backlash: Table I geometric errors,
# encoder offsets, the 2 kg payload and the 10 um position-only tracker at an unknown
# placement. The calibrator is the same as wam7_real's (it still estimates bending, payload
# and backlash, which it should find near zero): the issue-11 target "<= 10 um after 50
# measurements" with bending and backlash off (docs/calibration.md).
name: wam7_real_rigid
description: "WAM, geometry + offsets + payload, no bending or backlash, 10 um tracker, hybrid"
robot:
  file: ../../../urdf/wam7.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../../../urdf/wam7.bounds.yaml
  encoder_offsets: [0.002, -0.003, 0.001, 0.0025, -0.002, 0.003, -0.001]
  payload: {mass: 2.0, p_tool_com: [0, 0, 0.1]}
sensor:
  kind: position
  sigma_position: 1.0e-5
  X_meas_base: {xyz: [1.5, -0.5, -0.2], rpy: [0, 0, 0.4]}
calibrator:
  model: hybrid
  outputs: position
  estimate_X_meas_base: true
  physics: [link_bending, payload, backlash]
  priors: {enabled: true, bounds: ../../../urdf/wam7.bounds.yaml}
  payload_guess: {mass: 1.5, p_tool_com: [0, 0, 0.08]}
  parametric_every: 5
  refit_every: 10
  pool: {size: 5000, range_fraction: 0.8}
strategy:
  name: gp-ucb
budget: 50
test_set:
  size: 300
  line: {points: 50, length: 0.4, center_q: [0, 0.6, 0, 1.6, 0, 0.4, 0]}
seed: 1
