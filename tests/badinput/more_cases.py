# SPDX-License-Identifier: MIT
"""Second round of the bad-input suite (issue 16): kinds of bad input the first round
(badinput.py) does not make. NaN and infinity in every URDF and DH number, every numeric
flag of every command given NaN, infinity, a negative, an overflowing or a fractional value,
the fields of the lander scenarios and of the twin options, meshes with non-finite vertices
or bad face indices, model files of the wrong shape (and with physical terms), journals with
rows that do not fit the robot or the budget. Each case expects exit 2 and a message naming
the file and the line or field, as in badinput.py.
"""
import os
import re
import shutil
import sqlite3
import struct
import subprocess
import sys


def esc(path):
    return re.escape(os.path.basename(path))


# ---------------------------------------------------------------- NaN in URDF and DH numbers

URDF_ATTRS = ("xyz", "rpy", "value", "ixx", "iyy", "izz", "ixy", "ixz", "iyz", "lower",
              "upper", "effort", "velocity", "scale", "size", "radius", "length")


def urdf_nan_cases(s):
    """The first number of every numeric URDF attribute replaced by nan."""
    text = open(os.path.join(s.src, "urdf/planar2r.urdf")).read()
    lines = text.split("\n")
    for i, line in enumerate(lines):
        for m in re.finditer(r'\b(%s)="([^"]*)"' % "|".join(URDF_ATTRS), line):
            values = m.group(2).split()
            new = lines[:]
            new[i] = line[:m.start(2)] + " ".join(["nan"] + values[1:]) + line[m.end(2):]
            p = s.file("nan.urdf", "\n".join(new))
            s.add("urdf line %d %s first number nan" % (i + 1, m.group(1)),
                  ["fk", "--robot", p, "--q", "0 0"], [esc(p) + ":%d:" % (i + 1)])
    robot_end = text.rindex("</robot>")
    extra = {
        "lower above upper": ('<limit lower="-3.0" upper="3.0"', '<limit lower="2.0" upper="1.0"'),
        "negative mass": ('<mass value="7.634070148223198"/>', '<mass value="-1"/>'),
        "mesh scale 0": ('scale="1 1 1"', 'scale="0 0 0"'),
        "axis nan": ('<axis xyz="0 0 1"/>', '<axis xyz="nan 0 1"/>'),
    }
    for name, (old, new) in extra.items():
        assert old in text, name
        p = s.file("edge.urdf", text.replace(old, new, 1))
        s.add("urdf %s" % name, ["fk", "--robot", p, "--q", "0 0"], [esc(p) + r":\d+:"])
    sphere = ('<link name="c"><collision><geometry><sphere radius="-0.1"/></geometry>'
              '</collision></link><joint name="x" type="fixed"><parent link="link2"/>'
              '<child link="c"/></joint>\n')
    p = s.file("edge.urdf", text[:robot_end] + sphere + text[robot_end:])
    s.add("urdf negative sphere radius", ["fk", "--robot", p, "--q", "0 0"], [esc(p) + r":\d+:"])


def dh_nan_cases(s):
    """Every number of the DH YAML replaced by .nan and (for scalars) by -.inf."""
    text = open(os.path.join(s.src, "urdf/planar2r.dh.yaml")).read()
    lines = text.split("\n")
    for i, line in enumerate(lines):
        m = re.match(r"^(\s*-?\s*)(\w+): (\[[^\]]*\]|[-0-9.eE]+)(\s*#.*)?$", line)
        if not m:
            continue
        value = m.group(3)
        bads = ["[.nan" + value[value.index(",") :] if "," in value else "[.nan]"] \
            if value.startswith("[") else [".nan", "-.inf"]
        for bad in bads:
            new = lines[:]
            new[i] = m.group(1) + m.group(2) + ": " + bad
            p = s.file("nan.dh.yaml", "\n".join(new))
            shutil.copy(os.path.join(s.src, "urdf/planar2r.urdf"), os.path.dirname(p))
            s.add("dh line %d %s=%s" % (i + 1, m.group(2), bad),
                  ["fk", "--robot", p, "--q", "0 0"], [esc(p) + ":%d:" % (i + 1), m.group(2)])


# ---------------------------------------------------------------- every numeric flag

FLAG_VALUES = ("nan", "inf", "-inf", "-1", "1e400", "99999999999999999999", "1.5")


def flag_cases(s, scenario):
    robot = os.path.join(s.src, "urdf/planar2r.urdf")
    data = s.file("flags.csv", "q1,q2,x,y,z\n0,0,2,0,0\n0.1,0.2,1.9,0.3,0\n")
    never = os.path.join(s.work, "never")
    commands = {
        "run": ["run", scenario, "--no-plots", "-q", "--out", never],
        "sweep": ["sweep", scenario, "--no-plots", "-q", "--out", never],
        "calibrate": ["calibrate", "--robot", robot, "--data", data, "--out", never],
        "measure": ["measure", "--robot", robot, "--package-path", os.path.join(s.src, ".."),
                    "--q", "0 0"],
    }
    flags = [("run", "--budget"), ("run", "--seed"), ("run", "--pool-size"),
             ("run", "--test-size"), ("sweep", "--seeds"), ("sweep", "--jobs"),
             ("sweep", "--budget"), ("calibrate", "--max-gp-rows"), ("measure", "--seed")]
    already = {("run", "--budget", "-1"), ("sweep", "--jobs", "-1")}  # in badinput.py
    for cmd, flag in flags:
        for value in FLAG_VALUES:
            if (cmd, flag, value) in already:
                continue
            s.add("%s %s %s" % (cmd, flag, value), commands[cmd] + [flag, value],
                  [re.escape(flag)])


# ---------------------------------------------------------------- lander scenario fields

LANDER = {
    "lander_tracker.yaml": [
        ("encoder_offsets: [0.002,", "encoder_offsets: [.nan,", "encoder_offsets"),
        ("encoder_offsets: [0.002,", "encoder_offsets: [-.inf,", "encoder_offsets"),
        ("encoder_offsets: [0.002, -0.001, 0.0015, 0.0, -0.002, 0.001]",
         "encoder_offsets: [0.002]", "encoder_offsets"),
        ("encoder_offsets: [0.002,", "encoder_offsets: [[1],", "encoder_offsets"),
        ("xyz: [2.0,", "xyz: [.inf,", "xyz"),
        ("xyz: [2.0, 0.5, -0.3]", "xyz: [2.0, 0.5]", "xyz"),
        ("rpy: [0, 0, 0.3]", "rpy: [0, 0, .nan]", "rpy"),
        ("X_meas_base: {xyz:", "X_meas_base: {xzy:", "xzy"),
        ("range_fraction: 0.8", "range_fraction: 1.5", "range_fraction"),
        ("range_fraction: 0.8", "range_fraction: .nan", "range_fraction"),
        ("range_fraction: 0.8", "range_fraction: -0.1", "range_fraction"),
        ("sigma_position: 1.0e-5", "sigma_position: .inf", "sigma_position"),
        ("sigma_position: 1.0e-5", "sigma_position: .nan", "sigma_position"),
        ("estimate_X_meas_base: true", "estimate_X_meas_base: maybe",
         "estimate_X_meas_base"),
        ("points: 50", "points: 0", "points"),
        ("points: 50", "points: .nan", "points"),
        ("length: 0.4", "length: .nan", "length"),
        ("length: 0.4", "length: -.inf", "length"),
        ("center_q: [0.05,", "center_q: [.nan,", "center_q"),
        # fuzz_scenario: a scalar calibrator with a position sensor threw YAML::BadSubscript
        ("calibrator:\n  model: hybrid\n", "calibrator: 3\nx_calibrator:\n  model: hybrid\n",
         "calibrator"),
    ],
    "lander_backlash.yaml": [
        ("joints: [0, 0.002,", "joints: [.nan, 0.002,", "joints"),
        ("joints: [0, 0.002,", "joints: [-0.1, 0.002,", "joints"),
        ("joints: [0, 0.002,", "joints: [1e400, 0.002,", "joints"),
        ("joints: [0, 0.002, 0.002, 0.001, 0, 0]", "joints: [0, 0.002]", "joints"),
        ("joints: [0, 0.002, 0.002, 0.001, 0, 0]", "joints: 0.002", "joints"),
    ],
    "lander_payload.yaml": [
        ("stiffness: [0, 4.0e4,", "stiffness: [.nan, 4.0e4,", "stiffness"),
        ("stiffness: [0, 4.0e4,", "stiffness: [-4.0e4, 4.0e4,", "stiffness"),
        ("stiffness: [0, 4.0e4, 4.0e4, 2.0e4, 0, 0]", "stiffness: [0, 4.0e4]", "stiffness"),
        ("mass: 2.0", "mass: -2", "mass"),
        ("mass: 2.0", "mass: .inf", "mass"),
        ("mass: 2.0", "mass: .nan", "mass"),
        ("com: [0.1, 0, 0]", "com: [.nan, 0, 0]", "com"),
        ("com: [0.1, 0, 0]", "com: [0.1, 0]", "com"),
        ("com: [0.1, 0, 0]", "com: 3", "com"),
    ],
    "lander_ground.yaml": [
        ("ground_height: -0.3", "ground_height: .nan", "ground_height"),
        ("ground_height: -0.3", "ground_height: 1e400", "ground_height"),
        ("min: [-0.6, -0.6, -0.3]", "min: [.nan, -0.6, -0.3]", "min"),
        ("min: [-0.6, -0.6, -0.3]", "min: [-0.6, -0.6]", "min"),
        ("max: [-0.15, 0.6, 0.1]", "max: [-0.15, 0.6, .inf]", "max"),
        ("max: [-0.15, 0.6, 0.1]", "max: [-0.7, 0.6, 0.1]", "max"),
        ("keep_out:\n    - {min: [-0.6, -0.6, -0.3], max: [-0.15, 0.6, 0.1]}", "keep_out: 3",
         "keep_out"),
    ],
    "lander_bending.yaml": [
        ("stiffness: [0, 2.0e4,", "stiffness: [0, .inf,", "stiffness"),
    ],
}


def lander_cases(s):
    for name, mutations in LANDER.items():
        text = open(os.path.join(s.src, "scenarios", name)).read()
        text = text.replace("../urdf/", os.path.join(s.src, "urdf") + "/")
        for old, new, field in mutations:
            assert old in text, (name, old)
            p = s.file(name, text.replace(old, new, 1))
            s.add("scenario %s %s" % (name, new.split("\n")[0]), ["validate", p],
                  [esc(p) + r":\d+:", field])


# ---------------------------------------------------------------- twin options fields

TWIN_OPTIONS = {
    "simulation dt nan": ("simulation: {dt: .nan}\n", "simulation.dt"),
    "simulation dt 0": ("simulation: {dt: 0}\n", "simulation.dt"),
    "simulation dt -1": ("simulation: {dt: -1}\n", "simulation.dt"),
    "simulation max_steps 1e12": ("simulation: {max_steps: 1000000000000}\n",
                                  "simulation.max_steps"),
    "simulation max_steps 2e9": ("simulation: {max_steps: 2000000000}\n",
                                 "simulation.max_steps"),
    "simulation settle_steps -1": ("simulation: {settle_steps: -1}\n", "simulation.settle_steps"),
    "simulation solver_iterations 2e9": ("simulation: {solver_iterations: 2000000000}\n",
                                         "simulation.solver_iterations"),
    "simulation gravity nan": ("simulation: {gravity: [.nan, 0, -9.81]}\n",
                               "simulation.gravity"),
    "simulation gravity short": ("simulation: {gravity: [0, -9.81]}\n", "simulation.gravity"),
    "simulation settle bogus": ("simulation: {settle: bogus}\n", "simulation.settle"),
    "sensor sigma_position inf": ("sensor: {sigma_position: .inf}\n", "sensor.sigma_position"),
    "sensor sigma_rotation nan": ("sensor: {sigma_rotation: .nan}\n",
                                     "sensor.sigma_rotation"),
    "sensor X_meas_base nan": ("sensor: {X_meas_base: {xyz: [.nan, 0, 0]}}\n",
                                  "sensor.X_meas_base"),
    "keep_out size negative": ("environment: {keep_out: [{size: [-1, 1, 1]}]}\n",
                               r"environment.keep_out\[0\].size"),
    "keep_out size missing": ("environment: {keep_out: [{xyz: [0, 0, 0]}]}\n",
                              r"environment.keep_out\[0\].size"),
    "ground height nan": ("environment: {ground: {height: .nan}}\n", "environment.ground.height"),
    "payload mass -1": ("payload: {mass: -1}\n", "payload.mass"),
    "payload p_tool_com inf": ("payload: {mass: 1, p_tool_com: [0, .inf, 0]}\n",
                                "payload.p_tool_com"),
    "backlash width nan": ("backlash:\n  - {joint: j1, width: .nan}\n", r"backlash\[0\].width"),
    "backlash damping -1": ("backlash:\n  - {joint: j1, width: 0.001, damping: -1}\n",
                            r"backlash\[0\].damping"),
    "backlash joint ghost": ("backlash:\n  - {joint: ghost, width: 0.001}\n",
                             r"backlash\[0\].joint"),
    "bending stiffness -1": ("bending:\n  - {link: link1, stiffness: -1}\n",
                             r"bending\[0\].stiffness"),
    "encoder_offsets bound nan": ("encoder_offsets: {bound: .nan}\n", "encoder_offsets.bound"),
    "encoder_offsets values short": ("encoder_offsets: {values: [0.001]}\n",
                                     "encoder_offsets.values"),
}


def twin_option_cases(s):
    robot = os.path.join(s.src, "urdf/planar2r.urdf")
    for name, (text, field) in TWIN_OPTIONS.items():
        p = s.file("twin.yaml", text)
        s.add("twin options %s" % name, ["measure", "--robot", robot, "--twin", p,
                                         "--package-path", os.path.join(s.src, ".."),
                                         "--q", "0 0"], [esc(p), field])


# ---------------------------------------------------------------- meshes

def mesh_cases(s):
    text = open(os.path.join(s.src, "urdf/planar2r.urdf")).read()

    def robot_with(mesh_name, mesh_bytes):
        p = s.file("arm.urdf", text.replace(
            "package://twincal/meshes/planar2r/link1.stl", mesh_name).replace(
            "package://twincal/meshes/", "file://" + os.path.join(s.src, "meshes") + "/"))
        with open(os.path.join(os.path.dirname(p), mesh_name), "wb") as f:
            f.write(mesh_bytes)
        return p

    def stl(vertex, count=None, n=2):
        tri = struct.pack("<12fH", 0, 0, 1, *vertex, 0.01, 0, 0, 0, 0.01, 0, 0)
        return b"\0" * 80 + struct.pack("<I", n if count is None else count) + tri * n

    nan, inf = float("nan"), float("inf")
    ascii_nan = b"solid x\nfacet normal 0 0 1\nouter loop\nvertex nan 0 0\nvertex 0.01 0 0\n" \
                b"vertex 0 0.01 0\nendloop\nendfacet\nendsolid x\n"
    obj_nan = b"v nan 0 0\nv 0.01 0 0\nv 0 0.01 0\nf 1 2 3\n"
    obj_index = b"v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nf 1 2 99\n"
    cases = {
        "mesh binary stl nan vertex": ("nan.stl", stl((nan, 0, 0))),
        "mesh binary stl inf vertex": ("inf.stl", stl((0, inf, 0))),
        "mesh binary stl count past the data": ("short.stl", stl((0, 0, 0), count=1000)),
        "mesh ascii stl nan vertex": ("nan_ascii.stl", ascii_nan),
        "mesh obj nan vertex": ("nan.obj", obj_nan),
        "mesh obj face index 99 of 3": ("index.obj", obj_index),
    }
    for name, (mesh, data) in cases.items():
        p = robot_with(mesh, data)
        s.add(name, ["measure", "--robot", p, "--package-path", os.path.join(s.src, ".."),
                     "--q", "0 0"], [re.escape(mesh)])


# ---------------------------------------------------------------- model files of the wrong shape

def good_model_text(s, csv_text):
    """A hybrid model file of the 2R arm calibrated on csv_text (the file every model case
    breaks); exits the suite when it cannot be made."""
    robot = os.path.join(s.src, "urdf/planar2r.urdf")
    data = s.file("good.csv", csv_text)
    out = os.path.join(os.path.dirname(data), "model")
    r = subprocess.run([s.exe, "calibrate", "--robot", robot, "--data", data, "--model",
                        "hybrid", "--out", out], capture_output=True, text=True)
    if r.returncode != 0:
        print("badinput: cannot make the model file: " + r.stdout + r.stderr)
        sys.exit(1)
    return open(os.path.join(out, "model.yaml")).read()


def model_shape_cases(s, csv_text):
    text = good_model_text(s, csv_text)
    # Physical terms (written only when estimated non-zero): a small payload, the nominal
    # robot being base_urdf itself. The file must load before it is broken.
    lines = text.split("\n")
    i = lines.index("base_urdf: |") + 1
    urdf = []
    while lines[i].startswith("  "):
        urdf.append("  " + lines[i])
        i += 1
    phi = ["0"] * 12
    phi[8] = "0.5"  # layout 4 n + 4 (n = 2): payload mass at 3 n
    physics = ["physics:", "  gravity: [0, 0, -9.81]", "  phi: [%s]" % ", ".join(phi),
               "  nominal_urdf: |"] + urdf
    text = "\n".join(lines[:i] + physics + lines[i:])
    good = s.file("physics.model.yaml", text)
    r = subprocess.run([s.exe, "predict", "--model", good, "--q", "0 0"], capture_output=True,
                       text=True)
    if r.returncode != 0:
        print("badinput: the model file with physics does not load: " + r.stdout + r.stderr)
        sys.exit(1)

    def case(name, new_text, expect):
        assert new_text != text, name
        p = s.file("shape.model.yaml", new_text)
        s.add("model %s" % name, ["predict", "--model", p, "--q", "0 0"], [esc(p)] + expect)

    def sub(rx, rep):
        new, n = re.subn(rx, rep, text, count=1, flags=re.M)
        assert n == 1, rx
        return new

    first_row = r"^(measurements:\n  - \[[^\]\n]*)\]$"
    case("measurement row with an extra value", sub(first_row, r"\1, 0]"),
         [r":\d+:", r"measurements\[0\]"])
    case("measurement row nested", sub(r"^measurements:\n  - \[([^\]\n]*)\]$",
                                       r"measurements:\n  - [[\1]]"), [r":\d+:"])
    case("measurements a mapping", sub(r"^measurements:\n", "measurements: {a: 1}\nx_rows:\n"),
         [r":\d+:"])
    case("one kernel too many", sub(r"^kernels:\n", "kernels:\n  - [0, 0, 0]\n"),
         ["kernels"])
    case("kernel shared true", sub(r"shared: false", "shared: true"), ["kernels"])
    case("kernel ard true", sub(r"ard: false", "ard: true"), ["kernels"])
    case("physics phi nan", sub(r"^(  phi: \[)[^,\]]*", r"\1.nan"), ["physics"])
    case("physics phi 1e300", sub(r"^(  phi: \[)[^,\]]*", r"\g<1>1e300"), ["physics"])
    case("physics phi short", sub(r"^  phi: \[.*\]$", "  phi: [0, 0]"), ["physics"])
    case("physics gravity inf", sub(r"^  gravity: \[[^\]]*\]$", "  gravity: [0, 0, .inf]"),
         ["physics"])
    case("physics gravity short", sub(r"^  gravity: \[[^\]]*\]$", "  gravity: [0, 0]"),
         ["physics"])
    case("physics not a mapping", sub(r"^physics:\n", "physics: 3\nx_physics:\n"), ["physics"])


# ---------------------------------------------------------------- journals with bad rows

def copy_with_sql(s, folder, leaf, statements):
    """A copy of run or session `folder` in a fresh case folder (as .../LEAF) whose
    journal.sqlite has had the SQL `statements` applied; returns the copy's path."""
    s.counter += 1
    d = os.path.join(s.work, "c%04d" % s.counter, leaf)
    shutil.copytree(folder, d)
    db = sqlite3.connect(os.path.join(d, "journal.sqlite"))
    for st in statements:
        db.execute(st)
    db.commit()
    db.close()
    return d


def small_journal_run(s, scenario_text):
    """A 3-measurement run of the scenario text, to copy and corrupt: (scenario, run folder)."""
    scen = s.file("planar2r.yaml", scenario_text)
    run_dir = os.path.join(os.path.dirname(scen), "run")
    r = subprocess.run([s.exe, "run", scen, "--out", run_dir, "--budget", "3", "--test-size",
                        "5", "--pool-size", "200", "--no-plots", "-q"], capture_output=True,
                       text=True)
    if r.returncode != 0:
        print("badinput: cannot make the journal: " + r.stdout + r.stderr)
        sys.exit(1)
    return scen, run_dir


def journal_row_cases(s, scenario_text):
    scen, run_dir = small_journal_run(s, scenario_text)

    def case(name, statements, expect, with_scenario=False):
        d = copy_with_sql(s, run_dir, "run", statements)
        argv = ["run", "--resume", d, "--no-plots", "-q"]
        s.add("journal %s" % name, argv + ([scen] if with_scenario else []),
              [r"journal\.sqlite"] + expect)

    def blob(values):
        return "X'%s'" % struct.pack("<%dd" % len(values), *values).hex()

    rows = "UPDATE measurements SET q = %s"
    case("q of 3 joints in every row", [rows % blob([0.1, 0.2, 0.3])], ["row 0", "joint"])
    case("q of 1 joint in every row", [rows % blob([0.1])], ["row 0", "joint"])
    case("q of 1 joint in every row, scenario given", [rows % blob([0.1])], ["row 0", "joint"],
         with_scenario=True)
    case("q outside the joint limits", [rows % blob([9.0, 0.0]) + " WHERE idx = 1"],
         ["row 1", "limit"])
    case("q nan", [rows % blob([float("nan"), 0.0]) + " WHERE idx = 2"], ["row 2"])
    case("more rows than the budget",
         ["INSERT INTO measurements SELECT idx + 3, q, X_meas_tool, position_only, "
          "sigma_position, sigma_rotation FROM measurements"], ["budget"])
    case("sigma_rotation inf", ["UPDATE measurements SET sigma_rotation = 9e999 WHERE idx = 0"],
         ["row 0"])
    zero_rotation = [1.0, 0.5, 0.0] + [0.0] * 9  # translation, then R column-major
    case("pose with a zero rotation",
         ["UPDATE measurements SET X_meas_tool = %s WHERE idx = 1" % blob(zero_rotation)],
         ["row 1", "rotation"])
    case("pose blob of 11 numbers",
         ["UPDATE measurements SET X_meas_tool = %s WHERE idx = 0" % blob([0.0] * 11)],
         ["row 0"])
    case("scenario text not yaml",
         ["UPDATE header SET value = '{{{' WHERE key = 'scenario_text'"], ["scenario_text"])
    case("scenario text an unknown field",
         ["UPDATE header SET value = 'nmae: x' WHERE key = 'scenario_text'"], ["scenario_text"])


# ---------------------------------------------------------------- names the file system refuses

def long_name_cases(s, scenario_text):
    """A path component past NAME_MAX (255 bytes): the file system cannot look it up at all."""
    long = "x" * 300
    text = scenario_text.replace("planar2r.bounds.yaml", long + ".yaml")
    p = s.file("long.yaml", text)
    s.add("scenario bounds file name of 300 bytes", ["validate", p],
          [esc(p) + r":\d+:", "distortions.geometric.bounds"])
    text = scenario_text.replace("planar2r.dh.yaml", long + ".dh.yaml")
    p = s.file("long.yaml", text)
    s.add("scenario robot file name of 300 bytes", ["validate", p], [esc(p) + r":\d+:", "robot"])
    good = s.file("planar2r.yaml", scenario_text)
    s.add("run --out name of 300 bytes", ["run", good, "--no-plots", "-q", "--out",
                                          os.path.join(s.work, long)], ["--out"])
    s.add("run --resume name of 300 bytes", ["run", "--resume", os.path.join(s.work, long)],
          ["--resume"])
