# SPDX-License-Identifier: MIT
"""Fixtures of the Python binding tests: the twincal CLI and the source tree, from the
environment ctest sets (TWINCAL_CLI, TWINCAL_SOURCE_DIR; tests/python/CMakeLists.txt)."""
import json
import os
import pathlib
import subprocess

import pytest


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("TWINCAL_CLI")
    if not path:
        pytest.fail("TWINCAL_CLI is not set (run through ctest)")
    return path


@pytest.fixture(scope="session")
def src():
    return pathlib.Path(os.environ.get("TWINCAL_SOURCE_DIR", pathlib.Path(__file__).parents[2]))


def run_cli(cli, *args, stdin=None, check=True):
    """Runs the twincal CLI; returns (exit code, stdout lines as JSON when they are, stderr)."""
    p = subprocess.run([cli, *map(str, args)], input=stdin, capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"twincal {' '.join(map(str, args))}: exit {p.returncode}: {p.stderr}")
    lines = [json.loads(l) for l in p.stdout.splitlines() if l.startswith("{")]
    return p.returncode, lines, p.stderr


@pytest.fixture(scope="session")
def planar2r_model(cli, src, tmp_path_factory):
    """model.yaml of a short twin-in-the-loop calibration of the 2R arm."""
    out = tmp_path_factory.mktemp("run") / "planar2r"
    run_cli(cli, "run", src / "scenarios/planar2r.yaml", "--out", out, "--budget", 10,
            "--quiet", "--no-plots")
    return out / "model.yaml"
