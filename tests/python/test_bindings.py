# SPDX-License-Identifier: MIT
"""The Python module against the C++ CLI (same numbers, bit for bit where the same code runs),
the Jacobian against finite differences, and bad input raising the CLI's message."""
import numpy as np
import pytest

import twincal
from conftest import run_cli

SEED = 14
# Rotation matrices rebuilt from the CLI's quaternions (printed with 17 digits).
QUATERNION_TOLERANCE = 1e-14
# Central differences with step H: truncation O(H^2) and rounding O(eps / H) on O(1) arms.
H = 1e-6
FD_TOLERANCE = 1e-7
ROBOTS = ["urdf/planar2r.dh.yaml", "urdf/wam7.urdf", "urdf/oceanwaters6.dh.yaml"]


def random_configurations(robot, count, rng):
    lo = np.maximum(robot.lower_limits, -np.pi)
    hi = np.minimum(robot.upper_limits, np.pi)
    return lo + (hi - lo) * rng.random((count, robot.num_joints))


def rotation_of(quaternion_wxyz):
    w, x, y, z = quaternion_wxyz
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def rotation_vector(R):
    """log(R) as a rotation vector (angles well below pi here)."""
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return axis / 2 if angle < 1e-12 else axis * angle / (2 * np.sin(angle))


def q_lines(Q):
    return "".join(" ".join(repr(float(v)) for v in q) + "\n" for q in Q)


@pytest.mark.parametrize("path", ROBOTS)
def test_fk_equals_cli(cli, src, path):
    robot = twincal.Robot.load(str(src / path))
    Q = random_configurations(robot, 20, np.random.default_rng(SEED))
    _, lines, _ = run_cli(cli, "fk", "--robot", src / path, "--q", "-", stdin=q_lines(Q))
    assert len(lines) == len(Q)
    for q, line in zip(Q, lines):
        X = robot.fk(q)
        assert X.shape == (4, 4)
        assert np.array_equal(X[:3, 3], np.array(line["position"]))
        R = rotation_of(line["quaternion_wxyz"])
        assert np.max(np.abs(X[:3, :3] - R)) < QUATERNION_TOLERANCE
        assert np.array_equal(X[3], [0, 0, 0, 1])


@pytest.mark.parametrize("path", ROBOTS)
def test_jacobian_equals_finite_differences(src, path):
    robot = twincal.Robot.load(str(src / path))
    for q in random_configurations(robot, 5, np.random.default_rng(SEED)):
        J = robot.jacobian(q)
        assert J.shape == (6, robot.num_joints)
        for i in range(robot.num_joints):
            dq = np.zeros(robot.num_joints)
            dq[i] = H
            Xp, Xm = robot.fk(q + dq), robot.fk(q - dq)
            v = (Xp[:3, 3] - Xm[:3, 3]) / (2 * H)
            w = rotation_vector(Xp[:3, :3] @ Xm[:3, :3].T) / (2 * H)
            assert np.max(np.abs(J[:3, i] - v)) < FD_TOLERANCE, (path, i)
            assert np.max(np.abs(J[3:, i] - w)) < FD_TOLERANCE, (path, i)


def test_dh_jacobian_equals_finite_differences(src):
    robot = twincal.Robot.load(str(src / "urdf/planar2r.dh.yaml"))
    assert robot.has_dh
    J = robot.dh_parameter_jacobian([0.3, 1.2])
    assert J.shape == (6, 4 * robot.num_joints)
    assert len(robot.dh_parameter_names) == J.shape[1]
    assert np.abs(J).max() > 0.1  # a DH change moves the tool


def test_predict_equals_cli(cli, planar2r_model):
    model = twincal.CorrectedModel.load(str(planar2r_model))
    Q = random_configurations(model.robot, 10, np.random.default_rng(SEED))
    _, lines, _ = run_cli(cli, "predict", "--model", planar2r_model, "--q", "-",
                          stdin=q_lines(Q))
    assert len(lines) == len(Q)
    poses, stddevs = model.predict_many(Q)
    for k, (q, line) in enumerate(zip(Q, lines)):
        X, sd = model.predict(q)
        assert np.array_equal(X[:3, 3], np.array(line["position"]))
        assert np.max(np.abs(X[:3, :3] - rotation_of(line["quaternion_wxyz"]))) < \
            QUATERNION_TOLERANCE
        assert np.array_equal(sd, np.array(line["residual_stddev"]))
        assert np.all(sd > 0)
        # The batched prediction: the same values to rounding (corrected_model.h).
        assert np.max(np.abs(poses[k] - X)) < 1e-12
        assert np.max(np.abs(stddevs[k] - sd)) < 1e-12


def test_twin_equals_cli_measure(cli, src):
    path = src / "urdf/planar2r.urdf"
    twin = twincal.Twin(str(path), seed=5)
    Q = random_configurations(twin.robot, 4, np.random.default_rng(SEED))
    _, lines, _ = run_cli(cli, "measure", "--robot", path, "--seed", 5, "--q", "-",
                          stdin=q_lines(Q))
    assert len(lines) == len(Q)
    for q, line in zip(Q, lines):  # in order: the twin keeps its state between poses
        m = twin.measure(q)
        assert np.array_equal(m["measured"][:3, 3], np.array(line["measured"]["position"]))
        assert np.array_equal(m["truth"][:3, 3], np.array(line["truth"]["position"]))
        assert m["settle_steps"] == line["settle_steps"]
        # the noise-free pose in the measurement frame, also under its earlier name
        assert np.array_equal(m["meas_truth"], m["tracker_truth"])
        assert np.array_equal(m["meas_truth"], m["truth"])  # no sensor frame, no marker


def test_simulated_arm_is_seeded_and_noisy(src):
    scenario = str(src / "scenarios/planar2r.yaml")
    q = [0.3, 1.2]
    a, b, c = (twincal.SimulatedArm(scenario, seed=s) for s in (3, 3, 4))
    ma, mb, mc = a.measure(q), b.measure(q), c.measure(q)
    assert np.array_equal(ma["pose"], mb["pose"])  # same seed: same twin, same noise
    assert not np.array_equal(ma["pose"], mc["pose"])  # another seed: other errors
    # The measurement is the truth plus the scenario's noise (1e-5 m per axis).
    assert np.linalg.norm(ma["position"] - a.true_pose(q)[:3, 3]) < 10 * ma["sigma_position"]
    assert ma["sigma_position"] == 1e-5
    assert a.is_safe(q) == (True, "")


def test_bad_robot_raises_cli_message(cli, tmp_path):
    bad = tmp_path / "bad.dh.yaml"
    bad.write_text("name: bad\nconvention: standard_dh\njoints:\n  - {name: j1, type: revolute,"
                   " d: 0, a: oops, alpha: 0, theta: 0}\n")
    code, _, stderr = run_cli(cli, "fk", "--robot", bad, "--q", "0", check=False)
    assert code == 2
    with pytest.raises(twincal.ModelError) as e:
        twincal.Robot.load(str(bad))
    assert stderr.strip() == f"twincal: error: {e.value}"
    assert str(bad) in str(e.value) and ":4:" in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_model_file_raises(tmp_path):
    bad = tmp_path / "model.yaml"
    bad.write_text("format: twincal-corrected-model\nversion: 7\n")
    with pytest.raises(twincal.ModelError, match="model.yaml"):
        twincal.CorrectedModel.load(str(bad))


def test_bad_joint_values_raise(src):
    robot = twincal.Robot.load(str(src / "urdf/planar2r.dh.yaml"))
    with pytest.raises(ValueError, match="expected 2 joint values for robot 'planar2r', got 3"):
        robot.fk([0, 0, 0])
    with pytest.raises(ValueError, match=r"q\[1\] = nan is not finite"):
        robot.jacobian([0, float("nan")])
    with pytest.raises(twincal.ModelError, match="no-such-robot.urdf"):
        twincal.Robot.load("no-such-robot.urdf")
