# SPDX-License-Identifier: MIT
"""Calibrates the paper's 2R arm from Python (docs/python.md): twincal chooses every pose
(GP-UCB), the scenario's simulated arm stands in for the robot and its tracker.
Usage: python3 docs/python_example.py [OUT_DIR]   (OUT_DIR must not exist yet)"""
import pathlib
import sys

import numpy as np
import twincal

scenario = str(pathlib.Path(__file__).resolve().parents[1] / "scenarios/planar2r.yaml")
out = sys.argv[1] if len(sys.argv) > 1 else "runs/python_example"
arm = twincal.SimulatedArm(scenario)  # the stand-in arm and tracker
session = twincal.Session.start(scenario, out)  # journaled in OUT_DIR, resumable
while not session.done:
    for q in session.ask():  # the next poses, within limits and safe
        m = arm.measure(q)  # move there and measure the tool
        session.tell(q, m["pose"], m["sigma_position"], m["sigma_rotation"])

before, after = session.initial["position_rms"], session.curve[-1]["position_rms"]
print(f"hold-out position RMS {before * 1e3:.3f} mm -> {after * 1e3:.4f} mm")
model = twincal.CorrectedModel.load(f"{out}/model.yaml")
q = np.array([0.3, 1.2])
pose, stddev = model.predict(q)
error = np.linalg.norm(pose[:3, 3] - arm.true_pose(q)[:3, 3])
print(f"at q = {q}: error {error * 1e3:.4f} mm, predicted stddev {stddev[:3] * 1e3} mm")
assert after < before / 10, "the calibration did not reduce the error tenfold"
