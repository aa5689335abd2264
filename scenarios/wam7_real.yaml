# The 7-DOF Barrett WAM as a real arm is: Table I geometric errors, encoder offsets of a few
# mrad, links that sag under gravity (0.02 to 0.9 mm at the tool), 1 mrad of backlash on
# joints 1 to 4, a 2 kg payload 0.1 m off the flange, seen by a position-only laser tracker
# (10 um) at an unknown placement. The hybrid model estimates geometry, offsets, the tracker
# frame, link bending, the payload and the backlash (maximum a posteriori from the first
# measurement) and the GP learns what remains (docs/calibration.md).
name: wam7_real
description: "WAM, geometry + offsets + bending + backlash + payload, 10 um tracker, hybrid"
robot:
  file: ../urdf/wam7.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../urdf/wam7.bounds.yaml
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
  outputs: position
  estimate_X_meas_base: true
  physics: [link_bending, payload, backlash]
  priors: {enabled: true, bounds: ../urdf/wam7.bounds.yaml}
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
