"""A tiny URDF text builder for serial chains of revolute joints.

Units: metres, kilograms, kg·m², radians, N·m, rad/s. Inertia tensors are about the link's centre
of mass, in the link frame (``<inertial><origin rpy="0 0 0">``), as 3×3 nested sequences or an
``(ixx, iyy, izz, ixy, ixz, iyz)`` tuple. Everything is generated from parameters; nothing is
downloaded. Load the text with :meth:`studylib.sim.Session.load` (it always uses the inertia
from the file).
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

# RGBA colours, so snapshots look like a robot.
COLOURS = {
    "grey": (0.55, 0.57, 0.6, 1.0),
    "dark": (0.15, 0.16, 0.18, 1.0),
    "orange": (0.95, 0.45, 0.1, 1.0),
    "blue": (0.15, 0.35, 0.8, 1.0),
    "white": (0.92, 0.92, 0.92, 1.0),
    "red": (0.8, 0.15, 0.15, 1.0),
}


# -- inertia helpers (about the centre of mass) --------------------------------------------------
def box_inertia(mass: float, size) -> tuple[float, float, float, float, float, float]:
    """Solid box of ``size = (sx, sy, sz)`` m: ``(ixx, iyy, izz, 0, 0, 0)`` kg·m²."""
    sx, sy, sz = size
    k = mass / 12.0
    return (k * (sy * sy + sz * sz), k * (sx * sx + sz * sz), k * (sx * sx + sy * sy), 0.0, 0.0, 0.0)


def cylinder_inertia(mass: float, radius: float, length: float, axis: str = "z"):
    """Solid cylinder along ``axis`` ('x', 'y' or 'z'): ``(ixx, iyy, izz, 0, 0, 0)`` kg·m²."""
    i_axial = 0.5 * mass * radius * radius
    i_trans = mass * (3.0 * radius * radius + length * length) / 12.0
    diag = {"x": (i_axial, i_trans, i_trans), "y": (i_trans, i_axial, i_trans),
            "z": (i_trans, i_trans, i_axial)}[axis]
    return diag + (0.0, 0.0, 0.0)


def inertia_matrix(inertia) -> list[list[float]]:
    """Either form of an inertia (3×3 or 6-tuple) as a 3×3 nested list."""
    if len(inertia) == 6:
        ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in inertia)
        return [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
    return [[float(v) for v in row] for row in inertia]


# -- chain description ---------------------------------------------------------------------------
_CYL_RPY = {"x": (0.0, math.pi / 2, 0.0), "y": (math.pi / 2, 0.0, 0.0), "z": (0.0, 0.0, 0.0)}


@dataclass
class Shape:
    """Visual+collision geometry: ``kind`` 'box' (size = (sx, sy, sz)) or 'cylinder'
    (size = (radius, length), along ``axis``), centred at ``xyz`` in the link frame; ``colour``
    a name in COLOURS or an RGBA tuple; ``collision=False`` makes it visual only."""

    kind: str
    size: tuple
    xyz: tuple = (0.0, 0.0, 0.0)
    axis: str = "z"
    colour: str = "grey"
    collision: bool = True


@dataclass
class Link:
    """A rigid link: ``mass`` kg, centre of mass ``com`` m (link frame), ``inertia`` about the COM."""

    name: str
    mass: float
    com: tuple = (0.0, 0.0, 0.0)
    inertia: tuple = (1e-6, 1e-6, 1e-6, 0.0, 0.0, 0.0)
    shapes: list[Shape] = field(default_factory=list)


@dataclass
class Joint:
    """A revolute joint from ``parent`` to ``child``: origin ``xyz`` (m) / ``rpy`` (rad) in the
    parent frame, unit ``axis`` in the child frame, limits ``lower``/``upper`` (rad; both None
    makes it ``continuous``), ``effort`` N·m, ``velocity`` rad/s, optional viscous ``damping``
    N·m·s/rad (PyBullet applies it explicitly)."""

    name: str
    parent: str
    child: str
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 1.0)
    lower: float | None = None
    upper: float | None = None
    effort: float = 100.0
    velocity: float = 100.0
    damping: float | None = None


# -- text generation -----------------------------------------------------------------------------
def _v(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _geometry(shape: Shape) -> str:
    if shape.kind == "box":
        return f'<geometry><box size="{_v(shape.size)}"/></geometry>'
    if shape.kind == "cylinder":
        r, length = shape.size
        return f'<geometry><cylinder radius="{float(r)!r}" length="{float(length)!r}"/></geometry>'
    raise ValueError(f"unknown shape kind {shape.kind!r}")


def _shape_xml(shape: Shape) -> str:
    rpy = _CYL_RPY[shape.axis] if shape.kind == "cylinder" else (0.0, 0.0, 0.0)
    origin = f'<origin xyz="{_v(shape.xyz)}" rpy="{_v(rpy)}"/>'
    rgba = COLOURS[shape.colour] if isinstance(shape.colour, str) else tuple(shape.colour)
    material = "rgba_" + "_".join(f"{round(255 * c)}" for c in rgba)
    out = (f'    <visual>{origin}{_geometry(shape)}'
           f'<material name="{material}"><color rgba="{_v(rgba)}"/></material></visual>\n')
    if shape.collision:
        out += f"    <collision>{origin}{_geometry(shape)}</collision>\n"
    return out


def link_xml(link: Link) -> str:
    """One ``<link>`` element."""
    (ixx, ixy, ixz), (_, iyy, iyz), (_, _, izz) = inertia_matrix(link.inertia)
    inertial = (f'    <inertial><origin xyz="{_v(link.com)}" rpy="0 0 0"/><mass value="{float(link.mass)!r}"/>'
                f'<inertia ixx="{ixx!r}" ixy="{ixy!r}" ixz="{ixz!r}" iyy="{iyy!r}" iyz="{iyz!r}" izz="{izz!r}"/>'
                f"</inertial>\n")
    return f'  <link name="{link.name}">\n{inertial}{"".join(_shape_xml(s) for s in link.shapes)}  </link>\n'


def joint_xml(joint: Joint) -> str:
    """One ``<joint>`` element (revolute, or continuous when it has no limits)."""
    limited = joint.lower is not None and joint.upper is not None
    kind = "revolute" if limited else "continuous"
    limit = (f'<limit lower="{float(joint.lower)!r}" upper="{float(joint.upper)!r}" ' if limited else "<limit ")
    limit += f'effort="{float(joint.effort)!r}" velocity="{float(joint.velocity)!r}"/>'
    damping = "" if joint.damping is None else f'<dynamics damping="{float(joint.damping)!r}" friction="0"/>'
    return (f'  <joint name="{joint.name}" type="{kind}"><parent link="{joint.parent}"/>'
            f'<child link="{joint.child}"/><origin xyz="{_v(joint.xyz)}" rpy="{_v(joint.rpy)}"/>'
            f'<axis xyz="{_v(joint.axis)}"/>{limit}{damping}</joint>\n')


def chain_urdf(name: str, links: list[Link], joints: list[Joint]) -> str:
    """URDF text for a robot: ``links[0]`` is the base; ``joints`` connect the rest."""
    body = "".join(link_xml(link) for link in links) + "".join(joint_xml(j) for j in joints)
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n{body}</robot>\n'


def write_urdf(text: str, directory=None) -> Path:
    """Write URDF ``text`` to a new ``.urdf`` file in ``directory`` (a temp dir if None)."""
    directory = Path(directory) if directory is not None else Path(tempfile.mkdtemp(prefix="studylib_urdf_"))
    directory.mkdir(parents=True, exist_ok=True)
    fd, path = tempfile.mkstemp(suffix=".urdf", dir=directory)
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    return Path(path)
