#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Generates the paper's three arms: urdf/<arm>.dh.yaml, urdf/<arm>.urdf,
urdf/<arm>.bounds.yaml and meshes/<arm>/*.stl, then checks them.

Arms: planar2r (section IV-A), wam7 and oceanwaters6 (Table I of Das and Burdick).
Standard DH (the paper's first equation): T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i).

DH to URDF mapping. With C_i = Tz(d_i) Tx(a_i) Rx(alpha_i) and C_0 = identity (the base
transform), joint i is revolute about z with origin C_{i-1}, i.e. xyz = "a_{i-1} 0 d_{i-1}",
rpy = "alpha_{i-1} 0 0", and a fixed joint from link n to `tool` has origin C_n. Link i's
frame is DH frame i-1 rotated by theta_i (the joint frame), so DH frame i = link i * C_i.

Inertials: the URDF and the DH YAML give COM and inertia (about the COM) in the same body
frame, the link (joint) frame of robot_model.h, which is what kinematics/src/dh_yaml.cc
loads into Inertial::p_body_com / I_com_body. (robot_io.h's comment says "DH frame i axes";
that differs from the loader: inertial_in_dh() converts to DH frame i if ever needed.)

Usage: python3 scripts/make_arms.py [--root DIR]   (needs numpy; PyYAML only for a check)
"""

import argparse
import math
import os
import struct
import sys
import xml.etree.ElementTree as ET

import numpy as np

PI = math.pi
AL_DENSITY = 2700.0  # kg/m^3, aluminium 6061
CYL_SIDES = 24  # facets around a mesh cylinder: 4 * 24 = 96 triangles, 4884 bytes


# --------------------------------------------------------------------------- transforms
def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float)


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=float)


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float)


def hom(R=None, p=None):
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def dh_c(d, a, alpha):
    """C = Tz(d) Tx(a) Rx(alpha): translation (a, 0, d), then rotation Rx(alpha)."""
    return hom(rot_x(alpha), [a, 0.0, d])


def dh_t(theta, d, a, alpha):
    """The paper's first equation, written as four factors."""
    return hom(rot_z(theta)) @ hom(None, [0, 0, d]) @ hom(None, [a, 0, 0]) @ hom(rot_x(alpha))


def rpy_matrix(r, p, y):
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def matrix_rpy(R):
    sp = max(-1.0, min(1.0, -R[2, 0]))
    p = math.asin(sp)
    if abs(math.cos(p)) > 1e-9:
        r = math.atan2(R[2, 1], R[2, 2])
        y = math.atan2(R[1, 0], R[0, 0])
    else:
        r = math.atan2(-R[1, 2], R[1, 1])
        y = 0.0
    return r, p, y


def rot_z_to(u):
    """A rotation taking the z axis onto the unit vector u."""
    u = np.asarray(u, dtype=float) / np.linalg.norm(u)
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ u)
    if c > 1.0 - 1e-15:
        return np.eye(3)
    if c < -1.0 + 1e-15:
        return rot_x(PI)
    k = np.cross(z, u)
    k /= np.linalg.norm(k)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    ang = math.acos(c)
    return np.eye(3) + math.sin(ang) * K + (1 - math.cos(ang)) * (K @ K)


def num(x):
    """Full double precision, shortest round-trip text; no negative zero, no 1e-17 noise."""
    x = float(x)
    if abs(x) < 1e-14:  # rounding noise of the frame changes (real figures are >= 1e-6)
        return "0"
    return repr(x)


def nums(v):
    return " ".join(num(x) for x in v)


# --------------------------------------------------------------------------- mass models
def cylinder_inertia(mass, length, r_out, r_in=0.0):
    """Inertia about the COM of a solid (r_in = 0) or hollow cylinder along z."""
    rr = r_out * r_out + r_in * r_in
    izz = 0.5 * mass * rr
    ixx = mass * (3.0 * rr + length * length) / 12.0
    return np.diag([ixx, ixx, izz])


class Part:
    """A cylinder of the mass model from p0 to p1 (link frame), solid or hollow."""

    def __init__(self, p0, p1, r_out, r_in=0.0, mass=None):
        self.p0 = np.asarray(p0, dtype=float)
        self.p1 = np.asarray(p1, dtype=float)
        self.r_out, self.r_in = r_out, r_in
        length = np.linalg.norm(self.p1 - self.p0)
        if mass is None:  # aluminium
            mass = AL_DENSITY * PI * (r_out**2 - r_in**2) * length
        self.mass = mass

    def com(self):
        return 0.5 * (self.p0 + self.p1)

    def inertia(self):
        d = self.p1 - self.p0
        length = np.linalg.norm(d)
        R = rot_z_to(d) if length > 0 else np.eye(3)
        return R @ cylinder_inertia(self.mass, length, self.r_out, self.r_in) @ R.T


def combine(parts):
    m = sum(p.mass for p in parts)
    c = sum(p.mass * p.com() for p in parts) / m
    inertia = np.zeros((3, 3))
    for p in parts:
        r = p.com() - c
        inertia += p.inertia() + p.mass * ((r @ r) * np.eye(3) - np.outer(r, r))
    inertia = 0.5 * (inertia + inertia.T)
    return m, c, inertia


# --------------------------------------------------------------------------- arm specs
class Collider:
    """A cylinder collider from p0 to p1 in the link frame."""

    def __init__(self, p0, p1, radius):
        self.p0 = np.asarray(p0, dtype=float)
        self.p1 = np.asarray(p1, dtype=float)
        self.radius = radius

    def length(self):
        return float(np.linalg.norm(self.p1 - self.p0))


def along_offset(row, radius, trim0=0.0, trim1=0.0, shift=(0.0, 0.0, 0.0)):
    """Collider on the link's offset segment, from the link origin to (a, 0, d), with the
    ends trimmed by trim0/trim1 (m) and the whole shifted by `shift` (link frame)."""
    d, a, _ = row
    end = np.array([a, 0.0, d])
    length = np.linalg.norm(end)
    u = end / length
    s = np.asarray(shift, dtype=float)
    return Collider(trim0 * u + s, (length - trim1) * u + s, radius)


def on_z(z0, z1, radius, center=(0.0, 0.0, 0.0)):
    """A cylinder along the link's z (joint) axis from z0 to z1 around `center`."""
    c = np.asarray(center, dtype=float)
    return Collider(c + [0, 0, z0], c + [0, 0, z1], radius)


def part_z(z0, z1, r_out, mass=None, center=(0.0, 0.0, 0.0), r_in=0.0):
    c = np.asarray(center, dtype=float)
    return Part(c + [0, 0, z0], c + [0, 0, z1], r_out, r_in, mass)


def seg_end(row):
    d, a, _ = row
    return np.array([a, 0.0, d])


def planar2r():
    rows = [(0.0, 1.0, 0.0), (0.0, 1.0, 0.0)]
    r = 0.03
    bodies = []
    # base: aluminium pedestal below the base origin
    bodies.append(dict(parts=[part_z(-0.10, -0.04, 0.05)], collider=on_z(-0.10, -0.04, 0.05)))
    for i, row in enumerate(rows):
        bar = Part([0, 0, 0], seg_end(row), r)  # uniform solid aluminium bar, 1 m, d = 60 mm
        col = along_offset(row, r, trim0=0.0 if i == 0 else 0.02, trim1=0.02 if i == 0 else 0.0)
        bodies.append(dict(parts=[bar], collider=col, radius=r))
    return dict(
        name="planar2r",
        rows=rows,
        limits=[(-3.0, 3.0)] * 2,
        velocity=[2.0, 2.0],
        effort=[50.0, 50.0],
        bodies=bodies,
        bounds=[(0.1, 0.2, 0.1)] * 2,
    )


def wam7():
    rows = [
        (0.0, 0.0, -PI / 2),
        (0.0, 0.0, PI / 2),
        (0.55, 0.045, -PI / 2),
        (0.0, -0.045, PI / 2),
        (0.3, 0.0, -PI / 2),
        (0.0, 0.0, PI / 2),
        (0.06, 0.0, 0.0),
    ]
    c4 = dh_c(*rows[3])
    fore0 = c4[:3, 3]  # DH frame 4 origin in the link-4 frame
    fore_u = c4[:3, 2]  # forearm direction (z4) in the link-4 frame
    bodies = [
        # base: J2 axis 0.346 m above the mounting plate; Barrett base mass 9.97 kg
        dict(parts=[part_z(-0.346, -0.18, 0.10, 9.97)], collider=on_z(-0.346, -0.24, 0.06)),
        # link 1: shoulder yaw housing below the shoulder centre
        dict(parts=[part_z(-0.20, 0.0, 0.09, 8.39)], collider=on_z(-0.20, -0.08, 0.06),
             radius=0.06),
        # link 2: shoulder pitch housing along the J2 axis
        dict(parts=[part_z(-0.10, 0.10, 0.07, 4.85)], collider=on_z(-0.07, 0.07, 0.05),
             radius=0.05),
        # link 3: upper arm, shoulder centre to elbow
        dict(parts=[Part([0, 0, 0], seg_end(rows[2]), 0.045, mass=1.73)],
             collider=along_offset(rows[2], 0.05, trim0=0.12, trim1=0.07), radius=0.05),
        # link 4: elbow (1.0 kg along J4) and forearm tube (1.4 kg along z4, first 0.26 m)
        dict(parts=[part_z(-0.06, 0.06, 0.05, 1.0, center=0.5 * fore0),
                    Part(fore0, fore0 + 0.26 * fore_u, 0.04, mass=1.40)],
             collider=along_offset(rows[3], 0.05), radius=0.05),
        # link 5: wrist yaw piece at the distal end of its 0.3 m segment; the forearm collider
        # (axisymmetric about J5) sits on this link's offset
        dict(parts=[part_z(0.24, 0.30, 0.04, 0.12)],
             collider=along_offset(rows[4], 0.045, trim0=0.07, trim1=0.08), radius=0.045),
        # link 6: wrist pitch housing along J6
        dict(parts=[part_z(-0.05, 0.05, 0.045, 0.42)], collider=on_z(-0.05, 0.05, 0.04),
             radius=0.04),
        # link 7: tool flange
        dict(parts=[part_z(0.02, 0.06, 0.04, 0.07)],
             collider=along_offset(rows[6], 0.04, trim0=0.02), radius=0.04),
    ]
    return dict(
        name="wam7",
        rows=rows,
        # Barrett WAM published joint ranges (rad)
        limits=[(-2.6, 2.6), (-2.0, 2.0), (-2.8, 2.8), (-0.9, 3.1), (-4.76, 1.24),
                (-1.6, 1.6), (-3.0, 3.0)],
        velocity=[2.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0],  # estimates
        effort=[60.0, 60.0, 30.0, 30.0, 10.0, 10.0, 3.0],  # estimates
        bodies=bodies,
        bounds=[(0.01, 0.01, 0.2), (0.02, 0.03, 0.2), (0.2, 0.01, 0.3), (0.03, 0.01, 0.2),
                (0.2, 0.07, 0.1), (0.04, 0.1, 0.1), (0.06, 0.01, 0.3)],
    )


OW_TUBE_R = 0.03  # outer radius, m
OW_TUBE_WALL = 0.002  # wall thickness, m


def oceanwaters6():
    rows = [
        (0.0, 0.16, PI / 2),
        (0.0, 0.37, 0.0),
        (0.0, 0.05, PI),
        (-0.15, 0.463, 0.0),
        (0.0, -0.238, 0.0),
        (0.0, 0.225, PI / 2),
    ]
    r = OW_TUBE_R
    tube = lambda row: Part([0, 0, 0], seg_end(row), r, r - OW_TUBE_WALL)  # noqa: E731
    # Joints 2..6 are parallel (alpha2 = alpha4 = alpha5 = 0, alpha3 = pi) and a5 < 0 folds
    # link 5 back along link 4, so at q = 0 links 4, 5, 6 lie on one line. The colliders of
    # links 5 and 6 are stacked along their (parallel) joint axes to keep the zero pose free.
    trims = [(0.0, 0.0), (0.0, 0.02), (0.0, 0.0), (0.03, 0.03), (0.0, 0.0), (0.0, 0.0)]
    shifts = [(0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, -0.035), (0, 0, -0.075)]
    bodies = [dict(parts=[part_z(-0.12, -0.05, 0.05)], collider=on_z(-0.12, -0.05, 0.05))]
    for row, (t0, t1), s in zip(rows, trims, shifts):
        bodies.append(dict(parts=[tube(row)], collider=along_offset(row, r, t0, t1, s),
                           radius=r))
    return dict(
        name="oceanwaters6",
        rows=rows,
        # estimates for a lander arm (shoulder yaw, shoulder pitch, proximal pitch, distal
        # pitch, hand yaw, scoop yaw); not published figures
        limits=[(-1.8, 1.8), (-1.6, 1.6), (-2.8, 2.8), (-2.8, 2.8), (-3.1, 3.1), (-3.1, 3.1)],
        velocity=[0.5] * 6,  # estimates
        effort=[30.0, 60.0, 40.0, 20.0, 10.0, 10.0],  # estimates
        bodies=bodies,
        bounds=[(0.01, 0.1, 0.2), (0.02, 0.1, 0.2), (0.06, 0.02, 0.3), (0.01, 0.1, 0.2),
                (0.04, 0.1, 0.1), (0.06, 0.02, 0.1)],
    )


# --------------------------------------------------------------------------- outputs
def link_names(n):
    return ["base"] + ["link%d" % (i + 1) for i in range(n)]


def cylinder_mesh(radius, length, sides=CYL_SIDES):
    """Closed cylinder along z, centred at the origin: list of (normal, v0, v1, v2)."""
    h = 0.5 * length
    ang = [2 * PI * k / sides for k in range(sides)]
    ring = [(radius * math.cos(a), radius * math.sin(a)) for a in ang]
    tris = []
    for k in range(sides):
        x0, y0 = ring[k]
        x1, y1 = ring[(k + 1) % sides]
        b0, b1, t0, t1 = (x0, y0, -h), (x1, y1, -h), (x0, y0, h), (x1, y1, h)
        tris += [(b0, b1, t1), (b0, t1, t0)]  # side, counter-clockwise seen from outside
        tris.append(((0.0, 0.0, h), t0, t1))  # top cap
        tris.append(((0.0, 0.0, -h), b1, b0))  # bottom cap
    out = []
    for v0, v1, v2 in tris:
        a, b, c = np.array(v0), np.array(v1), np.array(v2)
        nrm = np.cross(b - a, c - a)
        nrm /= np.linalg.norm(nrm)
        out.append((nrm, a, b, c))
    return out


def write_stl(path, tris, header):
    with open(path, "wb") as f:
        f.write(header.encode("ascii")[:80].ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for nrm, a, b, c in tris:
            f.write(struct.pack("<12fH", *nrm, *a, *b, *c, 0))


def read_stl(path):
    with open(path, "rb") as f:
        data = f.read()
    (count,) = struct.unpack_from("<I", data, 80)
    assert len(data) == 84 + 50 * count, path
    tris = []
    for k in range(count):
        v = struct.unpack_from("<12f", data, 84 + 50 * k)
        tris.append(np.array(v[3:], dtype=float).reshape(3, 3))
    return tris


def collider_pose(col):
    """Origin (xyz, rpy) of a z-aligned centred cylinder placed on the collider segment."""
    mid = 0.5 * (col.p0 + col.p1)
    R = rot_z_to(col.p1 - col.p0)
    return mid, matrix_rpy(R)


def inertial_in_link(body):
    return combine(body["parts"])


def write_urdf(arm, root):
    n = len(arm["rows"])
    names = link_names(n)
    name = arm["name"]
    L = []
    L.append('<?xml version="1.0"?>')
    L.append("<!-- Generated by scripts/make_arms.py; do not edit by hand. Nominal DH of Das and")
    L.append("     Burdick (Table I / section IV-A); joint i origin = C_{i-1}, tool origin = C_n,")
    L.append("     C_i = Tz(d_i) Tx(a_i) Rx(alpha_i). See urdf/README.md. -->")
    L.append('<robot name="%s">' % name)
    for i, body in enumerate(arm["bodies"]):
        m, c, inertia = inertial_in_link(body)
        col = body["collider"]
        xyz, rpy = collider_pose(col)
        uri = "package://twincal/meshes/%s/%s.stl" % (name, names[i])
        L.append('  <link name="%s">' % names[i])
        L.append("    <inertial>")
        L.append('      <origin xyz="%s" rpy="0 0 0"/>' % nums(c))
        L.append('      <mass value="%s"/>' % num(m))
        L.append('      <inertia ixx="%s" ixy="%s" ixz="%s" iyy="%s" iyz="%s" izz="%s"/>'
                 % tuple(num(v) for v in (inertia[0, 0], inertia[0, 1], inertia[0, 2],
                                          inertia[1, 1], inertia[1, 2], inertia[2, 2])))
        L.append("    </inertial>")
        for tag in ("visual", "collision"):
            L.append("    <%s>" % tag)
            L.append('      <origin xyz="%s" rpy="%s"/>' % (nums(xyz), nums(rpy)))
            L.append('      <geometry><mesh filename="%s" scale="1 1 1"/></geometry>' % uri)
            L.append("    </%s>" % tag)
        L.append("  </link>")
        if i == 0:
            continue
        j = i - 1  # joint index 0..n-1
        if j == 0:
            oxyz, orpy = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        else:
            d, a, alpha = arm["rows"][j - 1]
            oxyz, orpy = (a, 0.0, d), (alpha, 0.0, 0.0)
        lo, hi = arm["limits"][j]
        L.append('  <joint name="j%d" type="revolute">' % (j + 1))
        L.append('    <parent link="%s"/>' % names[i - 1])
        L.append('    <child link="%s"/>' % names[i])
        L.append('    <origin xyz="%s" rpy="%s"/>' % (nums(oxyz), nums(orpy)))
        L.append('    <axis xyz="0 0 1"/>')
        L.append('    <limit lower="%s" upper="%s" effort="%s" velocity="%s"/>'
                 % (num(lo), num(hi), num(arm["effort"][j]), num(arm["velocity"][j])))
        L.append("  </joint>")
    d, a, alpha = arm["rows"][-1]
    L.append('  <joint name="tool_joint" type="fixed">')
    L.append('    <parent link="%s"/>' % names[-1])
    L.append('    <child link="tool"/>')
    L.append('    <origin xyz="%s" rpy="%s"/>' % (nums((a, 0.0, d)), nums((alpha, 0.0, 0.0))))
    L.append("  </joint>")
    L.append('  <link name="tool"/>')
    L.append("</robot>")
    path = os.path.join(root, "urdf", name + ".urdf")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")
    return path


def inertial_in_dh(arm, i):
    """Mass, COM and inertia of body i (1..n) in DH frame i axes."""
    m, c, inertia = inertial_in_link(arm["bodies"][i])
    C = dh_c(*arm["rows"][i - 1])
    R = C[:3, :3]
    c_dh = R.T @ (c - C[:3, 3])
    return m, c_dh, R.T @ inertia @ R


def ylist(v):
    return "[" + ", ".join(num(x) for x in v) + "]"


def write_dh_yaml(arm, root):
    name = arm["name"]
    n = len(arm["rows"])
    names = link_names(n)
    L = [
        "# Generated by scripts/make_arms.py; do not edit by hand.",
        "# Nominal standard DH (T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)) of Das and Burdick,",
        "# Table I / section IV-A. Format: kinematics/include/twincal/kinematics/robot_io.h.",
        "# mass/com/inertia: body moved by joint i; com and inertia (about the COM) in the body",
        "# frame = joint frame (DH frame i-1 rotated by theta_i), the same values as urdf/%s.urdf." % name,
        "# Figures and estimates: urdf/README.md.",
        "name: %s" % name,
        "convention: standard_dh",
        "base_link: base",
        "tool_link: tool",
        "base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}",
        "tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}",
        "geometry: %s.urdf   # collision and visual shapes (the radius cylinders are a fallback)" % name,
        "joints:",
    ]
    for j, (d, a, alpha) in enumerate(arm["rows"]):
        m, c, inertia = inertial_in_link(arm["bodies"][j + 1])
        lo, hi = arm["limits"][j]
        L += [
            "  - name: j%d" % (j + 1),
            "    type: revolute",
            "    d: %s" % num(d),
            "    a: %s" % num(a),
            "    alpha: %s" % num(alpha),
            "    theta: 0",
            "    lower: %s" % num(lo),
            "    upper: %s" % num(hi),
            "    velocity: %s" % num(arm["velocity"][j]),
            "    effort: %s" % num(arm["effort"][j]),
            "    link: %s" % names[j + 1],
            "    mass: %s" % num(m),
            "    com: %s" % ylist(c),
            "    inertia: %s   # ixx, iyy, izz, ixy, ixz, iyz"
            % ylist([inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2],
                     inertia[1, 2]]),
            "    radius: %s" % num(arm["bodies"][j + 1]["radius"]),
        ]
    path = os.path.join(root, "urdf", name + ".dh.yaml")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")
    return path


def write_bounds(arm, root):
    name = arm["name"]
    src = "Das and Burdick, section IV-A" if name == "planar2r" else "Das and Burdick, Table I"
    L = [
        "# Generated by scripts/make_arms.py. Additive uncertainty bounds: each parameter lies in",
        "# nominal +- bound (nominal values in urdf/%s.dh.yaml)." % name,
        "robot: %s" % name,
        'source: "%s"' % src,
        "units: {d: m, a: m, alpha: rad}",
        "joints:",
    ]
    for j, (bd, ba, bal) in enumerate(arm["bounds"]):
        L.append("  - {name: j%d, d: %s, a: %s, alpha: %s}" % (j + 1, num(bd), num(ba), num(bal)))
    path = os.path.join(root, "urdf", name + ".bounds.yaml")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")
    return path


def write_meshes(arm, root):
    name = arm["name"]
    folder = os.path.join(root, "meshes", name)
    os.makedirs(folder, exist_ok=True)
    paths = []
    for lname, body in zip(link_names(len(arm["rows"])), arm["bodies"]):
        col = body["collider"]
        tris = cylinder_mesh(col.radius, col.length())
        path = os.path.join(folder, lname + ".stl")
        write_stl(path, tris, "twincal %s %s cylinder r=%g L=%g m, z-centred"
                  % (name, lname, col.radius, col.length()))
        paths.append(path)
    return paths


# --------------------------------------------------------------------------- self-check
def fk_dh(rows, q, offsets=None):
    T = np.eye(4)
    for i, (d, a, alpha) in enumerate(rows):
        th = q[i] + (offsets[i] if offsets else 0.0)
        T = T @ dh_t(th, d, a, alpha)
    return T


def parse_urdf(path):
    root = ET.parse(path).getroot()
    joints = {}
    for j in root.findall("joint"):
        o = j.find("origin")
        xyz = [float(v) for v in o.get("xyz").split()]
        rpy = [float(v) for v in o.get("rpy").split()]
        joints[j.find("parent").get("link")] = dict(
            name=j.get("name"), type=j.get("type"), child=j.find("child").get("link"),
            T=hom(rpy_matrix(*rpy), xyz))
    links = {}
    for ln in root.findall("link"):
        info = {}
        inert = ln.find("inertial")
        if inert is not None:
            e = inert.find("inertia")
            g = lambda k: float(e.get(k))  # noqa: E731
            info["mass"] = float(inert.find("mass").get("value"))
            info["com"] = np.array([float(v) for v in inert.find("origin").get("xyz").split()])
            info["I"] = np.array([[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")],
                                  [g("ixz"), g("iyz"), g("izz")]])
        col = ln.find("collision")
        if col is not None:
            o = col.find("origin")
            info["col_T"] = hom(rpy_matrix(*[float(v) for v in o.get("rpy").split()]),
                                [float(v) for v in o.get("xyz").split()])
            mesh = col.find("geometry/mesh")
            info["mesh"] = mesh.get("filename")
            info["scale"] = mesh.get("scale")
        links[ln.get("name")] = info
    return joints, links


def fk_urdf(joints, q, upto=None):
    """Poses of every link from the URDF joint origins: dict link -> T_base_link."""
    poses = {"base": np.eye(4)}
    link, T, k = "base", np.eye(4), 0
    while link in joints:
        j = joints[link]
        T = T @ j["T"]
        if j["type"] == "revolute":
            T = T @ hom(rot_z(q[k]))
            k += 1
        link = j["child"]
        poses[link] = T
    return poses


def seg_dist(p1, q1, p2, q2):
    """Distance between segments p1q1 and p2q2 (Ericson, Real-Time Collision Detection)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    eps = 1e-18
    clamp = lambda x: min(1.0, max(0.0, x))  # noqa: E731
    if a <= eps and e <= eps:
        return float(np.linalg.norm(r))
    if a <= eps:
        s, t = 0.0, clamp(f / e)
    else:
        c = d1 @ r
        if e <= eps:
            t, s = 0.0, clamp(-c / a)
        else:
            b = d1 @ d2
            den = a * e - b * b
            s = clamp((b * f - c * e) / den) if den > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t, s = 0.0, clamp(-c / a)
            elif t > 1.0:
                t, s = 1.0, clamp((b - c) / a)
    return float(np.linalg.norm(p1 + d1 * s - (p2 + d2 * t)))


def check_arm(arm, root, rng):
    name = arm["name"]
    n = len(arm["rows"])
    names = link_names(n)
    joints, links = parse_urdf(os.path.join(root, "urdf", name + ".urdf"))
    lo = np.array([l for l, _ in arm["limits"]])
    hi = np.array([h for _, h in arm["limits"]])
    report = {}

    # 1. FK: DH table (paper eq. 1) vs URDF origins, every DH frame and the tool.
    worst = 0.0
    yaml_rows = None
    try:
        import yaml  # optional

        with open(os.path.join(root, "urdf", name + ".dh.yaml")) as f:
            y = yaml.safe_load(f)
        yaml_rows = [(float(j["d"]), float(j["a"]), float(j["alpha"])) for j in y["joints"]]
        yaml_off = [float(j["theta"]) for j in y["joints"]]
        assert [j["name"] for j in y["joints"]] == ["j%d" % (i + 1) for i in range(n)]
        assert [(j["lower"], j["upper"]) for j in y["joints"]] == list(arm["limits"])
    except ImportError:
        pass
    for _ in range(1000):
        q = lo + (hi - lo) * rng.random(n)
        poses = fk_urdf(joints, q)
        T_dh = np.eye(4)
        for i in range(n):
            T_dh = T_dh @ dh_t(q[i], *arm["rows"][i])
            # DH frame i+1 = link (i+1) pose * C_{i+1}
            T_u = poses[names[i + 1]] @ dh_c(*arm["rows"][i])
            worst = max(worst, np.abs(T_u - T_dh).max())
        worst = max(worst, np.abs(poses["tool"] - T_dh).max())
        if yaml_rows is not None:
            worst = max(worst, np.abs(fk_dh(yaml_rows, q, yaml_off) - poses["tool"]).max())
    assert worst < 1e-12, (name, worst)
    report["fk_max_abs_diff"] = worst

    # 2. Inertials: positive definite, triangle inequality, URDF == DH YAML.
    min_eig, min_tri = np.inf, np.inf
    for i, ln in enumerate(names):
        I = links[ln]["I"]
        ev = np.linalg.eigvalsh(I)
        assert links[ln]["mass"] > 0 and ev.min() > 0, (name, ln, ev)
        tri = min(ev[0] + ev[1] - ev[2], ev[0] + ev[2] - ev[1], ev[1] + ev[2] - ev[0])
        assert tri >= -1e-15, (name, ln, ev)
        min_eig, min_tri = min(min_eig, ev.min()), min(min_tri, tri)
        if i > 0 and yaml_rows is not None:
            jy = y["joints"][i - 1]
            C = dh_c(*arm["rows"][i - 1])
            R = C[:3, :3]
            iy = jy["inertia"]
            I_dh = np.array([[iy[0], iy[3], iy[4]], [iy[3], iy[1], iy[5]], [iy[4], iy[5], iy[2]]])
            # YAML values are in the body (= URDF link) frame; the DH frame i variant must
            # describe the same body.
            assert abs(jy["mass"] - links[ln]["mass"]) < 1e-12
            assert np.abs(np.array(jy["com"]) - links[ln]["com"]).max() < 1e-12, (name, ln)
            assert np.abs(I_dh - I).max() < 1e-12, (name, ln)
            _, c_dh, I_dhi = inertial_in_dh(arm, i)
            assert np.abs(C[:3, :3] @ c_dh + C[:3, 3] - links[ln]["com"]).max() < 1e-12
            assert np.abs(R @ I_dhi @ R.T - I).max() < 1e-12, (name, ln)
            assert jy["radius"] == arm["bodies"][i]["radius"]
    report["min_inertia_eig"] = min_eig
    report["min_triangle_margin"] = min_tri
    report["masses"] = [links[ln]["mass"] for ln in names]

    # 3. Meshes: closed, outward, sized as the collider; URDF placement matches the spec.
    for i, ln in enumerate(names):
        col = arm["bodies"][i]["collider"]
        uri = links[ln]["mesh"]
        assert uri == "package://twincal/meshes/%s/%s.stl" % (name, ln) and links[ln]["scale"] == "1 1 1"
        tris = read_stl(os.path.join(root, uri[len("package://twincal/"):]))
        assert 12 <= len(tris) <= 500
        edges = {}
        vol = 0.0
        for t in tris:
            vol += np.dot(t[0], np.cross(t[1], t[2])) / 6.0
            for k in range(3):
                e = (tuple(t[k]), tuple(t[(k + 1) % 3]))
                edges[e] = edges.get(e, 0) + 1
        assert all(edges.get((b, a), 0) == c for (a, b), c in edges.items()), (name, ln, "open")
        v = np.vstack(tris)
        assert abs(v[:, 2].max() - col.length() / 2) < 1e-6 and abs(np.hypot(v[:, 0], v[:, 1]).max() - col.radius) < 1e-6
        poly_area = 0.5 * CYL_SIDES * col.radius**2 * math.sin(2 * PI / CYL_SIDES)
        assert abs(vol - poly_area * col.length()) < 1e-6 * max(1.0, vol), (name, ln, vol)
        Tc = links[ln]["col_T"]
        p0 = Tc[:3, :3] @ [0, 0, -col.length() / 2] + Tc[:3, 3]
        p1 = Tc[:3, :3] @ [0, 0, col.length() / 2] + Tc[:3, 3]
        assert np.abs(p0 - col.p0).max() < 1e-12 and np.abs(p1 - col.p1).max() < 1e-12, (name, ln)

    # 4. Zero pose: capsule distance (conservative for cylinders) between colliders.
    poses = fk_urdf(joints, np.zeros(n))
    segs = []
    for i, ln in enumerate(names):
        col = arm["bodies"][i]["collider"]
        T = poses[ln]
        segs.append((T[:3, :3] @ col.p0 + T[:3, 3], T[:3, :3] @ col.p1 + T[:3, 3], col.radius))
    nonadj, adj = np.inf, np.inf
    worst_pair = None
    for i in range(len(segs)):
        for j in range(i + 1, len(segs)):
            gap = seg_dist(segs[i][0], segs[i][1], segs[j][0], segs[j][1]) - segs[i][2] - segs[j][2]
            if j - i >= 2:
                if gap < nonadj:
                    nonadj, worst_pair = gap, (names[i], names[j])
            else:
                adj = min(adj, gap)
    assert nonadj > 0.0, (name, "non-adjacent colliders touch at q = 0", worst_pair, nonadj)
    report["zero_pose_min_nonadjacent_capsule_gap"] = (nonadj, worst_pair)
    report["zero_pose_min_adjacent_capsule_gap"] = adj
    return report


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--root", default=os.path.dirname(here), help="repository root")
    args = ap.parse_args()
    rng = np.random.default_rng(20240611)
    written = []
    for make in (planar2r, wam7, oceanwaters6):
        arm = make()
        assert len(arm["bodies"]) == len(arm["rows"]) + 1 == len(arm["limits"]) + 1
        written += [write_dh_yaml(arm, args.root), write_urdf(arm, args.root),
                    write_bounds(arm, args.root)]
        written += write_meshes(arm, args.root)
        rep = check_arm(arm, args.root, rng)
        print("%-13s FK max |URDF - DH| = %.3g (1000 configs); min inertia eigenvalue %.3g;"
              " triangle margin >= %.3g; zero pose: min non-adjacent capsule gap %.4f m %s,"
              " min adjacent %.4f m" % (arm["name"], rep["fk_max_abs_diff"],
                                        rep["min_inertia_eig"], rep["min_triangle_margin"],
                                        rep["zero_pose_min_nonadjacent_capsule_gap"][0],
                                        rep["zero_pose_min_nonadjacent_capsule_gap"][1],
                                        rep["zero_pose_min_adjacent_capsule_gap"]))
        print("%-13s masses (kg): %s" % ("", ", ".join("%.4g" % m for m in rep["masses"])))
    print("wrote %d files" % len(written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
