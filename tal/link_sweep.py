"""The arm's links along their joint paths against what stands in the cell, before anything moves.

path_checks.py checks the hand along the straight line between planned poses. The links
move as the joints do: the executor turns every joint from where it is to the pose's
solution by the robot's move rule (Robot.move_joints, the sim backend's _joints: on the
UR5e the nearest one on the arm's present shoulder and elbow branches) at once, so the
path is the straight line in joint space. The flip station's moves (runtime/flip.py) are
followed too (flip_moves), with the part landing where planned. Here, for a robot whose data give its links' solids
(Robot.body.shapes: the UR5e's cylinders, runtime/robots/ur5e.toml), that line is sampled
so that no solid moves more than SAMPLE_MM between samples; each solid becomes spheres of
its radius along its axis, half a radius apart (between them its surface sags by 3 % of
the radius), and none may reach more than TOL_MM into the box or upright cylinder of a
standing part (the fixed objects and what the plan has placed, as path_checks keeps them).

A cylinder is taken as the capsule round its axis: a flat end's rim is covered, at the price
of a cap up to its radius beyond the end (the wrist 3's below the flange face: the hand's
own region, which path_checks checks as fingers; the others end inside the next housing).

What it does not catch:
  * a part thinner than the sampling (SAMPLE_MM of the solids' motion) passed through
    between two samples;
  * the joint path of motions the plan does not hold: the executor's recoveries and
    searches, the strategies' corrections in contact;
  * at the flip station, where the part really lands (the vision's look moves the regrasp
    by ~10 mm in the runs) and the station itself (its ledge is not a standing part: the
    hand goes down onto it);
  * the SIR-1's links: sir1.toml gives no shapes (the simulator's arm.py has them);
  * the conveyor and parts on it (they are not standing parts of the cell model).
"""
from __future__ import annotations

import functools
import math

import numpy as np

from runtime import flip, footprint
from runtime.robots.base import Unreachable
from runtime.robots.ur5e import dh_transform

SAMPLE_MM = 10.0
TOL_MM = 1.0
MAX_SAMPLES = 400


def has_shapes(robot) -> bool:
    return bool(getattr(getattr(robot, "body", None), "shapes", ()))


def joints_to(robot, pose: np.ndarray, q: np.ndarray | None) -> np.ndarray | None:
    """The joints the executor takes for `pose` from `q` (None: unreachable, or no start)."""
    if q is None:
        return None
    try:
        return np.asarray(robot.move_joints(pose, q).joints_deg, float)
    except Unreachable:
        return None


def flip_moves(cell, obj: str, T_flange: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """The flip station's moves (runtime/flip.py) as (why, flange pose), from the flange at
    T_flange, the part turned over where planned (the vision's look in the run)."""
    tool = cell.tool.matrix()
    T_G = np.asarray(T_flange, float) @ tool
    back = np.linalg.inv(tool)
    steps = flip.station_moves(cell, obj, T_G) + flip.regrasp_moves(cell, obj, T_G, flip.nominal_turned(cell, obj))
    return [(why, T @ back) for why, T in steps]


def _frames(robot, q: np.ndarray) -> list[np.ndarray]:
    """D-H frames 1..n in {B} for joints q (degrees)."""
    out, t = [], np.eye(4)
    for theta, link in zip(q, robot.body.links):
        t = t @ dh_transform(math.radians(float(theta) + link.theta_offset_deg), link)
        out.append(t)
    return out


@functools.lru_cache(maxsize=8)
def _local(robot) -> tuple:
    """Per link, the spheres of its solids in its own D-H frame: ((link index, centres k x 3 mm), ...),
    and all radii and shape names in that order."""
    per_link: dict[int, list] = {}
    radii, names = [], []
    for s in sorted(robot.body.shapes, key=lambda s: s.link):
        a, b = np.asarray(s.from_mm, float), np.asarray(s.to_mm, float)
        length = float(np.linalg.norm(b - a))
        n = max(1, math.ceil(length / (s.radius_mm / 2)))      # a capsule: see the module notes
        ts = np.linspace(0.0, 1.0, n + 1)
        per_link.setdefault(s.link - 1, []).append(a + ts[:, None] * (b - a))
        radii.extend([s.radius_mm] * len(ts))
        names.extend([s.name] * len(ts))
    links = tuple((k, np.concatenate(v)) for k, v in sorted(per_link.items()))
    return links, np.array(radii), tuple(names)


def _spheres(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple, np.ndarray]:
    """Centres (k x 3, mm), radii, shape names and link indices (0-based) of the spheres that
    make up the solids at q."""
    frames = _frames(robot, q)
    links, radii, names = _local(robot)
    centres = np.concatenate([pts @ frames[k][:3, :3].T + frames[k][:3, 3] for k, pts in links])
    link_of = np.concatenate([np.full(len(pts), k) for k, pts in links])
    return centres, radii, names, link_of


def _sweep_bound_mm(robot, qa: np.ndarray, qb: np.ndarray) -> float:
    """How far any sphere can move on the line qa -> qb, bounded as Σ_j R_j·|Δθ_j| (R_j the
    farthest sphere of links j.. from joint j's axis, at qa and at qb): a joint turning a solid
    about its own axis (the wrist 3's roll) moves nothing."""
    bound = 0.0
    for q in (qa, qb):
        frames = [np.eye(4)] + _frames(robot, q)
        centres, _, _, link_of = _spheres(robot, q)
        total = 0.0
        for j in range(len(robot.body.links)):
            mine = centres[link_of >= j]
            if not len(mine):
                continue
            o, z = frames[j][:3, 3], frames[j][:3, 2]
            r = float(np.max(np.linalg.norm(np.cross(mine - o, z), axis=1)))
            total += r * abs(math.radians(float(qb[j] - qa[j])))
        bound = max(bound, total)
    return bound


def _depth(obj, pose: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """How far each sphere reaches into the part (mm; ≤ 0: clear)."""
    local = (centres - pose[:3, 3]) @ pose[:3, :3]
    half = footprint.extent(obj)
    if obj.shape == "cylinder":
        q = np.stack([np.hypot(local[:, 0], local[:, 1]) - half[0], np.abs(local[:, 2]) - half[2]], axis=1)
    else:
        q = np.abs(local) - half
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    inside = np.minimum(q.max(axis=1), 0.0)
    return radii - (outside + inside)


def sweep_hit(robot, world: dict, cell, qa: np.ndarray, qb: np.ndarray, skip=()) -> tuple | None:
    """(link, part, depth mm, joints) of the first solid that runs into a standing part on the
    joint-space line qa -> qb, or None."""
    parts = [(name, cell.objects[name], pose) for name, pose in world.items() if name not in skip]
    if not parts or not np.any(qb != qa):
        return None
    n = min(MAX_SAMPLES, max(1, math.ceil(_sweep_bound_mm(robot, qa, qb) / SAMPLE_MM)))
    qs = [qa + (qb - qa) * (i / n) for i in range(n + 1)]
    _, radii, names = _local(robot)
    centres = np.stack([_spheres(robot, q)[0] for q in qs])          # samples x spheres x 3
    flat = centres.reshape(-1, 3)
    k = len(radii)
    best = None                                                      # (sample, sphere, part, depth)
    for name, obj, pose in parts:
        reach = float(np.linalg.norm(footprint.extent(obj))) + float(radii.max()) + TOL_MM
        near = np.flatnonzero(np.linalg.norm(flat - pose[:3, 3], axis=1) <= reach)
        if not len(near):
            continue
        flat_depth = np.full(len(flat), -np.inf)
        flat_depth[near] = _depth(obj, pose, flat[near], radii[near % k])
        depth = flat_depth.reshape(n + 1, k)
        hits = np.flatnonzero(depth.max(axis=1) > TOL_MM)
        if len(hits) and (best is None or hits[0] < best[0]):
            sphere = int(np.argmax(depth[hits[0]]))
            best = (int(hits[0]), sphere, name, float(depth[hits[0], sphere]))
    if best is not None:
        sample, sphere, name, d = best
        return names[sphere], name, d, qs[sample]
    return None
