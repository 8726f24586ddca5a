"""A round hole with a 45° chamfer, made of boxes that MuJoCo collides exactly.

MuJoCo has no concave primitive, so the bore is a ring of N flat facets (boxes
whose inner faces are tangent to the bore circle), the chamfer a ring of boxes
tilted 45° with their inner faces tangent to the chamfer cone, and the top face
round the chamfer a ring of flat boxes.

How far is a ring of facets from the round hole? A round peg touches a facet
near the facet's centre, and the nearest facet normal is never more than π/N
off the peg's offset direction, so the peg meets the wall at most
gap·(1/cos(π/N) − 1) later than in a round hole, where gap is the radial gap
at that height: in the bore 16.5 µm · 1.9 % = 0.3 µm for N = 16 (C = 0.001),
but at the top of a 1 mm chamfer 1.0165 mm · 1.9 % = 20 µm, and the creases
between chamfer facets push a peg sideways. So the rings do not stand still:
the ideal hole is round, any turn of it about its axis is the same hole, and
the rings are turned (their body's pose in its parent is changed between
steps, so the turn carries no velocity and drags nothing) to put a facet
centre where the probing peg end is. The chamfer is then exact where the peg
meets it, with 16 facets instead of the ~50 a fixed ring would need for 2 µm.

Where the chamfer meets the bore and the top, the boxes' ends are buried in the
neighbouring ring, so no box edge stands out for the peg to catch on; the only
edges the peg meets are the two circular edges of the chamfer (135° corners).
The rings fill a circle; four fixed corner boxes and a floor fill the rest of
the hole's square in the block (add_hole_corners), their faces buried behind
the rings.

All lengths here are metres (MuJoCo's units); the hole frame {H} has its origin
on the axis in the entrance plane (the top face) and z out of the hole.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class HoleGeometry:
    radius: float          # bore radius R (m)
    depth: float           # usable depth below the entrance plane (m)
    chamfer: float         # axial = radial size of the 45° chamfer (m)
    outer: float           # the hole replaces a square of half side `outer` round the axis (m)

    @property
    def mouth_radius(self) -> float:
        return self.radius + self.chamfer


def square_half_side(radius: float, chamfer: float) -> float:
    """Half side of the square of block material the hole's rings replace."""
    return radius + chamfer + max(0.001, 0.1 * radius)


_Z = np.array([0.0, 0.0, 1.0])


def _zquat(angle: float) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, _Z, angle)
    return q


def _mulquat(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mulQuat(q, a, b)
    return q


def add_hole_rings(body, hole: HoleGeometry, n: int, name: str, geom_kw: dict) -> list:
    """Add the top, chamfer and bore rings of one hole to `body` (its frame is {H}).

    Returns the added geoms. `geom_kw` gives contact settings for every box."""
    R, c, depth = hole.radius, hole.chamfer, hole.depth
    # The rings fill the circle of radius `outer`; add_hole_corners fills the
    # square's corners beyond it.
    reach = hole.outer * 1.001
    half = np.pi / n
    geoms = []

    def add(kind: str, i: int, size, pos, quat):
        g = body.add_geom(name=f"{name}_{kind}{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                          size=list(size), pos=list(pos), quat=list(quat), **geom_kw)
        geoms.append(g)

    # Bore: facets tangent to the circle R, from the chamfer's foot to the bottom.
    t_bore = reach - R
    h_bore = depth - c
    for i in range(n):
        a = 2 * np.pi * i / n
        rc = R + t_bore / 2
        w = (R + t_bore) * np.tan(half) * 1.02
        add("bore", i, (t_bore / 2, w, h_bore / 2),
            (rc * np.cos(a), rc * np.sin(a), -c - h_bore / 2), _zquat(a))

    if c > 0:
        # Chamfer: the inner face runs from (R, -c) to (R + c, 0) in (r, z); the box
        # is `t` thick into the material, enough to fill the triangle under the cone.
        t = max(2.0 * c, 0.001)
        L = c * np.sqrt(2.0)
        tilt = np.zeros(4)
        mujoco.mju_axisAngle2Quat(tilt, np.array([0.0, 1.0, 0.0]), np.pi / 4)
        into = np.array([1.0, -1.0]) / np.sqrt(2.0)       # (r, z) into the material
        cr, cz = np.array([R + c / 2, -c / 2]) + into * t / 2
        w = (R + c + t) * np.tan(half) * 1.02
        for i in range(n):
            a = 2 * np.pi * i / n
            add("chamfer", i, (t / 2, w, L / 2), (cr * np.cos(a), cr * np.sin(a), cz),
                _mulquat(_zquat(a), tilt))

        # Top: flat facets from the chamfer's rim outwards, down to the chamfer's foot.
        t_top = reach - (R + c)
        for i in range(n):
            a = 2 * np.pi * i / n
            rc = R + c + t_top / 2
            w = (R + c + t_top) * np.tan(half) * 1.02
            add("top", i, (t_top / 2, w, c / 2), (rc * np.cos(a), rc * np.sin(a), -c / 2), _zquat(a))

    return geoms


def add_hole_corners(body, T_H: np.ndarray, hole: HoleGeometry, height: float, name: str,
                     geom_kw: dict) -> list:
    """The fixed material of a hole's square: the four corners outside the rings'
    circle (boxes turned 45°, their inner faces buried behind the rings) and the
    floor under the hole. `T_H` is {H} in `body`'s frame (metres); `height` is the
    block's height below the entrance plane."""
    s = hole.outer
    t = s * (np.sqrt(2.0) - 1.0)
    geoms = []

    def add(kind: str, i: int, size, pos_h, quat_h):
        pos = T_H[:3, :3] @ np.asarray(pos_h, float) + T_H[:3, 3]
        q_h = np.zeros(4)
        mujoco.mju_mat2Quat(q_h, T_H[:3, :3].flatten())
        g = body.add_geom(name=f"{name}_{kind}{i}", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(size),
                          pos=list(pos), quat=list(_mulquat(q_h, np.asarray(quat_h, float))), **geom_kw)
        geoms.append(g)

    for i in range(4):
        a = np.pi / 4 + i * np.pi / 2
        rc = s + t / 2
        add("corner", i, (t / 2, t * 1.01, height / 2), (rc * np.cos(a), rc * np.sin(a), -height / 2), _zquat(a))
    floor = height - hole.depth
    if floor > 1e-6:
        add("floor", 0, (s, s, floor / 2), (0.0, 0.0, -hole.depth - floor / 2), (1.0, 0.0, 0.0, 0.0))
    return geoms


def phase_quat(base_quat: np.ndarray, probe_xy_in_hole: np.ndarray) -> np.ndarray:
    """World orientation of the rings: {H} turned about its z to face the probe."""
    angle = float(np.arctan2(probe_xy_in_hole[1], probe_xy_in_hole[0]))
    return _mulquat(base_quat, _zquat(angle))


def turn_to(out: np.ndarray, base_quat: np.ndarray, x, y, buf: np.ndarray) -> None:
    """phase_quat(base_quat, (x, y)) written into `out` (a row of body_quat), with `buf` (4) for
    the turn: the same arithmetic without the arrays (it runs at every sensor period)."""
    mujoco.mju_axisAngle2Quat(buf, _Z, float(np.arctan2(y, x)))
    mujoco.mju_mulQuat(out, base_quat, buf)
