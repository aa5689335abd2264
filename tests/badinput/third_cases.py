# SPDX-License-Identifier: MIT
"""Third round of the bad-input suite (issue 16): the commands and files the first two
rounds (badinput.py, more_cases.py) do not reach. The live-session commands (session start,
ask, tell) and their flags, told measurements of every kind (JSON lines and CSV), session
journals edited by hand, --check sets, measure --replay files, the geometric-bounds file of
a scenario, sweep-task and sweep flags, calibrate flags against the log, fk link choices and
predict's standard input. Each case expects exit 2 and a message naming the file and the line
or field, as in badinput.py.
"""
import json
import os
import re
import shutil
import struct
import subprocess
import sys

from more_cases import copy_with_sql, esc


def run_checked(s, args, stdin=None):
    """Runs twincal with args (setting up a case); exits the suite when it fails."""
    r = subprocess.run([s.exe] + args, input=stdin, capture_output=True, text=True)
    if r.returncode != 0:
        print("badinput: cannot set up (twincal %s): %s" % (" ".join(args), r.stdout + r.stderr))
        sys.exit(1)
    return r.stdout


def blob(values):
    return "X'%s'" % struct.pack("<%dd" % len(values), *values).hex()


# ---------------------------------------------------------------- session start and ask flags

def session_flag_cases(s, scenario):
    never = os.path.join(s.work, "never-session")
    start = ["session", "start", scenario, "--out", never]
    for flag, value in (("--budget", "0"), ("--budget", "-1"), ("--budget", "abc"),
                        ("--budget", "2000000000"), ("--seed", "0"), ("--seed", "-1"),
                        ("--seed", "1e400"), ("--strategy", "bogus")):
        s.add("session start %s %s" % (flag, value), start + [flag, value],
              [re.escape(flag), "expected|unknown"])
    a_file = s.file("not_a_dir", "x")
    s.add("session start --out at a file", ["session", "start", scenario, "--out", a_file],
          ["--out", esc(a_file), "not a directory"])
    s.add("session start scenario missing", ["session", "start", "/nonexistent.yaml", "--out",
                                             never], [r"nonexistent\.yaml"])
    bad = s.file("bad.yaml", "name: [unclosed\n")
    s.add("session start scenario malformed", ["session", "start", bad, "--out", never],
          [esc(bad) + r":\d+:"])
    csv = s.file("check.csv", "q1,q2,x,y,z\n0,0,2,0,0\n")
    s.add("session start --check on a simulated scenario",
          ["session", "start", scenario, "--out", never, "--check", csv], ["--check"])
    empty = os.path.dirname(s.file("nothing.txt", ""))
    for value in ("0", "-1", "abc", "1.5"):
        s.add("ask --count %s" % value, ["ask", empty, "--count", value], ["--count"])
    for cmd in (["ask"], ["tell"], ["session", "status"], ["session", "report"]):
        s.add("%s without a session" % " ".join(cmd), cmd + [empty],
              [re.escape(empty), "no session here"])


def external_scenario(s, scenario_text):
    """The 2R scenario with source: external (no distortions, no test set)."""
    t = scenario_text.replace("simulator: bullet", "simulator: bullet\nsource: external")
    t = re.sub(r"distortions:\n(  .*\n)+", "", t)
    t = re.sub(r"test_set:\n(  .*\n)+", "", t)
    return s.file("external.yaml", t)


def check_set_cases(s, scenario_text):
    ext = external_scenario(s, scenario_text)
    header = "q1,q2,x,y,z,qw,qx,qy,qz\n"
    cases = {
        "garbage": ("garbage\n", [":1:", "header"]),
        "no rows": (header, ["no measurement rows"]),
        "q outside the joint limits": (header + "0,0,2,0,0,1,0,0,0\n# note\n9,0,1,0,0,1,0,0,0\n",
                                       [":4:", "q", "limits"]),
        "nan cell": (header + "0,nan,2,0,0,1,0,0,0\n", [":2:", "q2"]),
        "zero quaternion": (header + "0,0,2,0,0,0,0,0,0\n", [":2:", "qw"]),
    }
    for name, (text, expect) in cases.items():
        p = s.file("check.csv", text)
        out = os.path.join(os.path.dirname(p), "session")
        s.add("session start --check %s" % name, ["session", "start", ext, "--out", out,
                                                  "--check", p], [esc(p)] + expect)
    s.add("session start --check missing", ["session", "start", ext, "--out",
                                            os.path.join(s.work, "never-check"), "--check",
                                            "/nonexistent.csv"], [r"nonexistent\.csv"])


# ---------------------------------------------------------------- told measurements

def make_session(s, scenario, tell_first=True, ask_again=False):
    """A session of the 2R scenario (one round asked; told when tell_first); returns the
    session folder and the first measured JSON line."""
    d = os.path.join(os.path.dirname(s.file("mark", "")), "session")
    run_checked(s, ["session", "start", scenario, "--out", d])
    asked = run_checked(s, ["ask", d])
    told = run_checked(s, ["measure", "--scenario", scenario, "--q", "-"], stdin=asked)
    if tell_first:
        run_checked(s, ["tell", d, "-q"], stdin=told)
    if ask_again:
        run_checked(s, ["ask", d])
    return d, told.splitlines()[0]


def tell_cases(s, scenario):
    d, line = make_session(s, scenario, tell_first=False)
    good = json.loads(line)

    def case(name, text, expect):
        p = s.file("told.jsonl", text)
        s.add("tell %s" % name, ["tell", d, p], [esc(p)] + expect)

    def with_(**kw):
        return json.dumps(dict(good, **kw)) + "\n"

    case("position 1e400", line.replace('"position":[', '"position":[1e400,', 1) + "\n",
         [":1:"])
    case("position 1e300", with_(position=[1e300, 0, 0]), [":1:", "position"])
    case("sigma_position 1e300", with_(sigma_position=1e300), [":1:", "sigma_position"])
    case("sigma_rotation -1", with_(sigma_rotation=-1), [":1:", "sigma_rotation"])
    case("unplanned q outside the joint limits", with_(q=[9.0, 0.0], unplanned=True),
         [":1:", "q", "limits"])
    case("unplanned a string", with_(unplanned="yes"), [":1:", "unplanned"])
    case("unknown key", with_(round=1), [":1:", "round", "unknown key"])
    case("q of 3 joints", with_(q=[0, 0, 0]), [":1:", "q"])
    case("position a string", with_(position="abc"), [":1:", "position"])
    case("quaternion and rotation", with_(quaternion_wxyz=[1, 0, 0, 0]), [":1:", "rotation"])
    case("rotation not orthonormal", with_(rotation=[1, 0, 0, 0, 1, 0, 0, 0, 2]),
         [":1:", "rotation"])
    case("second line not JSON", line + "\n{oops\n", [":2:"])
    case("JSON array", "[1, 2]\n", [":1:"])
    case("pose sensor, position-only CSV", "q1,q2,x,y,z\n%s,%s,1,0,0\n" % tuple(good["q"]),
         [":2:", "quaternion"])
    case("CSV cell abc", "q1,q2,x,y,z,qw,qx,qy,qz\n0,0,abc,0,0,1,0,0,0\n", [":2:", "x"])
    s.add("tell file missing", ["tell", d, "/nonexistent.jsonl"], [r"nonexistent\.jsonl"])
    s.add("tell on stdin, 1e400", ["tell", d], ["<stdin>:1:"],
          stdin=with_(sigma_position=1).replace('"sigma_position": 1', '"sigma_position": 1e400'))


# ---------------------------------------------------------------- session journals by hand

def session_journal_cases(s, scenario):
    d, _ = make_session(s, scenario, tell_first=True, ask_again=True)

    def case(name, statements, command=("ask",)):
        copy = copy_with_sql(s, d, "session", statements)
        s.add("session journal %s (%s)" % (name, " ".join(command)), list(command) + [copy],
              [r"journal\.sqlite"])

    case("asked q of 2 bytes", ["UPDATE asks SET q = X'0102'"])
    case("asked q outside the limits", ["UPDATE asks SET q = %s WHERE round = 2" %
                                        blob([9.0, 0.0])])
    case("asked q nan", ["UPDATE asks SET q = %s WHERE round = 2" % blob([float("nan"), 0.0])],
         ("session", "status"))
    case("requested 1e9", ["UPDATE asks SET requested = 1000000000"])
    case("asked after 99 measurements", ["UPDATE asks SET after = 99"], ("session", "status"))
    case("asks emptied", ["DELETE FROM asks"])
    case("asks dropped", ["DROP TABLE asks"], ("session", "report"))
    case("gap in tells", ["INSERT INTO tells VALUES (5, 1, 0)"])
    case("measurement q nan", ["UPDATE measurements SET q = %s" % blob([float("nan"), 0.0])],
         ("session", "status"))
    case("header budget abc", ["UPDATE header SET value = 'abc' WHERE key = 'budget'"])
    case("scenario_text not YAML", ["UPDATE header SET value = '{{{' WHERE key = "
                                    "'scenario_text'"], ("session", "status"))


# ---------------------------------------------------------------- measure --replay

def replay_cases(s, scenario):
    cases = {
        "a word": ("0 0\nabc\n", [":2:"]),
        "3 joint values": ("0 0 0\n", [":1:"]),
        "outside the joint limits": ("9 0\n", [":1:", "j1"]),
        "JSON 1e400": ('{"q": [0, 1e400]}\n', [":1:"]),
        "JSON q a string": ('{"q": "x"}\n', [":1:", "q"]),
        "JSON q nan": ('{"q": [NaN, 0]}\n', [":1:"]),
    }
    for name, (text, expect) in cases.items():
        p = s.file("replay.txt", text)
        s.add("measure --replay %s" % name, ["measure", "--scenario", scenario, "--replay", p,
                                             "--q", "0 0"], [esc(p)] + expect)
    s.add("measure --scenario, stdin 1e400", ["measure", "--scenario", scenario, "--q", "-"],
          ["<stdin>:2:"], stdin='{"q": [0, 0]}\n{"q": [1e400, 0]}\n')


# ---------------------------------------------------------------- geometric bounds file

def bounds_cases(s, scenario_text):
    j2 = "{name: j2, d: 0.1, a: 0.2, alpha: 0.1}"
    cases = {
        "d abc": ("joints: [{name: j1, d: abc, a: 0.2, alpha: 0.1}, %s]" % j2, "joints\\[0\\].d"),
        "d negative": ("joints: [{name: j1, d: -1, a: 0.2, alpha: 0.1}, %s]" % j2,
                       "joints\\[0\\].d"),
        "alpha nan": ("joints: [{name: j1, d: 0.1, a: 0.2, alpha: .nan}, %s]" % j2,
                      "joints\\[0\\].alpha"),
        "a 1e400": ("joints: [{name: j1, d: 0.1, a: 1e400, alpha: 0.1}, %s]" % j2,
                    "joints\\[0\\].a"),
        "joint missing": ("joints: [{name: j1, d: 0.1, a: 0.2, alpha: 0.1}]", "j2"),
        "unknown joint": ("joints: [{name: jX, d: 0.1, a: 0.2, alpha: 0.1}, %s]" % j2, "jX"),
        "d 1e300": ("joints: [{name: j1, d: 1e300, a: 0.2, alpha: 0.1}, %s]" % j2,
                    "joints\\[0\\].d"),
        "joints a number": ("joints: 3", "joints"),
        "not YAML": ("{{{", ""),
    }
    for name, (text, field) in cases.items():
        b = s.file("bounds.yaml", text + "\n")
        p = os.path.join(os.path.dirname(b), "scenario.yaml")
        with open(p, "w") as f:
            f.write(re.sub(r"bounds: .*", "bounds: " + b, scenario_text, count=1))
        s.add("bounds %s" % name, ["validate", p], [esc(p) + r":\d+:", esc(b) + r":\d+:", field])


def geometric_cases(s, scenario_text):
    """Scenario numbers past the 1e9 cap (1e300 squares to infinity: position RMS null)."""
    cases = {
        "scale 1e300": (r"(    bounds: .*)", r"\1\n    scale: 1e300", "geometric.scale"),
        "values d 1e300": (r"    bounds: .*", "    values: [{d: 1e300}, {}]",
                           r"geometric.values\[0\].d"),
        "sigma_position 1e300": (r"sigma_position: .*", "sigma_position: 1e300",
                                 "sigma_position"),
        "line length 1e300": (r"length: 0.4", "length: 1e300", "length"),
    }
    for name, (rx, rep, field) in cases.items():
        text, n = re.subn(rx, rep, scenario_text, count=1)
        assert n == 1, name
        p = s.file("big.yaml", text)
        s.add("scenario %s" % name, ["validate", p], [esc(p) + r":\d+:", field, "1e9"])


def big_number_cases(s):
    """Finite numbers past the caps of the DH YAML (1e9) and the twin options (1e15)."""
    robot = os.path.join(s.src, "urdf/planar2r.urdf")
    twin = {
        "sensor sigma_position 1e300": ("sensor: {sigma_position: 1e300}\n",
                                        "sensor.sigma_position"),
        "payload mass 1e300": ("payload: {mass: 1e300}\n", "payload.mass"),
        "ground height 1e300": ("environment: {ground: {height: 1e300}}\n",
                                "environment.ground.height"),
        "bending stiffness 1e300": ("bending:\n  - {link: link1, stiffness: 1e300}\n",
                                    "stiffness"),
    }
    for name, (text, field) in twin.items():
        p = s.file("twin.yaml", text)
        s.add("twin options %s" % name, ["measure", "--robot", robot, "--twin", p,
                                         "--package-path", os.path.join(s.src, ".."),
                                         "--q", "0 0"], [esc(p) + r":\d+:", field, "1e15"])
    dh = open(os.path.join(s.src, "urdf/planar2r.dh.yaml")).read()
    for key in ("d", "a"):
        new, n = re.subn(r"\b%s: [-0-9.eE]+" % key, "%s: 1e300" % key, dh, count=1)
        assert n == 1, key
        p = s.file("big.dh.yaml", new)
        shutil.copy(os.path.join(s.src, "urdf/planar2r.urdf"), os.path.dirname(p))
        s.add("dh %s 1e300" % key, ["fk", "--robot", p, "--q", "0 0"],
              [esc(p) + r":\d+:", key, "1e9"])


# ---------------------------------------------------------------- sweep, sweep-task

def sweep_cases(s, scenario):
    a_file = s.file("not_a_dir", "x")
    s.add("sweep --out at a file", ["sweep", scenario, "--out", a_file, "--seeds", "1",
                                    "--strategies", "random"], ["--out", esc(a_file)])
    bad = s.file("bad.yaml", "name: x\nbudget: abc\n")
    s.add("sweep scenario invalid", ["sweep", bad, "--out", os.path.join(s.work, "never-sweep")],
          [esc(bad) + r":\d+:"])
    for flag, value in (("--seeds", "100001"), ("--jobs", "4097"), ("--strategies", ",")):
        s.add("sweep %s %s" % (flag, value), ["sweep", scenario, flag, value, "--out",
                                              os.path.join(s.work, "never-sweep")],
              [re.escape(flag)])
    empty = os.path.dirname(s.file("nothing.txt", ""))
    for value in ("-1", "abc", "99999999999"):
        s.add("sweep-task index %s" % value, ["sweep-task", empty, value], ["index"])


# ---------------------------------------------------------------- calibrate against the log

def calibrate_cases(s):
    robot = os.path.join(s.src, "urdf/planar2r.urdf")
    pose = "q1,q2,x,y,z,qw,qx,qy,qz\n" + "".join(
        "%g,%g,%g,%g,0,1,0,0,0\n" % (0.1 * k, -0.05 * k, 1.0 + 0.01 * k, 0.5 - 0.01 * k)
        for k in range(12))
    position = "q1,q2,x,y,z\n" + "".join(
        "%g,%g,%g,%g,0\n" % (0.1 * k, -0.05 * k, 1.0 + 0.01 * k, 0.5 - 0.01 * k)
        for k in range(12))

    def case(name, csv_text, extra, expect):
        p = s.file("log.csv", csv_text)
        s.add("calibrate %s" % name, ["calibrate", "--robot", robot, "--data", p, "--out",
                                      os.path.join(os.path.dirname(p), "out")] + extra, expect)

    case("--outputs position-rotation on a position log", position,
         ["--outputs", "position-rotation"], ["--outputs"])
    case("--outputs position-quaternion on a position log", position,
         ["--outputs", "position-quaternion"], ["--outputs"])
    case("--max-gp-rows 5 with 12 rows", pose, ["--model", "hybrid", "--max-gp-rows", "5"],
         [r"log\.csv", "--max-gp-rows"])
    case("--max-gp-rows 5 names --gp inducing", pose, ["--model", "hybrid", "--max-gp-rows", "5"],
         ["--gp inducing"])
    case("--inducing-points with --gp exact", pose, ["--inducing-points", "5"],
         ["--inducing-points", "--gp inducing"])
    case("--inducing-points 0", pose, ["--gp", "inducing", "--inducing-points", "0"],
         ["--inducing-points"])
    case("--inducing-selection with --gp exact", pose,
         ["--inducing-selection", "pivoted-cholesky"], ["--inducing-selection", "--gp inducing"])
    case("--inducing-selection random", pose,
         ["--gp", "inducing", "--inducing-selection", "random"], ["--inducing-selection"])
    case("--gp inducing --fit-rows 0", pose, ["--gp", "inducing", "--fit-rows", "0"],
         ["--fit-rows 0"])
    case("--gp inducing past --max-gp-rows", pose, ["--gp", "inducing", "--max-gp-rows", "5",
                                                    "--inducing-points", "8"],
         ["--inducing-points 8", "--max-gp-rows 5"])
    case("--gp sparse", pose, ["--gp", "sparse"], ["--gp"])
    case("--base ghost", pose, ["--base", "ghost"], [r"planar2r\.urdf", "base link 'ghost'"])
    case("--tool ghost", pose, ["--tool", "ghost"], [r"planar2r\.urdf", "tool link 'ghost'"])
    case("--physics bogus", pose, ["--physics", "bogus"], ["--physics"])
    case("byte-order mark", "\ufeff" + pose, [], [r"log\.csv:1:", "header"])
    case("pose header, position rows", pose.split("\n")[0] + "\n0,0,1,0,0\n", [],
         [r"log\.csv:2:"])
    case("column named twice", pose.replace("q2,", "q2,q2,", 1), [], [r"log\.csv:1:"])
    a_file = s.file("model.yaml", "x")
    p = s.file("log.csv", pose)
    s.add("calibrate --out at a file", ["calibrate", "--robot", robot, "--data", p, "--out",
                                        a_file], ["--out", esc(a_file)])


# ---------------------------------------------------------------- fk links, predict stdin

def link_cases(s):
    robot = os.path.join(s.src, "urdf/planar2r.urdf")
    s.add("fk --base below --tool", ["fk", "--robot", robot, "--base", "link2", "--tool", "base",
                                     "--q", "0 0"], [r"planar2r\.urdf:\d+:", "tool link 'base'"])
    s.add("fk --base equal to --tool", ["fk", "--robot", robot, "--base", "link1", "--tool",
                                        "link1", "--q", "0 0"], [r"planar2r\.urdf:\d+:"])
    p = s.file("robot.txt", open(robot).read())
    s.add("fk robot file .txt", ["fk", "--robot", p, "--q", "0 0"], [esc(p), "extension"])
    s.add("fk robot a directory", ["fk", "--robot", os.path.join(s.src, "urdf"), "--q", "0 0"],
          ["--robot"])


def predict_stdin_cases(s, model_text):
    p = s.file("good.model.yaml", model_text)
    for name, text, where in (("1e400", "0 0\n1e400 0\n", "<stdin>:2:"),
                              ("a word", "0 0\n0 abc\n", "<stdin>:2:"),
                              ("3 values", "0 0 0\n", "<stdin>:1:"),
                              ("JSON 1e400", '{"q": [0, 1e400]}\n', "<stdin>:1:")):
        s.add("predict --q - %s" % name, ["predict", "--model", p, "--q", "-"], [where],
              stdin=text)


# ---------------------------------------------------------------- memory checked before a start

def memory_cases(s, scenario, scenario_text):
    """Item 5 of issue 16: a run, a session or a calibration that would not fit in memory is
    refused before it starts, with what it would need (TWINCAL_MEMORY_LIMIT sets the memory
    the check sees: 1 MB here, which the 2R scenario's 2000-candidate pool alone exceeds)."""
    small = {"TWINCAL_MEMORY_LIMIT": "1000000"}

    def never():  # a folder of its own per case: a wrongly started one cannot mask the next
        return os.path.join(os.path.dirname(s.file("mark", "")), "never")

    s.add("run past TWINCAL_MEMORY_LIMIT", ["run", scenario, "--no-plots", "-q", "--out",
                                            never()],
          [esc(scenario), "would need about", "available"], env=small)
    s.add("session start past TWINCAL_MEMORY_LIMIT", ["session", "start", scenario, "--out",
                                                      never()],
          [esc(scenario), "would need about"], env=small)
    ext = external_scenario(s, scenario_text)
    s.add("session start (external) past TWINCAL_MEMORY_LIMIT",
          ["session", "start", ext, "--out", never()], [esc(ext), "would need about"], env=small)
    robot = os.path.join(s.src, "urdf/planar2r.urdf")
    rows = "q1,q2,x,y,z\n" + "".join("%g,%g,1,0.5,0\n" % (1e-3 * k, -1e-3 * k)
                                    for k in range(400))
    p = s.file("log.csv", rows)
    s.add("calibrate past TWINCAL_MEMORY_LIMIT", ["calibrate", "--robot", robot, "--data", p,
                                                  "--model", "hybrid", "--out", never()],
          [esc(p), "would need about"], env={"TWINCAL_MEMORY_LIMIT": "100000"})



def time_cases(s, scenario):
    """Item 5 of issue 16, time: a run or a Slurm task whose estimate (run_time.h) exceeds its
    limit is refused before anything is written, with the estimate and its largest part."""
    def never():
        return os.path.join(os.path.dirname(s.file("mark", "")), "never")

    run = ["run", scenario, "--no-plots", "-q", "--budget"]
    s.add("run past --time-limit", run + ["5000", "--time-limit", "0:01", "--out", never()],
          [esc(scenario), "would take about", r"--time-limit 0:01", "pool posterior"])
    s.add("run past the default --time-limit (1 day)", run + ["200000", "--out", never()],
          [esc(scenario), "would take about", r"--time-limit 1-00:00:00"],
          env={"TWINCAL_MEMORY_LIMIT": "1e15"})
    for value in ("abc", "1:75:00", "0", "-3", "1.5", "99999999999999"):
        s.add("run --time-limit %s" % value, ["run", scenario, "--time-limit", value, "--out",
                                             never()], [re.escape("--time-limit: '%s'" % value)])
    slurm_dir = os.path.join(os.path.dirname(s.file("mark", "")), "never-slurm")
    s.add("sweep --slurm task past its --time", ["sweep", scenario, "--budget", "5000",
                                                 "--slurm", slurm_dir, "--time", "1"],
          [esc(scenario), "would take about", r"--time 1\b"])


def add_all(s, scenario, scenario_text, model_text):
    session_flag_cases(s, scenario)
    check_set_cases(s, scenario_text)
    tell_cases(s, scenario)
    session_journal_cases(s, scenario)
    replay_cases(s, scenario)
    bounds_cases(s, scenario_text)
    geometric_cases(s, scenario_text)
    big_number_cases(s)
    sweep_cases(s, scenario)
    calibrate_cases(s)
    link_cases(s)
    predict_stdin_cases(s, model_text)
    memory_cases(s, scenario, scenario_text)
    time_cases(s, scenario)
