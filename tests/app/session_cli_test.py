#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""twincal session/ask/tell driven through the CLI with `twincal measure --scenario` as the
robot, against `twincal run` on the same scenario and seed: the results files must be
identical bit for bit (timings and journal bookkeeping aside). With --kills N, either side
is killed with SIGKILL at random moments (seeded) until N kills happened; the session must
still end with exactly the run's results: nothing lost, nothing duplicated.

With --edit OLD NEW (repeatable) the test runs a copy of SCENARIO with OLD replaced by NEW
(its relative paths made absolute); with --expect-failures it also requires that some poses
could not be measured, told to the session as {"q": ..., "failed": ...} lines.

Usage: session_cli_test.py TWINCAL SCENARIO [--budget B] [--kills N] [--seed S]
       [--edit OLD NEW]... [--expect-failures]
"""
import argparse
import csv
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

# Fields of results.json that legitimately differ between a run and a session: wall times,
# the journal's bookkeeping (measurements replayed) and the description of the source.
VOLATILE = {"timings", "journal", "source", "seconds"}


def strip(j):
    if isinstance(j, dict):
        return {k: strip(v) for k, v in j.items() if k not in VOLATILE}
    if isinstance(j, list):
        return [strip(v) for v in j]
    return j


def curve_rows(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    seconds = rows[0].index("seconds")
    return [r[:seconds] + r[seconds + 1:] for r in rows]


def compare(run_dir, session_dir):
    """Returns a list of differences (empty: identical)."""
    problems = []
    a = strip(json.load(open(os.path.join(run_dir, "results.json"))))
    b = strip(json.load(open(os.path.join(session_dir, "results.json"))))
    for key in sorted(set(a) | set(b)):
        if a.get(key) != b.get(key):
            problems.append("results.json: %s differs: %r vs %r" %
                            (key, str(a.get(key))[:200], str(b.get(key))[:200]))
    if curve_rows(os.path.join(run_dir, "curve.csv")) != curve_rows(
            os.path.join(session_dir, "curve.csv")):
        problems.append("curve.csv differs")
    for name in ["errors.csv", "line.csv", "model.yaml", "corrected.urdf"]:
        pa, pb = os.path.join(run_dir, name), os.path.join(session_dir, name)
        if os.path.exists(pa) != os.path.exists(pb):
            problems.append("%s: present in only one directory" % name)
        elif os.path.exists(pa) and open(pa, "rb").read() != open(pb, "rb").read():
            problems.append("%s differs" % name)
    return problems


class Driver:
    """The robot side and the session side, each call possibly killed."""

    def __init__(self, exe, scenario, session, work, rng, kills_wanted, overrides):
        self.exe, self.scenario, self.session, self.work = exe, scenario, session, work
        self.rng, self.kills_wanted, self.overrides = rng, kills_wanted, overrides
        self.kills, self.calls = 0, 0
        self.durations = {}

    def call(self, name, args, stdin=None):
        """Runs twincal ARGS; returns stdout, or None when this call was killed."""
        self.calls += 1
        kill = self.kills < self.kills_wanted and self.rng.random() < 0.35
        typical = self.durations.get(name, 0.5)
        p = subprocess.Popen([self.exe] + args, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE)
        t0 = time.monotonic()
        if kill:
            delay = self.rng.uniform(0.0, 1.2 * typical)
            try:
                if stdin is not None:
                    p.stdin.write(stdin.encode())
                p.stdin.close()
            except BrokenPipeError:
                pass
            p.stdin = None
            time.sleep(delay)
            if p.poll() is None:
                os.kill(p.pid, signal.SIGKILL)
                p.communicate()
                self.kills += 1
                return None
            out, err = p.communicate()
        else:
            out, err = p.communicate(stdin.encode() if stdin is not None else None)
            self.durations[name] = max(time.monotonic() - t0, 0.05)
        if p.returncode != 0:
            raise SystemExit("twincal %s failed (%d): %s" % (" ".join(args), p.returncode,
                                                            err.decode()))
        return out.decode()

    def run(self):
        # A killed start leaves either no journal (start again) or a complete one.
        journal = os.path.join(self.session, "journal.sqlite")
        while (self.call("start", ["session", "start", self.scenario, "--out", self.session] +
                         self.overrides) is None and not os.path.exists(journal)):
            pass
        done_file = os.path.join(self.work, "measured.jsonl")
        while True:
            asked = self.call("ask", ["ask", self.session])
            if asked is None:
                continue
            if not asked.strip():
                break
            # The robot continues from what the session has journaled (the twin's noise
            # stream and settle history depend on every command it measured).
            measured = self.call("status", ["session", "status", self.session, "--measured"])
            if measured is None:
                continue
            with open(done_file, "w") as f:
                f.write(measured)
            robot_args = ["measure", "--scenario", self.scenario, "--replay", done_file, "--q", "-"]
            if "--seed" in self.overrides:
                robot_args += ["--seed", self.overrides[self.overrides.index("--seed") + 1]]
            told = self.call("measure", robot_args, stdin=asked)
            if told is None:
                continue
            self.call("tell", ["tell", self.session, "-q"], stdin=told)
        # The results files: written by the last tell, rewritten here in case that tell was
        # killed while writing them.
        while self.call("report", ["session", "report", self.session]) is None:
            pass
        status = None
        while status is None:
            status = self.call("status", ["session", "status", self.session])
        return json.loads(status)


def check_refusals(exe, scenario, work):
    """A bad line is refused with its line number and nothing of the input is recorded."""
    problems = []
    d = os.path.join(work, "refusals")
    subprocess.run([exe, "session", "start", scenario, "--out", d], check=True,
                   stdout=subprocess.DEVNULL)
    asked = [json.loads(l) for l in subprocess.run([exe, "ask", d], check=True,
                                                   capture_output=True, text=True).stdout.split()]
    told = subprocess.run([exe, "measure", "--scenario", scenario, "--q", "-"], check=True,
                          capture_output=True, text=True,
                          input="\n".join(json.dumps(a) for a in asked) + "\n").stdout
    good = json.loads(told.splitlines()[0])
    bad_quaternion = dict(good, unplanned=True, quaternion_wxyz=[2, 0, 0, 0])
    del bad_quaternion["rotation"]
    cases = [
        ("%s\n%s\n" % (json.dumps(good), json.dumps(bad_quaternion)), "<stdin>:2: quaternion_wxyz"),
        ("# comment\n%s\n" % json.dumps(dict(good, q=good["q"][:1])), "<stdin>:2: q"),
        ("%s\n" % json.dumps(dict(good, q=[0.5, 0.5])), "<stdin>:1: q is not a pending pose"),
        ("%s\n%s\n" % (json.dumps(good), json.dumps(good).replace("]", ", NaN]", 1)),
         "<stdin>:2:"),
        # A failure must name a pending pose, carry only q and its message, and not be
        # measured in the same input.
        ('{"q": [0.5, 0.5], "failed": "unreachable"}\n', "<stdin>:1: q: not a pending pose"),
        ('{"q": %s, "failed": ""}\n' % json.dumps(good["q"]), "<stdin>:1: failed: expected a non-empty"),
        ('{"q": %s, "failed": "x", "position": [0, 0, 0]}\n' % json.dumps(good["q"]),
         "<stdin>:1: failed: a failed pose has only q and failed"),
        ('{"q": %s, "failed": "lost the marker"}\n%s\n' % (json.dumps(good["q"]), json.dumps(good)),
         "<stdin>:2: q: this pose is also reported failed on line 1"),
    ]
    for text, expected in cases:
        r = subprocess.run([exe, "tell", d], input=text, capture_output=True, text=True)
        if r.returncode != 2 or expected not in r.stderr:
            problems.append("tell %r: exit %d, %r (expected exit 2 and %r)" %
                            (text[:80], r.returncode, r.stderr.strip(), expected))
    status = json.loads(subprocess.run([exe, "session", "status", d], check=True,
                                       capture_output=True, text=True).stdout)
    if status["measurements"] != 0 or len(status["pending"]) != len(asked):
        problems.append("a refused input changed the session: %r" % status)
    # The good line alone is taken; telling it again is skipped, not duplicated.
    for _ in range(2):
        subprocess.run([exe, "tell", d, "-q"], input=told.splitlines()[0] + "\n", check=True,
                       text=True)
    status = json.loads(subprocess.run([exe, "session", "status", d], check=True,
                                       capture_output=True, text=True).stdout)
    if status["measurements"] != 1:
        problems.append("expected 1 measurement after telling one twice: %r" % status)
    return problems


def edited_scenario(scenario, edits, work):
    """A copy of scenario in work with each (old, new) replaced and ../ paths made absolute."""
    text = open(scenario).read()
    here = os.path.dirname(os.path.abspath(scenario))
    for old, new in edits:
        if old not in text:
            raise SystemExit("--edit: %r is not in %s" % (old, scenario))
        text = text.replace(old, new.replace("\\n", "\n"))
    text = text.replace(" ../", " " + os.path.join(os.path.dirname(here), ""))
    path = os.path.join(work, "scenario.yaml")
    with open(path, "w") as f:
        f.write(text)
    return path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("twincal")
    ap.add_argument("scenario")
    ap.add_argument("--budget", type=int, default=0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kills", type=int, default=0)
    ap.add_argument("--random-seed", type=int, default=20261216)
    ap.add_argument("--refusals", action="store_true", help="also check refused tells")
    ap.add_argument("--edit", nargs=2, action="append", default=[], metavar=("OLD", "NEW"))
    ap.add_argument("--expect-failures", action="store_true")
    args = ap.parse_args()
    overrides = []
    if args.budget:
        overrides += ["--budget", str(args.budget)]
    if args.seed:
        overrides += ["--seed", str(args.seed)]
    work = tempfile.mkdtemp(prefix="twincal-session-test-")
    try:
        if args.edit:
            args.scenario = edited_scenario(args.scenario, args.edit, work)
        run_dir = os.path.join(work, "run")
        t0 = time.monotonic()
        subprocess.run([args.twincal, "run", args.scenario, "--out", run_dir, "--quiet",
                        "--no-plots"] + overrides, check=True)
        t_run = time.monotonic() - t0
        session = os.path.join(work, "session")
        t0 = time.monotonic()
        d = Driver(args.twincal, args.scenario, session, work, random.Random(args.random_seed),
                   args.kills, overrides)
        status = d.run()
        t_session = time.monotonic() - t0
        print("run %.1f s; session %.1f s, %d calls, %d kills; %d measurements" %
              (t_run, t_session, d.calls, d.kills, status.get("measurements", -1)))
        problems = []
        if d.kills < args.kills:
            problems.append("only %d of %d kills happened" % (d.kills, args.kills))
        if not status.get("done"):
            problems.append("the session did not finish: %r" % status)
        problems += compare(run_dir, session)
        failed = json.load(open(os.path.join(run_dir, "results.json")))["failed_poses"]["failed"]
        if args.expect_failures and failed == 0:
            problems.append("expected poses that could not be measured; the run had none")
        if status.get("failed_poses") != failed:
            problems.append("session status failed_poses %r, the run's %d" %
                            (status.get("failed_poses"), failed))
        if args.refusals:
            problems += check_refusals(args.twincal, args.scenario, work)
        for p in problems:
            print("FAIL:", p)
        if problems:
            return 1
        print("OK: the session's results equal the run's bit for bit")
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
