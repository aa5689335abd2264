#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Bad-input suite (ctest label `badinput`).

Generates malformed inputs of every kind twincal reads (URDF, mesh, DH YAML, scenario, run
options, measurement CSV, model file, journal, report folders, --q), feeds each to the
command line, and checks that it exits with code 2 within the timeout and that the message
names the file and the line or field. Usage:

    badinput.py TWINCAL_EXE SOURCE_DIR WORK_DIR [--list] [--only SUBSTRING]

Runs as many cases at once as there are cores. Prints one line per failing case and a
summary; exit code 0 when every case passed. The second and third rounds of cases are
more_cases.py and third_cases.py.
"""
import concurrent.futures
import json
import os
import re
import shutil
import sqlite3
import struct
import subprocess
import sys
import time

import more_cases
import third_cases

TIMEOUT_S = 60  # a case past this is a hang


class Suite:
    def __init__(self, exe, src, work):
        self.exe, self.src, self.work = exe, src, work
        self.cases = []  # (name, argv, [regex], stdin)
        self.counter = 0

    def file(self, name, content, mode="w"):
        """Writes a case file under a fresh folder; returns its path."""
        self.counter += 1
        d = os.path.join(self.work, "c%04d" % self.counter)
        os.makedirs(d, exist_ok=True)
        p = os.path.join(d, name)
        with open(p, mode) as f:
            f.write(content)
        return p

    def add(self, name, argv, expect, stdin=None, env=None):
        """env: variables set for this case only (e.g. TWINCAL_MEMORY_LIMIT)."""
        self.cases.append((name, argv, expect, stdin, env))

    def check(self, case):
        """Runs one case; returns (name, argv, problems, output, seconds)."""
        name, argv, expect, stdin, env = case
        t0 = time.time()
        try:
            p = subprocess.run([self.exe] + argv, input=stdin, capture_output=True,
                               timeout=TIMEOUT_S, text=True, errors="replace",
                               env=dict(os.environ, **env) if env else None)
            rc, out = p.returncode, p.stdout + p.stderr
        except subprocess.TimeoutExpired:
            rc, out = "timeout", ""
        seconds = time.time() - t0
        problems = []
        if rc != 2:
            problems.append("exit %s, expected 2" % rc)
        for rx in expect:
            if not re.search(rx, out):
                problems.append("message lacks /%s/" % rx)
        if "terminate called" in out or "what():" in out or "json.exception" in out:
            problems.append("raw exception text")
        return name, argv, problems, out, seconds

    def run(self, only=None, listing=False, jobs=1):
        cases = [c for c in self.cases if not only or only in c[0]]
        if listing:
            for c in cases:
                print(c[0])
            return 0
        # The cases are independent processes (each in its own folder): run `jobs` at once.
        with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
            results = list(pool.map(self.check, cases))
        failures = [r for r in results if r[2]]
        for name, argv, problems, out, _ in failures:
            print("FAIL %s: %s\n  argv: %s\n  output: %s" %
                  (name, "; ".join(problems), " ".join(argv), out.strip()[:400]))
        worst = max([r[4] for r in results] or [0.0])
        print("badinput: %d cases, %d failed, slowest %.1f s" % (len(results), len(failures),
                                                                  worst))
        return 1 if failures else 0


esc = more_cases.esc  # a file's name as a regular expression


# ---------------------------------------------------------------- URDF and meshes

NUMERIC_ATTRS = more_cases.URDF_ATTRS


def urdf_cases(s):
    text = open(os.path.join(s.src, "urdf/planar2r.urdf")).read()
    lines = text.split("\n")
    for i, line in enumerate(lines):
        for m in re.finditer(r'\b(%s)="([^"]*)"' % "|".join(NUMERIC_ATTRS), line):
            for bad in ("abc", "1e400"):
                new = lines[:]
                new[i] = line[:m.start(2)] + bad + line[m.end(2):]
                p = s.file("bad.urdf", "\n".join(new))
                s.add("urdf line %d %s=%s" % (i + 1, m.group(1), bad),
                      ["fk", "--robot", p, "--q", "0 0"], [esc(p) + ":%d:" % (i + 1)])
    robot_end = text.rindex("</robot>")

    def splice(extra):
        return text[:robot_end] + extra + text[robot_end:]

    structural = {
        "self loop": '<joint name="loop" type="fixed"><parent link="link2"/>'
                     '<child link="link2"/></joint>\n',
        "second parent": '<joint name="again" type="fixed"><parent link="base"/>'
                         '<child link="link2"/></joint>\n',
        "cycle": '<link name="a"/><link name="b"/>\n<joint name="ja" type="fixed"><parent '
                 'link="b"/><child link="a"/></joint>\n<joint name="jb" type="fixed"><parent '
                 'link="a"/><child link="b"/></joint>\n',
        "undefined child": '<joint name="x" type="fixed"><parent link="base"/>'
                           '<child link="ghost"/></joint>\n',
        "bad type": '<link name="c"/><joint name="x" type="hinge"><parent link="link2"/>'
                    '<child link="c"/></joint>\n',
        "zero axis": '<link name="c"/><joint name="x" type="continuous"><parent link="link2"/>'
                     '<child link="c"/><axis xyz="0 0 0"/></joint>\n',
        "huge axis": '<link name="c"/><joint name="x" type="continuous"><parent link="link2"/>'
                     '<child link="c"/><axis xyz="1e308 1e308 0"/></joint>\n',
        "floating": '<link name="c"/><joint name="x" type="floating"><parent link="link2"/>'
                    '<child link="c"/></joint>\n',
        "duplicate link": '<link name="link1"/>\n',
        "duplicate joint": '<link name="c"/><joint name="j1" type="fixed"><parent '
                           'link="link2"/><child link="c"/></joint>\n',
        "negative box": '<link name="c"><collision><geometry><box size="1 -1 1"/></geometry>'
                        '</collision></link><joint name="x" type="fixed"><parent link="link2"/>'
                        '<child link="c"/></joint>\n',
        "mesh without file": '<link name="c"><visual><geometry><mesh/></geometry></visual>'
                             '</link><joint name="x" type="fixed"><parent link="link2"/>'
                             '<child link="c"/></joint>\n',
        "revolute without limit": '<link name="c"/><joint name="x" type="revolute"><parent '
                                  'link="link2"/><child link="c"/></joint>\n',
    }
    for name, extra in structural.items():
        p = s.file("bad.urdf", splice(extra))
        s.add("urdf %s" % name, ["fk", "--robot", p, "--q", "0 0"], [esc(p) + r":\d+:"])
    chain = ['<link name="c0"/><joint name="f0" type="fixed"><parent link="link2"/>'
             '<child link="c0"/></joint>']
    for k in range(1, 100000):
        chain.append('<link name="c%d"/><joint name="f%d" type="fixed"><parent link="c%d"/>'
                     '<child link="c%d"/></joint>' % (k, k, k - 1, k))
    p = s.file("chain.urdf", splice("\n".join(chain) + "\n"))
    s.add("urdf chain of 100000 fixed links", ["fk", "--robot", p, "--q", "0 0"],
          [esc(p) + r":\d+:", "elements"])
    for cut in (0.1, 0.3, 0.5, 0.7, 0.9):
        p = s.file("cut.urdf", text[:int(len(text) * cut)])
        s.add("urdf truncated at %d%%" % (cut * 100), ["fk", "--robot", p, "--q", "0 0"],
              [esc(p) + r":\d+:"])
    p = s.file("empty.urdf", "")
    s.add("urdf empty", ["fk", "--robot", p, "--q", "0 0"], [esc(p)])
    p = s.file("root.urdf", "<?xml version='1.0'?>\n<robo name='x'/>\n")
    s.add("urdf wrong root", ["fk", "--robot", p, "--q", "0 0"], [esc(p) + ":2:"])
    good = os.path.join(s.src, "urdf/planar2r.urdf")
    s.add("urdf --tool unknown", ["fk", "--robot", good, "--tool", "ghost", "--q", "0 0"],
          ["planar2r.urdf", "tool link 'ghost'"])
    s.add("urdf --base unknown", ["fk", "--robot", good, "--base", "ghost", "--q", "0 0"],
          ["planar2r.urdf", "base link 'ghost'"])
    p = s.file("cycle_tool.urdf", splice(structural["cycle"]))
    s.add("urdf cycle with --tool", ["fk", "--robot", p, "--tool", "a", "--q", "0 0"],
          [esc(p) + r":\d+:", "cycle"])

    # Meshes, through measure (the twin needs them).
    def mesh_robot(mesh_name, mesh_bytes, scale="1 1 1"):
        p = s.file("arm.urdf", text.replace(
            "package://twincal/meshes/planar2r/link1.stl", mesh_name).replace(
            "package://twincal/meshes/", "file://" + os.path.join(s.src, "meshes") + "/").replace(
            'filename="%s" scale="1 1 1"' % mesh_name, 'filename="%s" scale="%s"' %
            (mesh_name, scale)))
        with open(os.path.join(os.path.dirname(p), mesh_name), "wb") as f:
            f.write(mesh_bytes)
        return p

    def stl(n):
        tri = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 0.01, 0, 0, 0, 0.01, 0, 0)
        return b"\0" * 80 + struct.pack("<I", n) + tri * n

    cases = {
        "mesh garbage": ("junk.stl", b"solid nonsense\nthis is not a mesh\n", "1 1 1",
                         [r"junk\.stl"]),
        "mesh empty": ("empty.stl", b"", "1 1 1", [r"empty\.stl"]),
        "mesh 200001 triangles": ("huge.stl", stl(200001), "1 1 1", [r"huge\.stl", "200001"]),
        "mesh scale 1e308": ("big.stl", stl(2), "1e308 1e308 1e308", [r"big\.stl", "finite"]),
    }
    for name, (mesh, data, scale, expect) in cases.items():
        p = mesh_robot(mesh, data, scale)
        s.add(name, ["measure", "--robot", p, "--package-path", os.path.join(s.src, ".."),
                     "--q", "0 0"], expect)


# ---------------------------------------------------------------- DH YAML

def dh_cases(s):
    src = os.path.join(s.src, "urdf/planar2r.dh.yaml")
    text = open(src).read()
    lines = text.split("\n")

    def write(new_lines):
        p = s.file("bad.dh.yaml", "\n".join(new_lines))
        shutil.copy(os.path.join(s.src, "urdf/planar2r.urdf"), os.path.dirname(p))
        return p

    for i, line in enumerate(lines):
        m = re.match(r"^(\s*-?\s*)(\w+): (\[[^\]]*\]|[-0-9.eE]+)(\s*#.*)?$", line)
        if not m:
            continue
        for bad in ("abc", "[1, [2]]", "1e400"):
            new = lines[:]
            new[i] = m.group(1) + m.group(2) + ": " + bad
            p = write(new)
            s.add("dh line %d %s=%s" % (i + 1, m.group(2), bad),
                  ["fk", "--robot", p, "--q", "0 0"], [esc(p) + ":%d:" % (i + 1), m.group(2)])
    for key in ("name", "base_link", "tool_link", "convention"):
        i = next(k for k, l in enumerate(lines) if l.startswith(key + ":"))
        p = write(lines + [lines[i]])
        s.add("dh duplicate %s" % key, ["fk", "--robot", p, "--q", "0 0"],
              [esc(p) + ":%d:" % (len(lines) + 1), "duplicate key"])
    p = write(lines + ["nmae: x"])
    s.add("dh unknown key", ["fk", "--robot", p, "--q", "0 0"], [esc(p) + r":\d+:", "nmae"])
    p = write(["name: x", "joints: []"])
    s.add("dh no joints", ["fk", "--robot", p, "--q", "0 0"], [esc(p) + r":\d+:", "joints"])
    p = write(["name: [unclosed"])
    s.add("dh malformed", ["fk", "--robot", p, "--q", "0 0"], [esc(p) + r":\d+:"])
    s.add("dh --base unknown", ["fk", "--robot", src, "--base", "nowhere", "--q", "0 0"],
          ["planar2r.dh.yaml", "base link 'nowhere'"])
    s.add("dh --tool unknown", ["fk", "--robot", src, "--tool", "nowhere", "--q", "0 0"],
          ["planar2r.dh.yaml", "tool link 'nowhere'"])


# ---------------------------------------------------------------- scenarios and run options

def scenario_text(s, name="planar2r.yaml"):
    text = open(os.path.join(s.src, "scenarios", name)).read()
    return text.replace("../urdf/", os.path.join(s.src, "urdf") + "/")


def scenario_cases(s):
    text = scenario_text(s)
    lines = text.split("\n")
    for i, line in enumerate(lines):
        m = re.match(r"^(\s*)(\w+): ([-0-9.eE]+)\s*$", line)
        if not m:
            continue
        for bad in ("abc", "-5", "1e400", "[1]"):
            new = lines[:]
            new[i] = m.group(1) + m.group(2) + ": " + bad
            p = s.file("bad.yaml", "\n".join(new))
            s.add("scenario line %d %s=%s" % (i + 1, m.group(2), bad), ["validate", p],
                  [esc(p) + ":%d:" % (i + 1), m.group(2)])
    for i, line in enumerate(lines):
        m = re.match(r"^(\w+):", line)
        if not m:
            continue
        p = s.file("dup.yaml", text + "\n" + line + "\n")
        s.add("scenario duplicate %s" % m.group(1), ["validate", p],
              [esc(p) + r":\d+:", "duplicate key"])
        p = s.file("dup.yaml", text.replace(line, line.replace(m.group(1), m.group(1) + "x"), 1))
        s.add("scenario unknown %sx" % m.group(1), ["validate", p],
              [esc(p) + ":%d:" % (i + 1), "unknown key"])
    extras = {
        "backlash 10 rad": ("distortions:\n  geometric:", "distortions:\n  backlash: {joints: "
                            "[10, 0]}\n  geometric:", "backlash"),
        "pool size 1e8": ("pool: {size: 2000}", "pool: {size: 100000000}", "pool.size"),
        "test size 1e7": ("size: 200", "size: 10000000", "size"),
        "budget 2e9": ("budget: 30", "budget: 2000000000", "budget"),
        "simulator bogus": ("simulator: bullet", "simulator: bogus", "simulator"),
        "robot missing": ("robot:\n  file:", "robot:\n  file: /nonexistent.urdf\n  x:", "robot"),
        "strategy bogus": ("name: gp-ucb", "name: bogus", "strategy"),
        "center_q size": ("center_q: [0.3, 1.2]", "center_q: [0.3]", "center_q"),
        "center_q outside limits": ("center_q: [0.3, 1.2]", "center_q: [9, 1.2]", "center_q"),
        "base_link unknown": ("robot:\n", "robot:\n  base_link: nowhere\n", "robot"),
        "tool_link unknown": ("robot:\n", "robot:\n  tool_link: nowhere\n", "robot"),
    }
    for name, (old, new, field) in extras.items():
        assert old in text, name
        p = s.file("bad.yaml", text.replace(old, new, 1))
        s.add("scenario %s" % name, ["validate", p], [esc(p) + r":\d+:", field])
    p = s.file("bad.yaml", "name: [unclosed\n")
    s.add("scenario malformed", ["validate", p], [esc(p) + r":\d+:"])
    p = s.file("bad.yaml", "- a list\n")
    s.add("scenario not a mapping", ["validate", p], [esc(p)])

    good = s.file("planar2r.yaml", text)
    out_file = s.file("not_a_dir", "x")
    flags = [
        ("--budget", "0"), ("--budget", "-1"), ("--budget", "abc"), ("--budget", "2000000000"),
        ("--budget", "1e3"), ("--pool-size", "0"), ("--pool-size", "100000000"),
        ("--pool-size", "abc"), ("--test-size", "0"), ("--test-size", "10000000"),
        ("--seed", "0"), ("--seed", "-3"), ("--seed", "abc"), ("--strategy", "bogus"),
    ]
    for flag, value in flags:
        s.add("run %s %s" % (flag, value), ["run", good, "--no-plots", "-q", "--out",
                                              os.path.join(s.work, "never"), flag, value],
              [re.escape(flag)])
    s.add("run --out at a file", ["run", good, "--no-plots", "-q", "--out", out_file],
          ["--out", esc(out_file)])
    s.add("run needs too much memory", ["run", good, "--no-plots", "-q", "--out",
                                        os.path.join(s.work, "never"), "--budget", "1000000",
                                        "--pool-size", "10000000"],
          [esc(good), "would need about"])
    s.add("run --resume not a dir", ["run", "--resume", out_file], ["--resume"])
    s.add("sweep --seeds 0", ["sweep", good, "--seeds", "0"], ["--seeds"])
    s.add("sweep --jobs -1", ["sweep", good, "--jobs", "-1"], ["--jobs"])
    s.add("sweep --budget 0", ["sweep", good, "--budget", "0"], ["--budget"])
    slurm_dir = os.path.join(s.work, "slurm-never")
    for t in ("0", "00:00", "1:75:00", "5:60", "1-24", "1-2:3:4:5", "abc", "1h"):
        s.add("sweep --slurm --time %s" % t, ["sweep", good, "--slurm", slurm_dir, "--time", t],
              [re.escape("--time: '%s'" % t)])
    for m in ("0", "2GB", "1.5G", "4g", "G", "1234567890123M"):
        s.add("sweep --slurm --mem %s" % m, ["sweep", good, "--slurm", slurm_dir, "--mem", m],
              [re.escape("--mem: '%s'" % m)])
    s.add("sweep --time without --slurm", ["sweep", good, "--time", "10"], ["--slurm"])
    s.add("sweep --slurm path with a space",
          ["sweep", good, "--slurm", os.path.join(s.work, "a b")], ["--slurm", "whitespace"])
    s.add("sweep --slurm with --out", ["sweep", good, "--slurm", slurm_dir, "--out", slurm_dir],
          ["--out|--slurm"])
    s.add("sweep --strategies twice", ["sweep", good, "--strategies", "ei,ei", "--slurm",
                                       slurm_dir], ["'ei' given twice"])


# ---------------------------------------------------------------- --q values

def q_cases(s):
    robot = os.path.join(s.src, "urdf/planar2r.urdf")
    for q in ("abc", "0", "0 0 0", "nan 0", "inf 0", "1e308 0", "0 9", "0;0", ""):
        s.add("fk --q %r" % q, ["fk", "--robot", robot, "--q", q], ["--q"])
    s.add("fk --q - bad line", ["fk", "--robot", robot, "--q", "-"], ["<stdin>:2:"],
          stdin="0 0\nabc\n")


# ---------------------------------------------------------------- measurement CSV

CSV_HEADER = "q1,q2,x,y,z,qw,qx,qy,qz"
CSV_ROWS = ["%g,%g,%g,%g,0,1,0,0,0" % (0.1 * k, -0.05 * k, 1.0 + 0.01 * k, 0.5 - 0.01 * k)
            for k in range(12)]


def csv_cases(s):
    robot = os.path.join(s.src, "urdf/planar2r.urdf")

    def case(name, text, expect):
        p = s.file("bad.csv", text)
        s.add("csv %s" % name, ["calibrate", "--robot", robot, "--data", p, "--model",
                                "parametric", "--out", os.path.join(os.path.dirname(p), "out")],
              [esc(p)] + expect)

    cols = CSV_HEADER.split(",")
    for c, col in enumerate(cols):
        for bad in ("abc", "nan", "1e308", "0.2\0garbage", ""):
            cells = CSV_ROWS[3].split(",")
            cells[c] = bad
            rows = CSV_ROWS[:]
            rows[3] = ",".join(cells)
            case("row 5 %s=%r" % (col, bad), "\n".join([CSV_HEADER] + rows) + "\n",
                 [":5:", col])
    case("too few columns", "\n".join([CSV_HEADER, CSV_ROWS[0], "0,0,1"]) + "\n", [":3:"])
    case("bad header", "q1,x,y,z\n0,1,2,3\n", [":1:", "header"])
    case("three joints", "q1,q2,q3,x,y,z\n0,0,0,1,2,3\n", [":1:"])
    case("no rows", CSV_HEADER + "\n", ["no measurement rows"])
    case("empty", "", [":?\\d*:? ?.*header"])
    case("quaternion not unit", "\n".join([CSV_HEADER, "0,0,1,2,0,2,0,0,0"]) + "\n",
         [":2:", "qw"])
    case("negative sigma", "q1,q2,x,y,z,sigma_position\n0,0,1,2,3,-1\n", [":2:", "sigma"])
    case("joint outside limits", "\n".join([CSV_HEADER, "9,0,1,2,0,1,0,0,0"]) + "\n", ["row 1"])


# ---------------------------------------------------------------- model files

def model_cases(s):
    text = more_cases.good_model_text(s, "\n".join([CSV_HEADER] + CSV_ROWS) + "\n")
    lines = text.split("\n")

    def case(name, new_text, expect):
        p = s.file("bad.model.yaml", new_text)
        s.add("model %s" % name, ["predict", "--model", p, "--q", "0 0"], [esc(p)] + expect)

    subs = {
        "model bogus": (r"^model: .*$", "model: bogus", ["model"]),
        "kernel type bogus": (r"type: [\w-]+", "type: bogus", ["kernel.type"]),
        "kernel ard abc": (r"ard: \w+", "ard: abc", [r":\d+:"]),
        "outputs bogus": (r"^outputs: .*$", "outputs: bogus", ["outputs"]),
        "format bogus": (r"^format: .*$", "format: other", ["format"]),
        "version 2": (r"^version: .*$", "version: 2", ["format"]),
        "measurements empty": (r"^measurements:\n(  - .*\n)+", "measurements: []\n",
                               ["measurements"]),
        "kernel 1e308": (r"^  - \[[^\]\n]*\]$", "  - [1e308, 1e308, 1e308]",
                         ["kernels"]),
        "kernel -1e308": (r"^  - \[[^\]\n]*\]$", "  - [-1e308, -1e308, -1e308]",
                          ["kernels"]),
        "kernel wrong count": (r"^  - \[[^\]\n]*\]$", "  - [0, 0]", ["kernels"]),
        "kernel not numbers": (r"^  - \[[^\]\n]*\]$", "  - [a, b, c]", [r":\d+:"]),
        "kernels not a list": (r"^kernels:\n", "kernels: 3\nx_removed:\n", [r":\d+:"]),
        "gp approximation sparse": (r"^kernels:\n", "gp: {approximation: sparse}\nkernels:\n",
                                    ["gp.approximation"]),
        "gp inducing_points 0": (r"^kernels:\n", "gp: {approximation: inducing, "
                                 "inducing_points: 0}\nkernels:\n", ["gp.inducing_points"]),
        "gp inducing_points 2.5": (r"^kernels:\n", "gp: {approximation: inducing, "
                                   "inducing_points: 2.5}\nkernels:\n", ["gp.inducing_points"]),
        "gp exact with inducing_points": (r"^kernels:\n", "gp: {approximation: exact, "
                                          "inducing_points: 5}\nkernels:\n",
                                          ["gp.inducing_points"]),
        "gp inducing_selection random": (r"^kernels:\n", "gp: {approximation: inducing, "
                                         "inducing_points: 5, inducing_selection: random}\n"
                                         "kernels:\n", ["gp.inducing_selection",
                                                        "expected one of strided, pivoted-cholesky"]),
        "gp exact with inducing_selection": (r"^kernels:\n", "gp: {approximation: exact, "
                                             "inducing_selection: pivoted-cholesky}\nkernels:\n",
                                             ["gp.inducing_selection"]),
        "gp unknown key": (r"^kernels:\n", "gp: {approximation: inducing, inducing_points: 5, "
                           "m: 3}\nkernels:\n", ["unknown key 'm'"]),
    }
    for name, (rx, rep, expect) in subs.items():
        new, n = re.subn(rx, rep, text, count=1, flags=re.M)
        assert n == 1, name
        case(name, new, expect)
    mrow = next(i for i, l in enumerate(lines) if l.startswith("measurements:")) + 1
    row = lines[mrow]
    nums = row.strip()[3:-1].split(", ")
    row_mutations = {
        "zero quaternion": lambda v: v[:5] + ["0", "0", "0", "0"] + v[9:],
        "position 1e308": lambda v: v[:2] + ["1e308"] + v[3:],
        "q nan": lambda v: [".nan"] + v[1:],
        "short row": lambda v: v[:4],
        "word in row": lambda v: ["abc"] + v[1:],
    }
    for name, f in row_mutations.items():
        new = lines[:]
        new[mrow] = "  - [" + ", ".join(f(nums)) + "]"
        case(name, "\n".join(new), [":%d:" % (mrow + 1), "measurements"])
    for key in ("format", "model", "outputs", "kernel", "kernels", "base_urdf", "measurements"):
        i = next(k for k, l in enumerate(lines) if l.startswith(key + ":"))
        end = i + 1  # the key's block: the indented lines after it
        while end < len(lines) and lines[end].startswith(" "):
            end += 1
        case("missing %s" % key, "\n".join(lines[:i] + lines[end:]), [key])
        if lines[i].endswith(":") or lines[i].endswith("|"):
            continue  # a block: duplicating its first line alone is another error
        case("duplicate %s" % key, text + lines[i] + "\n", ["duplicate key"])
    case("unknown key", text + "extra: 1\n", ["extra"])
    case("truncated", text[:len(text) // 3], [r":\d+:"])
    case("base_urdf broken", text.replace("<robot", "<robbot", 1), ["base_urdf"])
    case("not yaml", "{{{{", [r":\d+:"])


# ---------------------------------------------------------------- journals

def journal_cases(s):
    scen, run_dir = more_cases.small_journal_run(s, scenario_text(s))

    def case(name, mutate, expect):
        s.counter += 1
        d = os.path.join(s.work, "c%04d" % s.counter, "run")
        shutil.copytree(run_dir, d)
        j = os.path.join(d, "journal.sqlite")
        mutate(j)
        s.add("journal %s" % name, ["run", "--resume", d, "--no-plots", "-q"],
              [r"journal\.sqlite"] + expect)

    def sql(statement):
        def f(path):
            db = sqlite3.connect(path)
            db.execute(statement)
            db.commit()
            db.close()
        return f

    def header(key, value):
        return sql("UPDATE header SET value = '%s' WHERE key = '%s'" % (value, key))

    for key, values in {"budget": ["abc", "-1", "0", "99999999999", "1e3", ""],
                        "seed": ["abc", "0", "-5"], "pool_size": ["abc", "1e20"],
                        "test_size": ["abc", "-2"]}.items():
        for v in values:
            case("header %s=%r" % (key, v), header(key, v), [key])
    case("format other", header("format", "other"), ["format"])
    case("no header", sql("DROP TABLE header"), ["header"])
    case("no measurements", sql("DROP TABLE measurements"), ["measurements"])
    case("header row missing", sql("DELETE FROM header WHERE key = 'budget'"), ["budget"])
    case("gap in rows", sql("DELETE FROM measurements WHERE idx = 1"), ["row"])
    case("nan pose", sql("UPDATE measurements SET X_meas_tool = X'%s' WHERE idx = 0" %
                         (struct.pack("<12d", *([float("nan")] * 12)).hex())), ["row 0"])
    case("short q", sql("UPDATE measurements SET q = X'0102' WHERE idx = 0"), ["row 0"])
    case("negative sigma", sql("UPDATE measurements SET sigma_position = -1 WHERE idx = 0"),
         ["row 0"])

    def truncate(path):
        sqlite3.connect(path).execute("PRAGMA wal_checkpoint(TRUNCATE)").connection.close()
        size = os.path.getsize(path)
        with open(path, "r+b") as f:
            f.truncate(size // 2)
        for sfx in ("-wal", "-shm"):
            if os.path.exists(path + sfx):
                os.remove(path + sfx)

    case("truncated", truncate, ["journal"])

    def garbage(path):
        for sfx in ("-wal", "-shm"):
            if os.path.exists(path + sfx):
                os.remove(path + sfx)
        with open(path, "wb") as f:
            f.write(b"not a database at all" * 100)

    case("garbage", garbage, ["journal"])
    case("removed", lambda p: os.remove(p), ["no journal"])
    s.add("journal new run into existing", ["run", scen, "--out", run_dir, "--no-plots", "-q"],
          [r"journal\.sqlite", "already exists"])


# ---------------------------------------------------------------- report folders

def report_cases(s):
    results = {
        "empty object": {},
        "list": [],
        "final a string": {"final": "x"},
        "scenario name a number": {"scenario": {"name": 3, "strategy": "a", "model": "b"},
                                   "initial": {}, "final": {}},
        "no timings": None,
    }
    good = {"scenario": {"name": "n", "strategy": "s", "model": "m"},
            "initial": {"num_measurements": 0, "position_rms": 1, "position_max": 1,
                        "rotation_rms": 1, "paper_norm": 1},
            "final": {"num_measurements": 3, "position_rms": 1, "position_max": 1,
                      "rotation_rms": 1, "paper_norm": 1},
            "stop_reason": "budget", "timings": {"total_seconds": 1}}
    results["no timings"] = {k: v for k, v in good.items() if k != "timings"}
    for field in ("position_rms", "num_measurements"):
        bad = json.loads(json.dumps(good))
        bad["final"][field] = "abc"
        results["final.%s a string" % field] = bad
    for name, content in results.items():
        p = s.file("results.json", json.dumps(content))
        s.add("report results %s" % name, ["report", os.path.dirname(p), "--no-plots"],
              [r"results\.json"])
    p = s.file("results.json", '{"final": ')
    s.add("report results truncated", ["report", os.path.dirname(p), "--no-plots"],
          [r"results\.json", "JSON"])
    sweeps = {"empty object": {}, "strategies a number": {"scenario": "x", "seeds": [1],
                                                          "strategies": 3},
              "seeds missing": {"scenario": "x", "strategies": {}},
              "runs_ok a string": {"scenario": "x", "seeds": [1],
                                   "strategies": {"a": {"runs_ok": "x"}}}}
    for name, content in sweeps.items():
        p = s.file("sweep.json", json.dumps(content))
        s.add("report sweep %s" % name, ["report", os.path.dirname(p), "--no-plots"],
              [r"sweep\.json"])
    plan = {"format": "twincal-sweep-plan-1", "scenario": "x", "scenario_file": "/x.yaml",
            "strategies": ["gp-ucb"], "seeds": 2, "budget": 0}
    plans = {"empty object": ({}, "field format"),
             "unknown strategy": (dict(plan, strategies=["gp-ucb", "nope"]),
                                  "field strategies: --strategies: unknown strategy 'nope'"),
             "seeds 0": (dict(plan, seeds=0), "field seeds"),
             "seeds a string": (dict(plan, seeds="2"), "field seeds: expected an integer"),
             "budget negative": (dict(plan, budget=-1), "field budget"),
             "scenario_file missing": ({k: v for k, v in plan.items() if k != "scenario_file"},
                                       "field scenario_file")}
    for name, (content, expect) in plans.items():
        p = s.file("sweep_plan.json", json.dumps(content))
        s.add("report sweep plan %s" % name, ["report", os.path.dirname(p), "--no-plots"],
              [r"sweep_plan\.json", re.escape(expect)])
        s.add("sweep-task plan %s" % name, ["sweep-task", os.path.dirname(p), "0"],
              [r"sweep_plan\.json", re.escape(expect)])
    p = s.file("sweep_plan.json", "{not json")
    s.add("report sweep plan not JSON", ["report", os.path.dirname(p), "--no-plots"],
          [r"sweep_plan\.json: not a JSON object"])
    p = s.file("sweep_plan.json", json.dumps(plan))
    s.add("sweep-task index past the plan", ["sweep-task", os.path.dirname(p), "2"],
          [r"index: 2 is past the plan's 2 tasks \(0\.\.1\)"])
    p = s.file("nothing.txt", "")
    s.add("sweep-task not a sweep", ["sweep-task", os.path.dirname(p), "0"],
          ["no sweep_plan.json here"])
    s.add("report empty folder", ["report", os.path.dirname(p), "--no-plots"],
          ["results.json"])


# ---------------------------------------------------------------- twin options

def twin_cases(s):
    robot = os.path.join(s.src, "urdf/planar2r.urdf")
    bad = {
        "not yaml": "{{{",
        "duplicate key": "seed: 1\nseed: 2\n",
        "unknown key": "sede: 1\n",
        "backlash width 10": "backlash:\n  - {joint: j1, width: 10}\n",
        "sensor sigma negative": "sensor: {sigma_position: -1}\n",
    }
    for name, text in bad.items():
        p = s.file("twin.yaml", text)
        s.add("twin options %s" % name, ["measure", "--robot", robot, "--twin", p,
                                         "--package-path", os.path.join(s.src, ".."),
                                         "--q", "0 0"], [esc(p)])


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    only = None
    if "--only" in sys.argv:
        only = sys.argv[sys.argv.index("--only") + 1]
        args.remove(only)
    exe, src, work = args[:3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    s = Suite(os.path.abspath(exe), os.path.abspath(src), os.path.abspath(work))
    for gen in (urdf_cases, dh_cases, scenario_cases, q_cases, csv_cases, model_cases,
                journal_cases, report_cases, twin_cases):
        gen(s)
    good_scenario = s.file("planar2r.yaml", scenario_text(s))
    more_cases.urdf_nan_cases(s)
    more_cases.dh_nan_cases(s)
    more_cases.flag_cases(s, good_scenario)
    more_cases.lander_cases(s)
    more_cases.twin_option_cases(s)
    more_cases.mesh_cases(s)
    more_cases.model_shape_cases(s, "\n".join([CSV_HEADER] + CSV_ROWS) + "\n")
    more_cases.journal_row_cases(s, scenario_text(s))
    more_cases.long_name_cases(s, scenario_text(s))
    third_cases.add_all(s, good_scenario, scenario_text(s), more_cases.good_model_text(
        s, "\n".join([CSV_HEADER] + CSV_ROWS) + "\n"))
    return s.run(only=only, listing="--list" in sys.argv, jobs=os.cpu_count() or 1)


if __name__ == "__main__":
    sys.exit(main())
