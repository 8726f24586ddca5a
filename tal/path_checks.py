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
  * poses whose hand does not point down (the flip station's), and the executor's
    own motions (the flip station's steps, recoveries);
  * the palm and the wrist housing, a part tilted in the grasp, the location noise
    of the parts and the grants' corrections (the plan's nominal poses are checked).
"""
from __future__ import annotations

import functools
import math

import numpy as np

from runtime import footprint, geometry, plan as P
from runtime.jaws import jaw_width_mm
from runtime.cellmodel import CellModel
from tal.checker import Task
from tal.diagnostics import Diagnostic, Span

SAMPLE_MM = 5.0
TOL_MM = 1.0                   # touching at the end of a move is planned (a part set down)
FINGER_MM = 8.0                # the fingers' thickness (runtime/sim/gripper.py)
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
    for step in plan.steps:
        held, grasp, last, last_why, released = None, None, None, "", None
        hit_once = False
        # a removal draws its part out of its host: the held part is in it, not into it
        leaving = next((cell.sides[p.asm_side].obj for p in step.primitives
                        if type(p) is P.Mated and p.removed and p.asm_side in cell.sides), None)
        for prim in step.primitives:
            if isinstance(prim, P.MoveFree):
                T = _pose_matrix(prim.pose)
                if last is not None and not hit_once:
                    hit = _segment(cell, world, last, T, tool, held, grasp, open_half, step, leaving)
                    if hit:
                        span = spans.get(step.line) or Span.point(step.line, 1)
                        out.append(Diagnostic(
                            f"the hand's path from the {last_why} pose to the {prim.why} pose runs into "
                            f"{hit[0]}: {hit[1]}", span,
                            "plan the parts or the order so that the hand stays clear (a coarse check of the "
                            "straight path; the arm moves joint-interpolated)"))
                        hit_once = True
                last, last_why = T, prim.why or "free"
            elif isinstance(prim, P.Grasp):
                held = prim.obj
                grasp = cell.objects[prim.obj].grasp.matrix()
            elif isinstance(prim, P.Flip):
                grasp = geometry.FLIP @ grasp if grasp is not None else None
                last = None                      # the station's own steps are not checked
            elif isinstance(prim, (P.Pull, P.Insert)) and last is not None:
                if isinstance(prim, P.Pull):
                    d, dist = np.asarray(prim.direction, float), prim.distance_mm
                else:
                    d, dist = -cell.side_in_base(prim.hole_side)[:3, 2], prim.depth_mm
                last = geometry.translate(*(d / (np.linalg.norm(d) or 1.0) * dist)) @ last
            elif isinstance(prim, P.Release):
                if held is not None and last is not None and grasp is not None:
                    released = (held, last @ tool @ geometry.inverse(grasp))
                held = None
            elif isinstance(prim, P.Mated):
                if prim.removed:
                    world.pop(prim.obj, None)
                elif step.line in settled:
                    world[prim.obj] = settled[step.line]
                elif released is not None and released[0] == prim.obj:
                    world[prim.obj] = released[1]
    return out


@functools.lru_cache(maxsize=4096)
def _pose_matrix(pose) -> np.ndarray:
    """A plan pose's 4x4 (shared between calls: never changed in place here)."""
    return P.pose_matrix(pose)


_SEEN: dict = {}           # segments already checked: a program repeats its moves (bounded below)


def _segment(cell, world, A, B, tool, held, grasp, open_half, step, leaving=None):
    """(what, why) of the first obstacle the hand meets between wrist poses A and B, or None
    (remembered: the same cell, path, held part and standing parts give the same answer)."""
    key = (id(cell), A.tobytes(), B.tobytes(), held, step_obj(step), leaving, open_half,
           tuple(sorted((n, p.tobytes()) for n, p in world.items())))
    if key not in _SEEN:
        if len(_SEEN) > 20000:
            _SEEN.clear()
        # the cell is kept with the answer, so that its id is not reused by another while cached
        _SEEN[key] = (cell, _segment_now(cell, world, A, B, tool, held, grasp, open_half, step, leaving))
    return _SEEN[key][1]


def _segment_now(cell, world, A, B, tool, held, grasp, open_half, step, leaving=None):
    down = np.array([0.0, 0.0, -1.0])
    for T in (A, B):
        if float((T @ tool)[:3, 2] @ down) < 0.99:
            return None                          # the hand does not point down: not checked
    n = max(1, math.ceil(float(np.linalg.norm(B[:3, 3] - A[:3, 3])) / SAMPLE_MM))
    half = jaw_width_mm(cell.objects[held]) / 2 if held else open_half
    own = {held, step_obj(step)}
    ga = A @ tool
    world = _near(cell, world, ga[:3, 3], (B @ tool)[:3, 3], held, grasp, half)
    for i in range(n + 1):
        G = np.array(ga)
        G[:3, 3] = ga[:3, 3] + ((B @ tool)[:3, 3] - ga[:3, 3]) * (i / n)     # the grip moves with the wrist
        bodies = [(f"finger {k + 1}", FINGER, G @ geometry.translate(0, side * (half + FINGER_MM / 2), -FINGER.size_mm[2] / 2))
                  for k, side in enumerate((-1, 1))]
        if held:
            bodies.append((f"the held {held}", cell.objects[held], G @ geometry.inverse(grasp)))
        for name, pose in world.items():
            if name in own:
                continue
            o = cell.objects[name]
            for what, body, at in bodies:
                if name == leaving and body is not FINGER:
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
    reach = math.hypot(half + FINGER_MM, FINGER.size_mm[0] / 2, FINGER.size_mm[2])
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
    """A finger as the footprint module sees a part: a box along the approach, its tip at {G}."""
    shape = "box"
    size_mm = (10.0, FINGER_MM, 40.0)            # runtime/sim/gripper.py: 10 wide, 8 thick, palm to grip


FINGER = _Finger()
