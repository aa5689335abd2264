# SPDX-License-Identifier: MIT
# wam7_real_urdf.yaml with joint-origin errors in the twin: every joint origin and the tool
# transform of urdf/wam7.urdf are off by up to 1 mm in x y z and 2 mrad in roll pitch yaw
# (uniform, drawn per seed; the widths of the calibrator's default priors, priors.length 1 mm
# and priors.angle 2 mrad), on top of the encoder offsets, bending, backlash on joints 1 to 4,
# the 2 kg payload and the 10 um tracker at an unknown placement. The calibrator estimates
# every joint origin (7 n + 6 = 55 parameters) with the default priors. The roll and pitch
# errors of joint 1's origin tilt the arm's first axis off the vertical; the fit cannot tell
# them from the tracker's rotation, so it takes gravity from the levelled tracker
# (calibrator.sensor_level) and the loads follow the tilt.
name: wam7_real_urdf_origin
description: "WAM from its URDF: origin errors + offsets + bending + backlash + payload, 10 um tracker, hybrid"
robot:
  file: ../../../urdf/wam7.urdf
simulator: bullet
distortions:
  geometric:
    origin: {length: 1.0e-3, angle: 2.0e-3}
  encoder_offsets: [0.002, -0.003, 0.001, 0.0025, -0.002, 0.003, -0.001]
  bending:
    stiffness: [0, 0, 3.0e4, 2.0e4, 1.0e4, 0, 5.0e3]
  backlash:
    joints: [0.001, 0.001, 0.001, 0.001, 0, 0, 0]
  payload: {mass: 2.0, p_tool_com: [0, 0, 0.1]}
sensor:
  kind: position
  sigma_position: 1.0e-5
  X_meas_base: {xyz: [1.5, -0.5, -0.2], rpy: [0, 0, 0.4]}
calibrator:
  model: hybrid
  sensor_level: true
  outputs: position
  estimate_X_meas_base: true
  physics: [link_bending, payload, backlash]
  priors: {enabled: true}
  payload_guess: {mass: 1.5, p_tool_com: [0, 0, 0.08]}
  parametric_every: 5
  refit_every: 10
  pool: {size: 5000, range_fraction: 0.8}
strategy:
  name: gp-ucb
budget: 100
test_set:
  size: 300
  line: {points: 50, length: 0.4, center_q: [0, 0.6, 0, 1.6, 0, 0.4, 0]}
seed: 1
