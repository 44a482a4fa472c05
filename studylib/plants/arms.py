"""The two arms of study 05 (paper 05, Tables 1-2): a Kinova MICO 4-DOF and a Fetch 8-DOF arm.

Both are built by the project's own URDF generator (:func:`studylib.urdf.dh_joints`) from the
paper's DH tables, with link inertials, joint limits and (Fetch) damping from the published robot
descriptions typed in ``shared/robots/published_robot_parameters.md`` (cited below by section:
"MICO links", "MICO joints", "Fetch links", "Fetch joints", "Reading the DH tables").

* :class:`MicoPlant`: Table 1, read as modified (Craig) DH ("Reading the DH tables"). q rad.
* :class:`FetchPlant`: Table 2, read as standard DH, with the prismatic torso lift as joint 1
  (q[0] in m, torque tau[0] in N); q[1:] rad, tau[1:] N·m.

The published inertials are given in the published link frames; each is carried into our DH
link frame by the constant transform between the two chains (``published_to_dh``, computed by
forward kinematics of both). Links the paper does not drive are folded in (MICO: fingers into
the hand; Fetch: head and bellows into the torso lift, gripper and fingers into the wrist roll).
URDF joint limits are the published hard stops; waypoints are drawn from the tables' ranges
inside them (``lower``, ``upper``).

"CAD vs real". Each plant has two bodies: the NOMINAL one (the published inertials, no
friction), whose rigid-body inverse dynamics (recursive Newton-Euler: PyBullet's on that body,
``inverse_dynamics``, and our own vectorised ``rne``, equal to round-off) is the paper's
analytical model, and the REAL one that is simulated and logged. They differ only by the fixed amounts in the params' ``mass_factor`` (every moving
link's mass and inertia tensor times it; centres of mass unchanged), viscous ``b`` and Coulomb
``fc`` joint friction. These values were fixed when the plants were written, before any
result, and are not to be tuned:

* MICO: mass_factor 1.15. The published URDF masses (kinova_inertial.xacro) are known not to
  match Kinova's spec sheet (kinova-ros issue #442, "URDF mass does not match spec sheet"); the
  spec-sheet figure itself is not among the shared figures, so the +15% is this project's
  stated assumption of that mismatch. The published URDF has damping = friction = 0
  ("MICO links": kinova_common.xacro), so b = 0.1 N·m·s/rad (0.05 on the hand roll) and
  fc = 0.3 N·m (0.15) are assumptions for 160:1 geared joints ("transmission reduction 160").
* Fetch: b = the published URDF joint damping ("Fetch joints": torso 100 N·s/m, pan/lift/flex
  1.0, rolls 5.0 N·m·s/rad); mass_factor 1.10 and fc = 10 N (torso), 0.5 N·m (arm) are stated
  assumptions.

Data (paper sections 4.1-4.2): random waypoints over the joint ranges, kept if feasible (MICO:
end-effector z > 0.2 m; Fetch: no self-collision, no ground contact, checked with PyBullet's
``getClosestPoints`` in place of MoveIt), cubic segments at rest at each waypoint (eq. 14),
tracked by computed torque on the NOMINAL model with PID feedback (what a real controller
knows), logging q, qd, qdd (what the integrator did), tau (the commanded joint torque: the
motor's effort) and the end-effector position (DH forward kinematics, as QUARC's logger gave
it). :func:`postprocess` trims the ends, applies the moving average (window 50) and downsamples
(Figs. 8 and 10).

The last roll joint of each arm (MICO q4, Fetch q8 = θ7) does not move the end-effector
position ("Reading the DH tables"): an IK network from position alone cannot determine it.

Units: q rad (Fetch q[0] m), qd rad/s (m/s), qdd rad/s² (m/s²), tau N·m (N), t s, positions m.
"""

from __future__ import annotations

import json
import math
import time as _time
from dataclasses import asdict, dataclass

import numpy as np

from .. import urdf as U
from ..dataset import Dataset
from ..progress import tqdm
from ..signals import downsample, moving_average
from ..sim import RigidModel, Session, TorqueLoop, _load_pybullet, coulomb_motors

PI = math.pi


# -- the published figures (shared/robots/published_robot_parameters.md) ------------------------
def _cyl(m, h, r, axis):
    """The published inertias are solid cylinders ("MICO links"); recomputed here from h, r."""
    return U.cylinder_inertia(m, r, h, axis)


# "MICO links": mass kg, CoM m, inertia (from the cylinder h, r, axis), in the published link frames.
MICO_LINKS = {
    "link_base": (0.46784, (0.0, 0.0, 0.1255), _cyl(0.46784, 0.14, 0.04, "z")),
    "link_1": (0.7477, (0.0, -0.002, -0.0605), _cyl(0.7477, 0.14, 0.04, "z")),
    "link_2": (0.85968, (0.0, -0.145, -0.0076), _cyl(0.85968, 0.25, 0.03, "y")),
    "link_3": (0.606, (0.0, 0.0463, -0.0065), _cyl(0.606, 0.08, 0.02, "y")),
    "link_4": (0.78, (0.0, 0.0, -0.06), _cyl(0.78, 0.03, 0.04, "z")),
    "finger": (0.01, (0.022, 0.0, 0.0), (7.9e-7, 7.9e-7, 8.0e-8, 0.0, 0.0, 0.0)),
}
# "MICO joints": origin xyz, rpy of joints 1-4 in the parent's published frame (all about z).
MICO_JOINTS = (((0.0, 0.0, 0.15675), (0.0, PI, 0.0)), ((0.0, 0.0016, -0.11875), (-PI / 2, 0.0, PI)),
               ((0.0, -0.290, 0.0), (0.0, PI, 0.0)), ((0.0, 0.1231, -0.0086), (-PI / 2, 0.0, PI)))
MICO_EE = ((0.0, 0.0, -0.1600), (PI, 0.0, PI / 2))
# "MICO joints": the fingers (at 0, open) and finger tips on link_4.
MICO_FINGERS = ((((-0.0025, 0.03095, -0.11482), (-PI / 2, 0.649262, PI / 2))),
                (((-0.0025, -0.03095, -0.11482), (-PI / 2, 0.649262, -PI / 2))))
MICO_TIP = ((0.044, -0.003, 0.0), (0.0, 0.0, 0.0))
# "MICO joints": effort N·m, velocity rad/s (the published limits of joints 2-3 in its own zero).
MICO_EFFORT = (40.0, 80.0, 40.0, 20.0)
MICO_VELOCITY = (0.6283, 0.6283, 0.6283, 0.8378)
# Our (Table 1) joint angles against the published ones: q_pub = sign·q + offset. Found by
# matching the two chains' end-effector positions (tests/test_arms.py checks it).
MICO_Q_SIGN = (-1.0, 1.0, -1.0, -1.0)
MICO_Q_OFFSET = (PI, -PI / 2, PI / 2, 0.0)
MICO_PUB_LIMITS = ((None, None), (0.8727, 5.4105), (0.6109, 5.6723), (None, None))

# "Fetch links": mass, CoM, (ixx, iyy, izz, ixy, ixz, iyz) in the published link frames.
def _fi(ixx, ixy, ixz, iyy, iyz, izz):
    return (ixx, iyy, izz, ixy, ixz, iyz)


FETCH_LINKS = {
    "base_link": (70.1294, (-0.0036, 0.0, 0.0014), _fi(1.225, 0.0099, 0.0062, 1.2853, -0.0034, 0.987)),
    "torso_lift_link": (10.7796, (-0.0013, -0.0009, 0.2935), _fi(0.3354, 0, -0.0162, 0.3354, -0.0006, 0.0954)),
    "shoulder_pan_link": (2.5587, (0.0927, -0.0056, 0.0564), _fi(0.0043, -0.0001, 0.001, 0.0087, -0.0001, 0.0087)),
    "shoulder_lift_link": (2.6615, (0.1432, 0.0072, -0.0001), _fi(0.0028, -0.0021, 0, 0.0111, 0, 0.0112)),
    "upperarm_roll_link": (2.3311, (0.1165, 0.0014, 0.0), _fi(0.0019, -0.0001, 0, 0.0045, 0, 0.0047)),
    "elbow_flex_link": (2.1299, (0.1279, 0.0073, 0.0), _fi(0.0024, -0.0016, 0, 0.0082, 0, 0.0084)),
    "forearm_roll_link": (1.6563, (0.1097, -0.0266, 0.0), _fi(0.0016, -0.0003, 0, 0.003, 0, 0.0035)),
    "wrist_flex_link": (1.725, (0.0882, 0.0009, -0.0001), _fi(0.0018, -0.0001, 0, 0.0042, 0, 0.0042)),
    "wrist_roll_link": (0.1354, (0.0095, 0.0004, -0.0002), _fi(0.0001, 0, 0, 0.0001, 0, 0.0001)),
    "gripper_link": (1.5175, (-0.0900, -0.0001, -0.0017), _fi(0.0013, 0, 0, 0.0019, 0, 0.0024)),
    "gripper_finger_link": (0.0798, (-0.01, 0.0, 0.0), _fi(0.002, 0, 0, 0, 0, 0)),
    "bellows_link": (0.16937, (0.019132, 0.0, -0.13486), _fi(0.0033116, 0, -5.39e-8, 0.0017445, 0, 0.0016942)),
    "head_pan_link": (2.2556, (0.0321, 0.0161, 0.0390), _fi(0.0129, 0.0002, 0.0007, 0.0095, 0, 0.0184)),
    "head_tilt_link": (0.9087, (0.0081, 0.0025, 0.0113), _fi(0.0061, 0, 0.0002, 0.0014, -0.0001, 0.0061)),
}
# "Fetch joints": the eight driven joints, origin xyz in the parent (all rpy 0; the torso's
# -6.1e-17 roll is taken as 0), published axis, and lower/upper, velocity, effort, damping.
FETCH_JOINTS = (
    ("torso_lift_joint", (-0.086875, 0.0, 0.37743), "z", (0.0, 0.38615), 0.1, 450.0, 100.0),
    ("shoulder_pan_joint", (0.119525, 0.0, 0.34858), "z", (-1.6056, 1.6056), 1.256, 33.82, 1.0),
    ("shoulder_lift_joint", (0.117, 0.0, 0.06), "y", (-1.221, 1.518), 1.454, 131.76, 1.0),
    ("upperarm_roll_joint", (0.219, 0.0, 0.0), "x", (None, None), 1.571, 76.94, 5.0),
    ("elbow_flex_joint", (0.133, 0.0, 0.0), "y", (-2.251, 2.251), 1.521, 66.18, 1.0),
    ("forearm_roll_joint", (0.197, 0.0, 0.0), "x", (None, None), 1.571, 29.35, 5.0),
    ("wrist_flex_joint", (0.1245, 0.0, 0.0), "y", (-2.16, 2.16), 2.268, 25.7, 1.0),
    ("wrist_roll_joint", (0.1385, 0.0, 0.0), "x", (None, None), 2.268, 7.36, 5.0),
)
FETCH_GRIPPER = (0.16645, 0.0, 0.0)            # "Fetch joints": gripper_axis, fixed
FETCH_FINGERS = ((0.0, 0.015425, 0.0), (0.0, -0.015425, 0.0))  # r/l finger joints at 0
FETCH_HEAD_PAN = (0.053125, 0.0, 0.603001)     # on torso_lift_link; head at 0
FETCH_HEAD_TILT = (0.14253, 0.0, 0.057999)     # on head_pan_link


# -- Tables 1 and 2 -----------------------------------------------------------------------------
def mico_lengths() -> dict:
    """Table 1's L0..L4 (m) from "MICO joints": base→joint 1 0.15675, joint 1→2 0.11875 (d1 =
    L0 + L1 = 0.2755), upper arm 0.290, forearm 0.1231 and hand to end-effector 0.1600
    (d4 = L3 + L4). The table leaves out the 1.6 mm and 8.6 mm lateral offsets of joints 2, 4."""
    return {"L0": 0.15675, "L1": 0.11875, "L2": 0.290, "L3": 0.1231, "L4": 0.1600}


MICO_TABLE_RANGES = ((-PI, PI), (-11 / 18 * PI, 1 / 9 * PI), (-23 / 36 * PI, 5 / 36 * PI), (-PI, PI))


def mico_hard_limits() -> list[tuple]:
    """The published joint limits ("MICO joints") in our angles: joints 1 and 4 continuous,
    joints 2 and 3 the published 50°..310° and 35°..325° mapped by q = (q_pub − offset)/sign and
    shifted by whole turns to contain Table 1's range."""
    out = []
    for (plo, phi), s, o, (tlo, thi) in zip(MICO_PUB_LIMITS, MICO_Q_SIGN, MICO_Q_OFFSET, MICO_TABLE_RANGES):
        if plo is None:
            out.append((None, None))
            continue
        lo, hi = sorted(((plo - o) / s, (phi - o) / s))
        lo, hi = (v + 2 * PI * round(((tlo + thi) / 2 - (lo + hi) / 2) / (2 * PI)) for v in (lo, hi))
        out.append((lo, hi))
    return out


def mico_rows() -> list[U.DHRow]:
    """Table 1 (modified DH) with the published (hard) joint limits, effort and velocity
    ("MICO joints"); the waypoints' ranges are Table 1's (``MICO_TABLE_RANGES``)."""
    L = mico_lengths()
    geo = ((0.0, 0.0, L["L0"] + L["L1"]), (0.0, -PI / 2, 0.0), (L["L2"], 0.0, 0.0),
           (0.0, -PI / 2, L["L3"] + L["L4"]))
    return [U.DHRow(a, al, d, 0.0, False, lo, hi, MICO_EFFORT[i], MICO_VELOCITY[i], f"joint_{i + 1}")
            for i, ((a, al, d), (lo, hi)) in enumerate(zip(geo, mico_hard_limits()))]


def fetch_lengths() -> dict:
    """Table 2's L0..L9 (m) from "Fetch joints": L0 = x of the shoulder-pan axis from the base
    (−0.086875 + 0.119525), L1 its height with the torso down (0.37743 + 0.34858), L2, L3 the
    shoulder-lift offsets, L4..L9 the joint spacings along the arm, L9 to the gripper link."""
    return {"L0": -0.086875 + 0.119525, "L1": 0.37743 + 0.34858, "L2": 0.117, "L3": 0.06,
            "L4": 0.219, "L5": 0.133, "L6": 0.197, "L7": 0.1245, "L8": 0.1385, "L9": 0.16645}


FETCH_TABLE_RANGES = ((0.0, 0.400), (-23 / 45 * PI, 23 / 45 * PI), (-7 / 18 * PI, 29 / 60 * PI), (None, None),
                      (-43 / 60 * PI, 43 / 60 * PI), (None, None), (-25 / 36 * PI, 25 / 36 * PI), (None, None))


def fetch_ranges(margin) -> list[tuple]:
    """Waypoint ranges: the narrower of Table 2's and the published limits (the torso travels
    0.38615 m, not the table's 400 mm; the wrist flex ±2.16, not ±25/36·π), ``margin`` (n,)
    inside the hard stops; continuous rolls ±π."""
    out = []
    for (tlo, thi), pub, m in zip(FETCH_TABLE_RANGES, FETCH_JOINTS, margin):
        if tlo is None:
            out.append((-PI, PI))
        else:
            out.append((max(tlo, pub[3][0]) + m, min(thi, pub[3][1]) - m))
    return out


def fetch_rows() -> list[U.DHRow]:
    """Table 2 (standard DH) with the published (hard) joint limits, effort and velocity
    ("Fetch joints"); continuous rolls stay continuous."""
    L = fetch_lengths()
    geo = ((L["L0"], 0.0, L["L1"], 0.0), (L["L2"], -PI / 2, L["L3"], 0.0), (0.0, -PI / 2, 0.0, -PI / 2),
           (0.0, PI / 2, L["L4"] + L["L5"], 0.0), (0.0, -PI / 2, 0.0, 0.0), (0.0, PI / 2, L["L6"] + L["L7"], 0.0),
           (0.0, -PI / 2, 0.0, 0.0), (0.0, 0.0, L["L8"] + L["L9"], 0.0))
    rows = []
    for i, ((a, al, d, th), pub) in enumerate(zip(geo, FETCH_JOINTS)):
        rows.append(U.DHRow(a, al, d, th, i == 0, *pub[3], pub[5], pub[4], pub[0]))
    return rows


# -- the published chains, to carry the published inertials into the DH link frames ------------
def _axis_rot(axis: str, angle: float):
    return {"x": U.rot_x, "y": U.rot_y, "z": U.rot_z}[axis](angle)


def mico_published_frames(q) -> tuple[list, np.ndarray]:
    """Published link frames 1-4 and the end-effector frame (4×4) at OUR joint angles q (4,)."""
    T = np.eye(4)
    frames = []
    for (xyz, rpy), qi, s, o in zip(MICO_JOINTS, q, MICO_Q_SIGN, MICO_Q_OFFSET):
        T = T @ U.origin_transform(xyz, rpy) @ U.rot_z(s * float(qi) + o)
        frames.append(T)
    return frames, T @ U.origin_transform(*MICO_EE)


def fetch_published_frames(q) -> tuple[list, np.ndarray]:
    """Published link frames of the eight driven links and the gripper link (4×4) at q (8,)."""
    T = np.eye(4)
    frames = []
    for (name, xyz, axis, *_), qi in zip(FETCH_JOINTS, q):
        motion = U.translation(0.0, 0.0, float(qi)) if axis == "z" and name.startswith("torso") \
            else _axis_rot(axis, float(qi))
        T = T @ U.translation(*xyz) @ motion
        frames.append(T)
    return frames, T @ U.translation(*FETCH_GRIPPER)


def _merged_mico_hand():
    """link_4 with its two fingers and finger tips (at 0) as one body, in link_4's published frame."""
    m, c, i = MICO_LINKS["finger"]
    parts = [MICO_LINKS["link_4"]]
    for origin in MICO_FINGERS:
        Tf = U.origin_transform(*origin)
        parts.append(U.transform_inertial(m, c, i, Tf))
        parts.append(U.transform_inertial(m, c, i, Tf @ U.origin_transform(*MICO_TIP)))
    return U.combine_inertials(parts)


def _merged_fetch(name):
    """The torso lift with the head (pan, tilt at 0) and bellows; the wrist roll with the gripper
    and fingers (at 0); each in its published frame. Other links as published."""
    if name == "torso_lift_link":
        Tp = U.translation(*FETCH_HEAD_PAN)
        parts = [FETCH_LINKS[name], U.transform_inertial(*FETCH_LINKS["head_pan_link"], Tp),
                 U.transform_inertial(*FETCH_LINKS["head_tilt_link"], Tp @ U.translation(*FETCH_HEAD_TILT)),
                 FETCH_LINKS["bellows_link"]]
        return U.combine_inertials(parts)
    if name == "wrist_roll_link":
        Tg = U.translation(*FETCH_GRIPPER)
        parts = [FETCH_LINKS[name], U.transform_inertial(*FETCH_LINKS["gripper_link"], Tg)]
        parts += [U.transform_inertial(*FETCH_LINKS["gripper_finger_link"], Tg @ U.translation(*f))
                  for f in FETCH_FINGERS]
        return U.combine_inertials(parts)
    m, c, i = FETCH_LINKS[name]
    return m, c, U.inertia_matrix(i)


# -- geometry (primitive shapes standing in for the published meshes) ---------------------------
_AXES = "xyz"


def _move_shape(shape: U.Shape, T) -> U.Shape:
    """A shape given in one frame, in a frame where its pose is T (rotation a signed permutation)."""
    R = np.asarray(T)[:3, :3]
    perm = np.abs(np.round(R)).astype(int)
    if np.abs(np.abs(R) - perm).max() > 1e-9:
        raise ValueError("shapes can only be moved by axis-aligned rotations")
    xyz = tuple((R @ np.asarray(shape.xyz, dtype=float) + np.asarray(T)[:3, 3]).tolist())
    if shape.kind == "box":
        size = tuple((perm @ np.asarray(shape.size, dtype=float)).tolist())
        return U.Shape("box", size, xyz, colour=shape.colour, collision=shape.collision)
    axis = _AXES[int(np.argmax(perm[:, _AXES.index(shape.axis)]))]
    return U.Shape("cylinder", shape.size, xyz, axis, shape.colour, shape.collision)


def _rod(p0, p1, radius, colour="grey", collision=True) -> U.Shape:
    """A cylinder between two points that differ along one axis only."""
    d = np.asarray(p1, dtype=float) - np.asarray(p0, dtype=float)
    k = int(np.argmax(np.abs(d)))
    mid = tuple(((np.asarray(p0) + np.asarray(p1)) / 2).tolist())
    return U.Shape("cylinder", (radius, float(abs(d[k]))), mid, _AXES[k], colour, collision)


def _mico_shapes() -> dict:
    """Shapes in the published MICO frames: carbon-fibre tubes and grey actuator rings."""
    return {
        "link_base": [U.Shape("cylinder", (0.045, 0.15675), (0, 0, 0.078), colour="dark")],
        "link_1": [_rod((0, 0, 0.0), (0, 0, -0.105), 0.042, "dark"),
                   U.Shape("cylinder", (0.045, 0.09), (0, 0.0016, -0.11875), "y", "grey")],
        "link_2": [_rod((0, -0.03, 0), (0, -0.26, 0), 0.032, "dark"),
                   U.Shape("cylinder", (0.04, 0.08), (0, -0.29, 0), "z", "grey")],
        "link_3": [_rod((0, 0.03, 0), (0, 0.105, 0), 0.03, "dark"),
                   U.Shape("cylinder", (0.034, 0.05), (0, 0.1231, -0.0086), "y", "grey")],
        "link_4": [_rod((0, 0, -0.02), (0, 0, -0.11), 0.036, "dark"),
                   U.Shape("box", (0.012, 0.02, 0.06), (0.0, 0.032, -0.14), colour="grey"),
                   U.Shape("box", (0.012, 0.02, 0.06), (0.0, -0.032, -0.14), colour="grey")],
    }


def _fetch_shapes() -> dict:
    """Shapes in the published Fetch frames: white base and torso, grey/blue arm, as the robot."""
    nxt = [j[1][0] for j in FETCH_JOINTS[2:]] + [FETCH_GRIPPER[0]]  # each link's length along x
    names = ["shoulder_pan_link", "shoulder_lift_link", "upperarm_roll_link", "elbow_flex_link",
             "forearm_roll_link", "wrist_flex_link", "wrist_roll_link"]
    colours = ["white", "blue", "grey", "blue", "grey", "blue", "grey"]
    out = {
        "base_link": [U.Shape("cylinder", (0.28, 0.34), (0.0, 0, 0.18), colour="white"),
                      U.Shape("box", (0.2, 0.32, 0.62), (-0.16, 0, 0.36 + 0.31), colour="white")],
        "torso_lift_link": [U.Shape("box", (0.18, 0.28, 0.58), (-0.04, 0, 0.31), colour="grey"),
                            U.Shape("box", (0.22, 0.30, 0.16), (0.12, 0, 0.68), colour="white")],
        "shoulder_pan_link": [U.Shape("cylinder", (0.06, 0.1), (0.0, 0, 0.05), colour="white"),
                              _rod((0.04, 0, 0.06), (0.117, 0, 0.06), 0.05, "white")],
    }
    for name, length, colour in zip(names[1:], nxt[1:], colours[1:]):
        r = 0.055 if name in ("shoulder_lift_link", "upperarm_roll_link", "elbow_flex_link") else 0.045
        out[name] = [_rod((0.0, 0, 0), (length - 0.005, 0, 0), r, colour)]
    out["shoulder_lift_link"].append(U.Shape("cylinder", (0.055, 0.10), (0, 0, 0), "y", "white"))
    out["wrist_roll_link"] = [_rod((0.0, 0, 0), (0.10, 0, 0), 0.045, "grey"),
                              U.Shape("box", (0.06, 0.13, 0.07), (0.13, 0, 0), colour="dark"),
                              U.Shape("box", (0.06, 0.012, 0.03), (0.19, 0.04, 0), colour="grey"),
                              U.Shape("box", (0.06, 0.012, 0.03), (0.19, -0.04, 0), colour="grey")]
    return out


# -- the plants -----------------------------------------------------------------------------------
@dataclass
class MicoParams:
    """The MICO's "real vs nominal" differences (fixed, see the module docstring) and its run.

    mass_factor: real / nominal mass and inertia of every moving link.  b (4,) N·m·s/rad viscous,
    fc (4,) N·m Coulomb joint friction of the real arm (exact, by friction motors).
    Run (section 4.1): dt s simulation and control step; record_every steps a sample (2 ms × 1 =
    500 Hz); segment_time s between waypoints (8 s); z_min m, the end-effector height every
    waypoint must exceed. Computed-torque PID on the nominal model with a triple pole at
    ``omega`` rad/s: a = qdd_ref + 3ω²e + 3ω·ė + ω³∫e.
    """

    mass_factor: float = 1.15
    b: tuple = (0.1, 0.1, 0.1, 0.05)
    fc: tuple = (0.3, 0.3, 0.3, 0.15)
    dt: float = 2e-3
    record_every: int = 1
    segment_time: float = 8.0
    z_min: float = 0.2
    omega: float = 60.0


@dataclass
class FetchParams:
    """The Fetch's "real vs nominal" differences (fixed, see the module docstring) and its run.

    mass_factor: real / nominal mass and inertia of every moving link.  b (8,) viscous (torso
    N·s/m, then N·m·s/rad: the published URDF damping), fc (8,) Coulomb (N, then N·m).
    Run (section 4.2): dt s step, record_every steps a sample (0.25 ms × 40 = 100 Hz), segment_time
    s (2400 s / 600 waypoints = 4 s). dt = 0.25 ms keeps the explicit viscous term of the
    published roll damping (5 N·m·s/rad on the light wrist) well inside its stable range:
    stability_number 0.83 measured (unstable at 2, which dt = 1 ms reaches; 1.67 at 0.5 ms).
    A waypoint is kept if no two non-adjacent links are closer than ``clearance`` m and no
    moving link is within it of the ground, at the waypoint and at
    ``segment_checks`` points of the cubic segment leading to it. range_margin (n,) m/rad keeps
    waypoints that far inside the published hard limits (which Table 2's ranges equal), so the
    tracking error never touches a stop. Controller as MICO's.
    """

    mass_factor: float = 1.10
    b: tuple = (100.0, 1.0, 1.0, 5.0, 1.0, 5.0, 1.0, 5.0)
    fc: tuple = (10.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5)
    dt: float = 2.5e-4
    record_every: int = 40
    segment_time: float = 4.0
    clearance: float = 0.01
    segment_checks: int = 8
    range_margin: tuple = (0.005, 0.02, 0.02, 0.0, 0.02, 0.0, 0.02, 0.0)
    omega: float = 60.0


def _dh_batch(row: U.DHRow, q, convention: str) -> np.ndarray:
    """(N, 4, 4) transforms of one DH row at the N joint values q (as :func:`studylib.urdf.dh_transform`)."""
    q = np.asarray(q, dtype=float)
    theta = row.theta + (0.0 if row.prismatic else q) + 0.0 * q
    d = row.d + (q if row.prismatic else 0.0) + 0.0 * q
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = math.cos(row.alpha), math.sin(row.alpha)
    T = np.zeros((len(q), 4, 4))
    T[:, 3, 3] = 1.0
    if convention == "modified":  # Rx(α)·Tx(a)·Rz(θ)·Tz(d)
        T[:, 0, 0], T[:, 0, 1], T[:, 0, 3] = ct, -st, row.a
        T[:, 1, 0], T[:, 1, 1], T[:, 1, 2], T[:, 1, 3] = st * ca, ct * ca, -sa, -sa * d
        T[:, 2, 0], T[:, 2, 1], T[:, 2, 2], T[:, 2, 3] = st * sa, ct * sa, ca, ca * d
    else:  # Rz(θ)·Tz(d)·Tx(a)·Rx(α)
        T[:, 0, 0], T[:, 0, 1], T[:, 0, 2], T[:, 0, 3] = ct, -st * ca, st * sa, row.a * ct
        T[:, 1, 0], T[:, 1, 1], T[:, 1, 2], T[:, 1, 3] = st, ct * ca, -ct * sa, row.a * st
        T[:, 2, 1], T[:, 2, 2], T[:, 2, 3] = sa, ca, d
    return T


class _DHArm:
    """What both arms share: URDFs from DH rows, the nominal model, feasibility, tracking, data."""

    name = "arm"
    convention = "modified"
    n_joints = 0

    def __init__(self, params):
        self.params = params
        self.rows = self._rows()
        self.lower, self.upper = (np.array(v, dtype=float) for v in zip(*self._ranges()))
        self.urdf_nominal = self._urdf(1.0)
        self.urdf = self._urdf(float(params.mass_factor))  # the real (simulated) arm
        links = self._links()[1:]
        tool = (1e-6, (0.0, 0.0, 0.0), (1e-9, 1e-9, 1e-9, 0.0, 0.0, 0.0))  # as in _urdf, at frame n
        self._rne_links = [(m, c, I) for _, m, c, I, _ in links[:-1]]
        self._rne_links.append(U.combine_inertials([links[-1][1:4], tool]))
        self.model = RigidModel(self.urdf_nominal, dt=params.dt, setup=self._setup_checks)
        self.last_run: dict = {}

    # -- built by each arm ---------------------------------------------------------------------
    def _rows(self) -> list[U.DHRow]:
        raise NotImplementedError

    def _ranges(self) -> list[tuple]:
        """(lower, upper) of each joint's waypoint range (the paper's feasible configuration space)."""
        raise NotImplementedError

    def _links(self):
        """[(name, mass, com, inertia 3×3, shapes)] of the base and links 1..n in the DH URDF frames."""
        raise NotImplementedError

    def _extra_feasible(self, q, previous=None) -> bool:
        return True

    # -- URDF --------------------------------------------------------------------------------------
    def _urdf(self, mass_factor: float) -> str:
        links = []
        for k, (name, m, com, inertia, shapes) in enumerate(self._links()):
            f = 1.0 if k == 0 else mass_factor  # the base is fixed: its mass does nothing
            links.append(U.Link(name, m * f, com, [[f * v for v in row] for row in inertia], shapes))
        # the end-effector frame: a (nearly) massless link on a fixed joint, scaled alike
        links.append(U.Link("tool", 1e-6 * mass_factor, (0, 0, 0), tuple(1e-9 * mass_factor if k < 3 else 0.0
                                                                         for k in range(6))))
        joints = U.dh_joints(self.rows, self.convention, [lk.name for lk in links[:-1]], tool_link="tool")
        return U.chain_urdf(self.name, links, joints)

    def link_frames(self, q) -> list:
        """World poses (4×4) of the URDF link frames 1..n at q (n,)."""
        return U.dh_joint_frames(self.rows, q, self.convention)

    def fk(self, q) -> np.ndarray:
        """End-effector position (3,) or (N, 3) m: the DH chain's last frame (the tool frame's
        origin), vectorised over rows of q."""
        Q = np.atleast_2d(np.asarray(q, dtype=float))
        T = np.broadcast_to(np.eye(4), (len(Q), 4, 4))
        for i, row in enumerate(self.rows):
            T = T @ _dh_batch(row, Q[:, i], self.convention)
        out = T[:, :3, 3]
        return out[0] if np.ndim(q) == 1 else out

    # -- the nominal model (the paper's analytical model) --------------------------------------
    def _model(self):
        """The nominal body (sim.RigidModel's, in the session the feasibility checks share)."""
        return self.model.body

    def _setup_checks(self, session, body) -> None:
        pass

    def close(self) -> None:
        """Release the PyBullet session of the model and the feasibility checks."""
        self.model.close()

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """The analytical model: rigid-body RNE on the NOMINAL (published) parameters, no friction,
        (n,) or (N, n) N·m (N for a prismatic joint): PyBullet's on the nominal body, equal to
        our own :meth:`rne` to round-off (tested)."""
        return self.model.inverse_dynamics(q, qd, qdd)

    def mass_matrix(self, q) -> np.ndarray:
        """Nominal M(q): (n, n) or (N, n, n)."""
        return self.model.mass_matrix(q)

    def gravity(self, q) -> np.ndarray:
        """Nominal gravity torques g(q): (n,) or (N, n)."""
        return self.model.gravity(q)

    def real_inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """The REAL arm's rigid-body torques (its friction excluded): mass_factor × the nominal
        ones, since every moving link's mass and inertia are scaled alike."""
        return float(self.params.mass_factor) * self.inverse_dynamics(q, qd, qdd)

    # -- our own recursive Newton-Euler, vectorised over samples ------------------------------------
    def joint_frames_batch(self, Q) -> np.ndarray:
        """(N, n, 4, 4) world poses of the URDF link frames (joint i on frame i's z axis) at Q (N, n)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        T = np.broadcast_to(np.eye(4), (len(Q), 4, 4))
        out = []
        for i, row in enumerate(self.rows):
            if self.convention == "modified":
                T = T @ _dh_batch(row, Q[:, i], "modified")
                out.append(T)
            else:  # Rz(θ + q)·Tz(d) onto the joint's frame, then the row's Tx(a)·Rx(α)
                onto = U.DHRow(0.0, 0.0, row.d, row.theta, row.prismatic)
                out.append(T @ _dh_batch(onto, Q[:, i], "standard"))
                T = out[-1] @ (U.translation(row.a, 0.0, 0.0) @ U.rot_x(row.alpha))
        return np.stack(out, axis=1)

    def rne(self, q, qd, qdd, real: bool = False, gravity: float = 9.81) -> np.ndarray:
        """Joint torques (n,) or (N, n) by recursive Newton-Euler on the DH frames and the link
        inertials of the URDF (nominal; ``real=True``: the real arm's), no friction, written
        here independently of PyBullet: velocities and accelerations outward from the base (at
        rest, accelerating at +g to stand for gravity), link forces and moments back inward.
        The tool link rides on link n (fixed joint) and is folded into it."""
        one = np.ndim(q) == 1
        Q, V, A = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
        N, n = Q.shape
        frames = self.joint_frames_batch(Q)
        R, o = frames[..., :3, :3], frames[..., :3, 3]
        z = R[..., :, 2]
        f = float(self.params.mass_factor) if real else 1.0
        w = np.zeros((N, 3))
        dw = np.zeros((N, 3))
        acc = np.tile([0.0, 0.0, float(gravity)], (N, 1))  # of the current frame origin
        o_prev = np.zeros((N, 3))
        F, M, r = [], [], []
        for i in range(n):
            m, c, I = self._rne_links[i]
            prism = self.rows[i].prismatic
            d = o[:, i] - o_prev
            acc = acc + np.cross(dw, d) + np.cross(w, np.cross(w, d))
            if prism:
                acc = acc + 2 * np.cross(w, V[:, i, None] * z[:, i]) + A[:, i, None] * z[:, i]
            else:
                dw = dw + A[:, i, None] * z[:, i] + np.cross(w, V[:, i, None] * z[:, i])
                w = w + V[:, i, None] * z[:, i]
            ri = np.einsum("nij,j->ni", R[:, i], c)  # frame origin -> COM, world
            a_c = acc + np.cross(dw, ri) + np.cross(w, np.cross(w, ri))
            Iw = np.einsum("nij,jk,nlk->nil", R[:, i], np.asarray(I), R[:, i])
            F.append(f * m * a_c)
            M.append(f * (np.einsum("nij,nj->ni", Iw, dw) + np.cross(w, np.einsum("nij,nj->ni", Iw, w))))
            r.append(ri)
            o_prev = o[:, i]
        tau = np.zeros((N, n))
        f_next, n_next = np.zeros((N, 3)), np.zeros((N, 3))
        for i in reversed(range(n)):
            lever = (o[:, i + 1] - o[:, i]) if i + 1 < n else np.zeros((N, 3))
            n_i = M[i] + np.cross(r[i], F[i]) + n_next + np.cross(lever, f_next)
            f_i = F[i] + f_next
            tau[:, i] = np.einsum("ni,ni->n", f_i if self.rows[i].prismatic else n_i, z[:, i])
            f_next, n_next = f_i, n_i
        return tau[0] if one else tau

    def friction(self, qd, tau_coulomb=None) -> np.ndarray:
        """Viscous friction ON the joints, −b·qd, plus the Coulomb torque if given (…, n)."""
        out = -np.asarray(self.params.b) * np.asarray(qd, dtype=float)
        return out if tau_coulomb is None else out + tau_coulomb

    def stability_number(self, q) -> float:
        """max dt·eig(M_real(q)⁻¹·diag(b)) over rows of q: the explicit viscous term is stable < 2."""
        B = np.diag(self.params.b)
        M = self.mass_matrix(np.atleast_2d(q)) * float(self.params.mass_factor)
        return float(max(np.abs(np.linalg.eigvals(np.linalg.solve(m, B))).max() for m in M) * self.params.dt)

    # -- waypoints -------------------------------------------------------------------------------
    def sample_range(self) -> tuple[np.ndarray, np.ndarray]:
        """The joint ranges waypoints are drawn from: ``lower``, ``upper`` (n,), inside the URDF's
        hard limits (the rows' lower/upper) so that tracking errors never reach a stop."""
        return self.lower.copy(), self.upper.copy()

    def within_limits(self, q) -> bool:
        """q (n,) inside the waypoint ranges."""
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.lower) and np.all(q <= self.upper))

    def peak_speed(self, q, previous) -> np.ndarray:
        """Peak joint speed (n,) rad/s (m/s) of the cubic segment (eq. 14, at rest at both ends)
        from ``previous`` to ``q`` in ``segment_time``: 1.5·|Δq|/T, at the segment's middle."""
        dq = np.asarray(q, dtype=float) - np.asarray(previous, dtype=float)
        return 1.5 * np.abs(dq) / float(self.params.segment_time)

    def speed_limits(self) -> np.ndarray:
        """The published joint velocity limits (n,) rad/s (torso m/s), from the DH rows."""
        return np.array([r.velocity for r in self.rows], dtype=float)

    def within_speed(self, q, previous=None) -> bool:
        """The segment from ``previous`` to q keeps every joint at or below its published
        velocity limit (always true for the first waypoint). The paper's segments are fixed in
        duration (MICO 8 s, Fetch 4 s) and "take into consideration the actuator
        specifications"; a uniform draw over the ranges alone would ask up to 1.9× the MICO's
        base limit (0.63 rad/s) and 1.5× the Fetch's roll limits (1.57 rad/s), so a waypoint too
        far from the previous one is redrawn (MoveIt, the paper's Fetch planner, times its
        trajectories within the same published velocity limits)."""
        if previous is None:
            return True
        return bool(np.all(self.peak_speed(q, previous) <= self.speed_limits()))

    def feasible(self, q, previous=None) -> bool:
        """A waypoint q (n,) is kept if inside the joint ranges, reachable from ``previous`` in
        one segment within the published speed limits, and the arm's own test holds."""
        return self.within_limits(q) and self.within_speed(q, previous) and self._extra_feasible(q, previous)

    def waypoints(self, n: int, rng=None, max_tries: int = 200_000) -> np.ndarray:
        """n feasible waypoints (n, dof) drawn uniformly over :meth:`sample_range`, in order."""
        gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        lo, hi = self.sample_range()
        out, tries = [], 0
        while len(out) < n:
            tries += 1
            if tries > max_tries:
                raise RuntimeError(f"only {len(out)} of {n} feasible waypoints in {max_tries} draws")
            q = gen.uniform(lo, hi)
            if self.feasible(q, out[-1] if out else None):
                out.append(q)
        self.last_waypoint_draws = tries
        return np.array(out)

    # -- tracking --------------------------------------------------------------------------------
    def track(self, waypoints, progress: bool = False, desc: str = "") -> Dataset:
        """Follow cubic segments through ``waypoints`` (K, n) (at rest at each, eq. 14) with the
        computed-torque PID on the nominal model; the real arm starts at rest at waypoint 0.

        Logs every ``record_every`` steps (row 0 at t = 0): q, qd, qdd = (qd_next − qd)/dt, tau
        the commanded torque; extras "ee" (N, 3) DH end-effector position, "q_ref", "qd_ref",
        "qdd_ref" (N, n) the reference, "friction" (N, n) the Coulomb torque the friction
        motors applied on that step, "segment" (N,) int.
        """
        P = self.params
        wp = np.asarray(waypoints, dtype=float)
        n, dt, every = self.n_joints, float(P.dt), int(P.record_every)
        K = int(round(P.segment_time / dt))
        if abs(K * dt - P.segment_time) > 1e-9 * P.segment_time:
            raise ValueError("segment_time must be a whole number of steps dt")
        w = float(P.omega)
        kp, kd, ki = 3 * w * w, 3 * w, w ** 3
        b = [float(v) for v in P.b]
        model = self._model()
        mc, mid = model.client, model.id
        ID = mc.calculateInverseDynamics
        idx = tuple(range(n))
        names = ("q", "qd", "qdd", "tau", "q_ref", "qd_ref", "qdd_ref", "friction")
        blocks, rows, steps = [], [], []  # a segment's rows (flat lists) become one float array
        t0 = _time.perf_counter()
        with Session(dt=dt) as session:
            body = session.load(self.urdf)
            body.set_state(wp[0].tolist())
            coulomb_motors(body, P.fc)
            c = session.client
            states, step, motor = c.getJointStates, c.stepSimulation, c.setJointMotorControlArray
            bid, joints, mode = body.id, list(body.joints), _load_pybullet().TORQUE_CONTROL
            st = states(bid, joints)
            q = [s[0] for s in st]
            qd = [s[1] for s in st]
            ie = [0.0] * n
            k_total = 0
            segs = tqdm(range(len(wp) - 1), desc=desc or self.name, disable=not progress, mininterval=1.0)
            for s in segs:
                q0, dq = wp[s].tolist(), (wp[s + 1] - wp[s]).tolist()
                T = K * dt
                for k in range(K):
                    x = k / K
                    h, hd, hdd = 3 * x * x - 2 * x ** 3, (6 * x - 6 * x * x) / T, (6 - 12 * x) / (T * T)
                    qr = [q0[i] + dq[i] * h for i in idx]
                    vr = [dq[i] * hd for i in idx]
                    ar = [dq[i] * hdd for i in idx]
                    e = [qr[i] - q[i] for i in idx]
                    ed = [vr[i] - qd[i] for i in idx]
                    ie = [ie[i] + e[i] * dt for i in idx]
                    a = [ar[i] + kp * e[i] + kd * ed[i] + ki * ie[i] for i in idx]
                    tau = ID(mid, q, qd, a)
                    motor(bid, joints, mode, forces=[tau[i] - b[i] * qd[i] for i in idx])
                    step()
                    st = states(bid, joints)
                    q1 = [st[i][0] for i in idx]
                    qd1 = [st[i][1] for i in idx]
                    if k_total % every == 0:
                        steps.append(k_total)
                        rows.append(q + qd + [(qd1[i] - qd[i]) / dt for i in idx] + list(tau) + qr + vr + ar
                                    + [st[i][3] for i in idx])
                    q, qd = q1, qd1
                    k_total += 1
                blocks.append(np.array(rows, dtype=float).reshape(-1, len(names) * n))
                rows = []
        wall = _time.perf_counter() - t0
        self.last_run = {"steps": k_total, "wall_s": wall, "steps_per_s": k_total / max(wall, 1e-9)}
        flat = np.vstack(blocks)
        arr = {name: flat[:, j * n:(j + 1) * n] for j, name in enumerate(names)}
        steps = np.array(steps)
        arr["t"] = steps * dt
        arr["segment"] = steps // K
        extras = {k: arr[k] for k in ("q_ref", "qd_ref", "qdd_ref", "friction", "segment")}
        extras["ee"] = self.fk(arr["q"])
        meta = {"plant": type(self).__name__, "params": asdict(P), "n_waypoints": int(len(wp)),
                "n_steps": int(k_total)}
        return Dataset(t=arr["t"], q=arr["q"], qd=arr["qd"], tau=arr["tau"], qdd=arr["qdd"],
                       extras=extras, meta=json.loads(json.dumps(meta)))

    # -- torque control (closed loop, any feedforward) ----------------------------------------------
    def model_torque(self, q, qd, qdd) -> np.ndarray:
        """The REAL arm's exact joint torques for a motion, (n,) or (N, n): its rigid body
        (:meth:`real_inverse_dynamics`) plus what its friction takes, b·qd + fc·sign(qd) (at rest the
        Coulomb part is whatever holds the joint, taken as 0). A perfect feedforward wherever the
        joints move; the reference an exact model gives where a study needs one."""
        qd = np.asarray(qd, dtype=float)
        return (self.real_inverse_dynamics(q, qd, qdd) + np.asarray(self.params.b) * qd
                + np.asarray(self.params.fc) * np.sign(qd))

    def torque_session(self) -> "ArmTorqueSession":
        """A stepper for closed-loop runs (``studylib.control.track``): the real arm under
        TORQUE_CONTROL, one ``params.dt`` a step, its viscous and exact Coulomb friction acting as
        in :meth:`track`. Close it, or use it as a context manager."""
        return ArmTorqueSession(self)

    def dataset(self, n_waypoints: int, seed: int = 0, progress: bool = True) -> Dataset:
        """One random trajectory (sections 4.1-4.2): ``n_waypoints`` feasible waypoints from
        ``seed`` tracked by :meth:`track`; extras as there, "waypoints" in the meta."""
        wp = self.waypoints(n_waypoints, np.random.default_rng(seed))
        ds = self.track(wp, progress=progress, desc=f"{self.name} trajectory {seed}")
        ds.meta.update(seed=int(seed), waypoints=wp.tolist(), waypoint_draws=int(self.last_waypoint_draws))
        return ds

    # -- pictures --------------------------------------------------------------------------------
    _camera = {"target": (0.0, 0.0, 0.3), "distance": 1.2, "yaw": 40.0, "pitch": -20.0}

    def snapshot(self, q=None, width: int = 480, height: int = 360) -> np.ndarray:
        """RGB image (height, width, 3) uint8 of the arm at q (default: its home pose)."""
        with Session(dt=self.params.dt) as session:
            body = session.load(self.urdf)
            body.set_state(self.home.tolist() if q is None else list(q))
            return session.snapshot(width=width, height=height, **self._camera)


class ArmTorqueSession:
    """The real arm under torque control, one dt a ``step``: the stepper of ``studylib.control``.

    ``reset(q, qd)`` sets the state; ``step(tau)`` applies tau (n floats: N·m, N for the torso) for
    one step with TORQUE_CONTROL while the arm's friction acts (the viscous −b·qd in the applied
    torque, exact Coulomb friction by the friction motors, as :meth:`_DHArm.track`), and returns
    the new (q, qd) as tuples. The caller logs what it commands.
    """

    def __init__(self, arm: _DHArm):
        self.params = arm.params
        self.n = arm.n_joints
        self._session = Session(dt=float(arm.params.dt))
        self._tau = (0.0,) * self.n
        b = tuple(float(v) for v in arm.params.b)
        idx = tuple(range(self.n))
        law = lambda q, qd, u: tuple(self._tau[i] - b[i] * qd[i] for i in idx)  # noqa: E731
        self._body = self._session.load(arm.urdf)
        self._body.set_state(arm.home.tolist(), [0.0] * self.n)
        coulomb_motors(self._body, arm.params.fc)
        self._loop = TorqueLoop(self._session, self._body, law, apply="motor")
        self._state = self._loop.read()[:2]

    def reset(self, q, qd=None):
        """Put the arm at q (n,) with velocity qd (n,) (default 0); returns (q, qd)."""
        self._body.set_state(list(q), None if qd is None else list(qd))
        coulomb_motors(self._body, self.params.fc)
        self._state = self._loop.read()[:2]
        return self._state

    def step(self, tau):
        """Apply tau (n floats) for one step with friction acting; returns the new (q, qd)."""
        self._tau = tuple(float(v) for v in tau)
        q, qd, _ = self._loop.step(*self._state)
        self._state = (q, qd)
        return q, qd

    def close(self) -> None:
        self._session.close()

    def __enter__(self) -> "ArmTorqueSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class MicoPlant(_DHArm):
    """The 4-DOF Kinova MICO of Table 1 on a table (base at z = 0). See the module docstring."""

    name = "mico"
    convention = "modified"
    n_joints = 4
    home = np.array([0.6, -1.0, -0.3, 0.0])  # upper arm forward-up, forearm forward and down
    _camera = {"target": (0.12, 0.05, 0.28), "distance": 1.1, "yaw": 60.0, "pitch": -20.0}

    def __init__(self, params: MicoParams | None = None):
        super().__init__(params if params is not None else MicoParams())

    def _rows(self):
        return mico_rows()

    def _ranges(self):
        return list(MICO_TABLE_RANGES)

    def published_to_dh(self, q=None) -> list:
        """Pose (4×4) of each published link frame in our DH link frame at q (default 0, where the
        inertials are carried over; the table's missing lateral offsets make it drift ≤ 1 cm)."""
        q0 = np.zeros(4) if q is None else np.asarray(q, dtype=float)
        return [np.linalg.inv(a) @ b for a, b in zip(self.link_frames(q0), mico_published_frames(q0)[0])]

    def _links(self):
        shapes = _mico_shapes()
        rel = self.published_to_dh()
        base_m, base_c, base_i = MICO_LINKS["link_base"]
        out = [("base", base_m, base_c, U.inertia_matrix(base_i), shapes["link_base"])]
        for k, name in enumerate(("link_1", "link_2", "link_3", "link_4")):
            m, c, i = _merged_mico_hand() if name == "link_4" else MICO_LINKS[name]
            m, c, i = U.transform_inertial(m, c, i, rel[k])
            out.append((name, m, c, i, [_move_shape(sh, rel[k]) for sh in shapes[name]]))
        return out

    def _extra_feasible(self, q, previous=None) -> bool:
        """Section 4.1: the end-effector (forward kinematics) above z_min, to clear the table."""
        return bool(self.fk(q)[2] > self.params.z_min)


class FetchPlant(_DHArm):
    """The Fetch arm of Table 2 on its (fixed) base: prismatic torso lift + 7 revolute joints."""

    name = "fetch"
    convention = "standard"
    n_joints = 8
    home = np.array([0.2, 0.4, -0.4, 0.0, 1.0, 0.0, 0.8, 0.0])  # torso up, arm raised, elbow bent
    _camera = {"target": (0.25, 0.0, 0.7), "distance": 2.0, "yaw": 55.0, "pitch": -15.0}

    def __init__(self, params: FetchParams | None = None):
        super().__init__(params if params is not None else FetchParams())

    def _rows(self):
        return fetch_rows()

    def _ranges(self):
        return fetch_ranges(self.params.range_margin)

    def published_to_dh(self, q=None) -> list:
        """Pose (4×4) of each published link frame in our DH link frame (constant; checked at
        random q in the tests)."""
        q0 = np.zeros(8) if q is None else np.asarray(q, dtype=float)
        return [np.linalg.inv(a) @ b for a, b in zip(self.link_frames(q0), fetch_published_frames(q0)[0])]

    def _links(self):
        shapes = _fetch_shapes()
        rel = self.published_to_dh()
        m, c, i = FETCH_LINKS["base_link"]
        out = [("base_link", m, c, U.inertia_matrix(i), shapes["base_link"])]
        for k, (name, *_) in enumerate(FETCH_JOINTS):
            link = name.replace("_joint", "_link")
            m, c, i = U.transform_inertial(*_merged_fetch(link), rel[k])
            out.append((link, m, c, i, [_move_shape(sh, rel[k]) for sh in shapes[link]]))
        return out

    # -- collision checks (standing in for MoveIt) -------------------------------------------------
    def _setup_checks(self, session, body) -> None:
        c = session.client
        p = _load_pybullet()
        plane = c.createCollisionShape(p.GEOM_PLANE)
        self._ground = c.createMultiBody(0.0, plane)
        n = self.n_joints
        # parent and child touch at their joint by construction and are not checked against
        # each other (MoveIt's "adjacent" pairs); every other pair is, the base (-1) included
        skip = {(k - 1, k) for k in range(n)}
        self._pairs = [(i, j) for i in range(-1, n) for j in range(i + 1, n) if (i, j) not in skip]

    def contacts(self, q) -> list[tuple]:
        """Pairs (link_a, link_b) closer than ``clearance`` at q: self-collisions as PyBullet link
        indices (-1 the base), and ("ground", link) for a moving link at the ground plane."""
        body = self._model()
        c = body.client
        body.set_state(list(q))
        c.performCollisionDetection()
        gap = float(self.params.clearance)
        out = [(i, j) for i, j in self._pairs
               if c.getClosestPoints(body.id, body.id, gap, linkIndexA=i, linkIndexB=j)]
        out += [("ground", j) for j in range(self.n_joints + 1)
                if c.getClosestPoints(body.id, self._ground, gap, linkIndexA=j)]
        return out

    def _extra_feasible(self, q, previous=None) -> bool:
        """Section 4.2: no self-collision and no ground contact at q and along the cubic segment
        from the previous waypoint (``segment_checks`` points)."""
        q = np.asarray(q, dtype=float)
        checks = [q]
        if previous is not None:
            for x in np.linspace(0, 1, int(self.params.segment_checks) + 2)[1:-1]:
                checks.append(previous + (q - previous) * (3 * x * x - 2 * x ** 3))
        return all(not self.contacts(qc) for qc in checks)


# -- post-processing (Figs. 8 and 10) -------------------------------------------------------------
def postprocess(ds: Dataset, trim: float, window: int = 50, n_samples: int | None = None,
                factor: int | None = None) -> Dataset:
    """The paper's processing of a recorded trajectory: drop ``trim`` s at each end, a centred
    moving average over ``window`` samples (50) of every channel (q, qd, qdd, tau and the
    float extras), then keep every ``factor``-th sample (or the factor giving about
    ``n_samples``: MICO 12,000, Fetch 60,000 per trajectory). Integer extras are kept as sampled.
    """
    if (n_samples is None) == (factor is None):
        raise ValueError("give exactly one of n_samples and factor")
    keep = (ds.t >= ds.t[0] + trim) & (ds.t <= ds.t[-1] - trim)
    if keep.sum() < window:
        raise ValueError(f"trimming {trim} s at each end leaves {int(keep.sum())} samples (< window {window})")
    part = ds.select(keep)
    if factor is None:
        factor = max(1, int(round(len(part) / int(n_samples))))
    smooth = lambda x: downsample(moving_average(x, window), factor, antialias=False)  # noqa: E731
    extras = {k: (smooth(v) if np.issubdtype(v.dtype, np.floating) else v[::factor])
              for k, v in part.extras.items()}
    meta = dict(part.meta, postprocess={"trim_s": float(trim), "window": int(window), "factor": int(factor)})
    return Dataset(t=part.t[::factor], q=smooth(part.q), qd=smooth(part.qd), tau=smooth(part.tau),
                   qdd=None if part.qdd is None else smooth(part.qdd), extras=extras, meta=meta)
