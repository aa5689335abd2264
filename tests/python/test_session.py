# SPDX-License-Identifier: MIT
"""The ask/tell session and the scenario's simulated arm from Python against the CLI: the arm
measures what `twincal measure --scenario` measures, and a session driven by it ends with
the results of `twincal run` on the same scenario and seed, bit for bit."""
import json

import numpy as np
import pytest

import twincal
from conftest import run_cli

BUDGET = 10
SEED = 14


def metrics(m):
    """A results.json metrics entry (or list of them) without its wall time."""
    return [{k: v for k, v in x.items() if k != "seconds"} for x in (m if isinstance(m, list) else [m])]


def test_simulated_arm_equals_cli_measure(cli, src):
    scenario = src / "scenarios/planar2r.yaml"
    arm = twincal.SimulatedArm(str(scenario), seed=3)
    rng = np.random.default_rng(SEED)
    Q = -1 + 2 * rng.random((4, arm.robot.num_joints))
    stdin = "".join(" ".join(repr(float(v)) for v in q) + "\n" for q in Q)
    _, lines, _ = run_cli(cli, "measure", "--scenario", scenario, "--seed", 3, "--q", "-",
                          stdin=stdin)
    assert len(lines) == len(Q)
    for q, line in zip(Q, lines):
        m = arm.measure(q)
        assert np.array_equal(m["position"], np.array(line["position"]))
        assert np.array_equal(m["rotation"].reshape(-1), np.array(line["rotation"]))
        assert m["sigma_position"] == line["sigma_position"]


def drive(session, arm):
    while not session.done:
        for q in session.ask():
            m = arm.measure(q)
            session.tell(q, m["pose"], m["sigma_position"], m["sigma_rotation"])


def test_session_equals_run(cli, src, tmp_path):
    scenario = src / "scenarios/planar2r.yaml"
    run_cli(cli, "run", scenario, "--out", tmp_path / "run", "--budget", BUDGET, "--quiet",
            "--no-plots")
    arm = twincal.SimulatedArm(str(scenario))
    session = twincal.Session.start(str(scenario), str(tmp_path / "session"), budget=BUDGET)
    assert session.num_measurements == 0
    drive(session, arm)
    assert session.num_measurements == BUDGET
    ran, told = (json.loads((tmp_path / d / "results.json").read_text())
                 for d in ("run", "session"))
    for k in ("initial", "final", "curve"):
        assert metrics(told[k]) == metrics(ran[k]), k
    assert session.curve[-1]["position_rms"] == ran["final"]["position_rms"]
    assert session.initial["position_rms"] == ran["initial"]["position_rms"]


def test_session_reopens_and_refuses_bad_tells(src, tmp_path):
    scenario = str(src / "scenarios/planar2r.yaml")
    arm = twincal.SimulatedArm(scenario)
    session = twincal.Session.start(scenario, str(tmp_path / "s"), budget=BUDGET)
    q = session.ask()[0]
    m = arm.measure(q)
    with pytest.raises(ValueError, match="pending"):
        session.tell(q + 0.01, m["pose"])  # not a pose it asked for
    bad_pose = m["pose"].copy()
    bad_pose[:3, :3] *= 2
    with pytest.raises(ValueError, match="not a rotation matrix"):
        session.tell(q, bad_pose)
    with pytest.raises(ValueError, match="expected 2 joint values"):
        session.tell(np.zeros(3), m["pose"])
    assert session.num_measurements == 0
    session.tell(q, m["pose"], m["sigma_position"], m["sigma_rotation"])
    del session
    again = twincal.Session.open(str(tmp_path / "s"))  # replays the journal
    assert again.num_measurements == 1
    with pytest.raises(ValueError):
        twincal.Session.start(scenario, str(tmp_path / "s"))  # a session is already there


def test_failed_pose_is_skipped_journaled_and_replayed(src, tmp_path):
    scenario = str(src / "scenarios/planar2r.yaml")
    arm = twincal.SimulatedArm(scenario)
    session = twincal.Session.start(scenario, str(tmp_path / "s"), budget=BUDGET)
    first = session.ask()[0]
    with pytest.raises(ValueError, match="not a pending pose"):
        session.fail(first + 0.01, "unreachable")
    with pytest.raises(ValueError, match="non-empty message"):
        session.fail(first, "")
    session.fail(first, "the tracker lost the marker")
    assert session.num_measurements == 0
    second = session.ask()[0]
    assert not np.array_equal(first, second)  # the failed candidate stays taken
    m = arm.measure(second)
    session.tell(second, m["pose"], m["sigma_position"], m["sigma_rotation"])
    del session
    again = twincal.Session.open(str(tmp_path / "s"))  # replays the ask, the failure, the tell
    assert again.num_measurements == 1
    assert np.array_equal(again.ask()[0], session_next := again.ask()[0])
    assert not np.array_equal(session_next, second)
