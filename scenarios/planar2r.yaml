# The paper's planar 2R arm (Das and Burdick, section IV-A): DH errors drawn inside the
# Table I bounds, a pose sensor, 30 measurements chosen by GP-UCB. The default scenario
# (scripts/main_job.sh runs it). Field reference: docs/scenarios.md.
name: planar2r
description: "2R arm, Table I geometric errors, pose sensor, GP-UCB, 30 measurements"
robot:
  file: ../urdf/planar2r.dh.yaml
simulator: bullet
distortions:
  geometric:
    bounds: ../urdf/planar2r.bounds.yaml
sensor:
  kind: pose
  sigma_position: 1.0e-5
  sigma_rotation: 1.0e-5
calibrator:
  model: nonparametric
  outputs: position-rotation
  kernel: se
  refit_every: 5
  pool: {size: 2000}
strategy:
  name: gp-ucb
budget: 30
test_set:
  size: 200
  line: {points: 50, length: 0.4, center_q: [0.3, 1.2]}
seed: 1
