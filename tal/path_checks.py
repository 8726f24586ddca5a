"""A coarse check of the hand's free paths against what stands in the cell, before anything moves.

For each instruction, the wrist's path between consecutive planned free-motion poses
(MOVE_FREE) is sampled every SAMPLE_MM along the straight line between them. At
each sample the hand is its two fingers, boxes from the grip point up to the palm
(open: across the widest part of the cell and the grasp capture, as
runtime/sim/gripper.py; closed on the held part: its width across the jaws), and
the held part where the grasp puts it. None may overlap by more than TOL_MM what
stands in the cell at that moment: the fixed objects and the parts the plan has
placed so far, upright, with their footprints and heights (runtime/footprint.py).
The part the instruction picks up is not an obstacle to its own grasp, nor the
host a removal draws its part out of to that part.

What it does not catch (the simulator's solid arm does, runtime/sim/gripper.py):
  * the real path: the SIR-1 moves joint-interpolated, not straight (a sweep from a
    low pose can bow out by tens of mm);
  * the links: the forearm and the upper arm are not checked, only the hand;
  * poses whose hand does not point down (the flip station's: its moves are followed
    by the links' sweep, and the hand again from the station's lift on), and the
    executor's own motions (recoveries, searches);
  * the palm and the wrist housing, a part tilted in the grasp, the location noise
    of the parts and the grants' corrections (the plan's nominal poses are checked).
"""
from __future__ import annotations

import functools
import math

import numpy as np

from runtime import flip, footprint, geometry, plan as P
from runtime.jaws import FINGER_THICK_MM, FINGER_WIDE_MM, finger_length_mm, jaw_width_mm
from runtime.cellmodel import CellModel
from tal import link_sweep
from tal.checker import Task
from tal.diagnostics import Diagnostic, Span

SAMPLE_MM = 5.0
TOL_MM = 1.0                   # touching at the end of a move is planned (a part set down)
FINGER_MM = FINGER_THICK_MM     # the fingers' thickness (runtime/jaws.py)
OPEN_MARGIN_MM = 3.0           # the open jaws beyond the widest part (the grasp capture)


def path_diagnostics(cell: CellModel, plan: P.Plan, tasks: list[Task],
                     settled: dict | None = None, world: dict | None = None) -> list[Diagnostic]:
    """settled: line → the pose the planner left that line's part at (where it rests after the
    release: a peg let go in an upward hole slides to the floor); else where it was let go.
    world: the parts standing before the plan's first step (default: the cell model's fixed and
    assembled ones; the language server checks one line at a time with the planner's)."""
    settled = settled or {}
    spans = {t.line: t.span for t in tasks}
    open_half = max((jaw_width_mm(o) for o in cell.objects.values() if o.location.kind != "fixed"),
                    default=0.0) / 2 + OPEN_MARGIN_MM
    if world is None:
        world = {o.name: cell.object_in_base(o.name) for o in cell.objects.values()
                 if o.location.kind in ("fixed", "assembled")}
    world = {n: pose for n, pose in world.items() if not getattr(cell.objects[n], "station", "")}
    out: list[Diagnostic] = []
    tool = cell.tool.matrix()
    standing = _standing_key(world)          # the caches' key of `world`, renewed when it changes
    # the joints the arm is at, for a robot whose links are solid (link_sweep.py): from its home
    q = np.asarray(cell.robot.home_joints_deg, float) if link_sweep.has_shapes(cell.robot) else None
    for step in plan.steps:
        at_rest = settled.get(step.line)
        # a program repeats its instructions: the same step on the same standing parts, the same answer
        key = (id(cell), standing, open_half, tuple(P.text_less_line(p) for p in step.primitives),
               None if at_rest is None else at_rest.tobytes(), None if q is None else np.round(q, 6).tobytes())
        memo = _STEPS.get(key)
        if memo is None:
            if len(_STEPS) > 20000:
                _STEPS.clear()
            # the cell is kept with the answer, so that its id is not reused by another while cached
            memo = _STEPS[key] = (cell, *_step(cell, world, standing, step, tool, open_half, at_rest, q))
        _, hit, changes, q = memo
        for name, pose in changes:
            if pose is None:
                world.pop(name, None)
            else:
                world[name] = pose
        if changes:
            standing = _standing_key(world)
        if hit:
            span = spans.get(step.line) or Span.point(step.line, 1)
            if hit[0] == "hand":
                out.append(Diagnostic(
                    f"the hand's path from the {hit[1]} pose to the {hit[2]} pose runs into {hit[3]}: {hit[4]}", span,
                    "plan the parts or the order so that the hand stays clear (a coarse check of the "
                    "straight path; the arm moves joint-interpolated)"))
            else:
                out.append(Diagnostic(
                    f"the {cell.robot.name}'s joint path from the {hit[1]} pose to the {hit[2]} pose runs into "
                    f"{hit[3]}: {hit[4]}", span,
                    "plan the poses or the parts so that the arm's links stay clear (the joints move "
                    "together to each pose's nearest solution on the arm's present branches)"))
    return out


_STEPS: dict = {}           # steps already checked (bounded in path_diagnostics)


def _step(cell, world: dict, standing, step, tool, open_half, at_rest, q=None):
    """The first hit along one step's free paths, ("hand" or "links", from, to, what, why) or None,
    the changes the step makes to the standing parts, [(name, pose or None: taken away)], and
    the joints it ends at (q: where it starts, None: links not checked). `world` is not changed
    (the caller applies the changes)."""
    world, changes = dict(world), []
    held, grasp, part_in_grip, last, last_why, released = None, None, None, None, "", None
    hit = None
    picked = step_obj(step)
    # a removal draws its part out of its host: the held part is in it, not into it
    leaving = next((cell.sides[p.asm_side].obj for p in step.primitives
                    if type(p) is P.Mated and p.removed and p.asm_side in cell.sides), None)
    for prim in step.primitives:
        kind = type(prim)
        if kind is P.MoveFree:
            T = _pose_matrix(prim.pose)
            if last is not None and hit is None:
                h = _segment(cell, world, standing, last, T, tool, held, grasp, open_half, picked, leaving)
                if h:
                    hit = ("hand", last_why, prim.why, h[0], h[1])
            qn = link_sweep.joints_to(cell.robot, T, q)
            if qn is not None and hit is None:
                hit = _links_hit(cell, world, q, qn, {held, picked}, last_why or "start", prim.why or "free")
            q = qn if qn is not None else q
            last, last_why = T, prim.why or "free"
        elif kind is P.Grasp:
            held = prim.obj
            grasp = cell.objects[prim.obj].grasp.matrix()
            part_in_grip = _inverse(grasp)
        elif kind is P.Flip:
            grasp = geometry.FLIP @ grasp if grasp is not None else None
            part_in_grip = None if grasp is None else geometry.inverse(grasp)
            # the station's own moves (runtime/flip.py), the part landing where planned: the links
            # along them; the hand goes down onto the ledge, and is checked again from the lift on
            moves = [] if last is None or flip.station(cell) is None else link_sweep.flip_moves(cell, prim.obj, last)
            for why, T in moves:
                qn = link_sweep.joints_to(cell.robot, T, q)
                if qn is not None and hit is None:
                    hit = _links_hit(cell, world, q, qn, {held, picked}, last_why, why)
                q = qn if qn is not None else q
                last, last_why = T, why
            if not moves:
                last = None
        elif kind in (P.Pull, P.Insert) and last is not None:
            d = np.asarray(getattr(prim, "direction", (0.0, 0.0, -1.0)), float)
            dist = prim.distance_mm if kind is P.Pull else prim.depth_mm
            if kind is P.Insert:
                d = -cell.side_in_base(prim.hole_side)[:3, 2]
            last = geometry.translate(*(d / (np.linalg.norm(d) or 1.0) * dist)) @ last
            qn = link_sweep.joints_to(cell.robot, last, q)
            q = qn if qn is not None else q
        elif kind is P.Release:
            if held is not None and last is not None and part_in_grip is not None:
                released = (held, last @ tool @ part_in_grip)
            held = None
        elif kind is P.Mated:
            change = None
            if prim.removed:
                change = (prim.obj, None)
            elif at_rest is not None:
                change = (prim.obj, at_rest)
            elif released is not None and released[0] == prim.obj:
                change = (prim.obj, released[1])
            if change:
                changes.append(change)
                if change[1] is None:
                    world.pop(prim.obj, None)
                else:
                    world[prim.obj] = change[1]
                standing = _standing_key(world)
    return hit, changes, q


def _links_hit(cell, world, q, qn, skip, from_why, to_why):
    """("links", from, to, part, why) of the first link solid that runs into a standing part on
    the joint path q -> qn, or None."""
    h = link_sweep.sweep_hit(cell.robot, world, cell, q, qn, skip=skip)
    if h is None:
        return None
    return ("links", from_why, to_why, h[1], f"its {h[0].replace('_', ' ')} would be {h[2]:.1f} mm into it, "
            f"the joints at ({', '.join(f'{v:.1f}' for v in h[3])})°")


def _standing_key(world: dict) -> tuple:
    return tuple(sorted((n, p.tobytes()) for n, p in world.items()))


@functools.lru_cache(maxsize=256)
def _inverse_of(grasp_bytes: bytes) -> np.ndarray:
    return geometry.inverse(np.frombuffer(grasp_bytes).reshape(4, 4))


def _inverse(t: np.ndarray) -> np.ndarray:
    """A grasp's inverse, shared (a program grasps the same few parts thousands of times)."""
    return _inverse_of(t.tobytes())


@functools.lru_cache(maxsize=4096)
def _pose_matrix(pose) -> np.ndarray:
    """A plan pose's 4x4 (shared between calls: never changed in place here)."""
    return P.pose_matrix(pose)


_SEEN: dict = {}           # segments already checked: a program repeats its moves (bounded below)


def _segment(cell, world, standing, A, B, tool, held, grasp, open_half, picked, leaving=None):
    """(what, why) of the first obstacle the hand meets between wrist poses A and B, or None
    (remembered: the same cell, path, held part and standing parts give the same answer;
    `standing` is _standing_key(world))."""
    key = (id(cell), A.tobytes(), B.tobytes(), held, picked, leaving, open_half, standing)
    hit = _SEEN.get(key)
    if hit is None:
        if len(_SEEN) > 20000:
            _SEEN.clear()
        # the cell is kept with the answer, so that its id is not reused by another while cached
        hit = _SEEN[key] = (cell, _segment_now(cell, world, A, B, tool, held, grasp, open_half, picked, leaving))
    return hit[1]


def _segment_now(cell, world, A, B, tool, held, grasp, open_half, picked, leaving=None):
    down = np.array([0.0, 0.0, -1.0])
    for T in (A, B):
        if float((T @ tool)[:3, 2] @ down) < 0.99:
            return None                          # the hand does not point down: not checked
    n = max(1, math.ceil(float(np.linalg.norm(B[:3, 3] - A[:3, 3])) / SAMPLE_MM))
    half = jaw_width_mm(cell.objects[held]) / 2 if held else open_half
    own = {held, picked}
    ga = A @ tool
    fg = finger(cell)
    world = _near(cell, world, ga[:3, 3], (B @ tool)[:3, 3], held, grasp, half)
    for i in range(n + 1):
        G = np.array(ga)
        G[:3, 3] = ga[:3, 3] + ((B @ tool)[:3, 3] - ga[:3, 3]) * (i / n)     # the grip moves with the wrist
        bodies = [(f"finger {k + 1}", fg, G @ geometry.translate(0, side * (half + FINGER_MM / 2), -fg.size_mm[2] / 2))
                  for k, side in enumerate((-1, 1))]
        if held:
            bodies.append((f"the held {held}", cell.objects[held], G @ geometry.inverse(grasp)))
        for name, pose in world.items():
            if name in own:
                continue
            o = cell.objects[name]
            for what, body, at in bodies:
                if name == leaving and body is not fg:
                    continue
                depth = footprint.overlap_mm(body, at, o, pose)
                if depth > TOL_MM:
                    return name, (f"{what if what.startswith('the') else 'a ' + what} would be {depth:.1f} mm into it, "
                                  f"the grip point at ({G[0, 3]:.1f}, {G[1, 3]:.1f}, {G[2, 3]:.1f}) mm")
    return None


def _near(cell, world: dict, p0: np.ndarray, p1: np.ndarray, held, grasp, half: float) -> dict:
    """The standing parts the hand can reach on the straight path p0 -> p1 of its grip point:
    bounding spheres (conservative), so the sampled overlaps run only for those (a 160-line
    program's check spent most of its time on parts a metre away)."""
    fg = finger(cell)
    reach = math.hypot(half + FINGER_MM, fg.size_mm[0] / 2, fg.size_mm[2])
    if held:
        reach = max(reach, float(np.linalg.norm(grasp[:3, 3]) + np.linalg.norm(footprint.extent(cell.objects[held]))))
    d = p1 - p0
    dd = float(d @ d)
    out = {}
    for name, pose in world.items():
        c = pose[:3, 3]
        t = 0.0 if dd == 0.0 else min(1.0, max(0.0, float((c - p0) @ d) / dd))
        gap = float(np.linalg.norm(c - (p0 + t * d)))
        if gap <= reach + float(np.linalg.norm(footprint.extent(cell.objects[name]))) + TOL_MM:
            out[name] = pose
    return out


def step_obj(step) -> str | None:
    g = next((p for p in step.primitives if type(p) is P.Grasp), None)
    return g.obj if g else None


class _Finger:
    """A finger as the footprint module sees a part: a box along the approach, its tip at {G}
    (runtime/jaws.py's, as runtime/sim/gripper.py builds it: from the palm's face to the grip)."""
    shape = "box"

    def __init__(self, length_mm: float):
        self.size_mm = (FINGER_WIDE_MM, FINGER_MM, length_mm)


@functools.lru_cache(maxsize=8)
def _finger_of(length_mm: float) -> _Finger:
    return _Finger(length_mm)


def finger(cell) -> _Finger:
    """The cell's finger: as long as its tool reaches beyond the palm (the SIR-1's 40 mm, the UR5e's 130)."""
    return _finger_of(finger_length_mm(float(cell.tool.xyz_mm[2])))
