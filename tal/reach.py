"""Compile-time reachability: every wrist pose a plan commands, through the SIR-1 model.

The kinematic model (runtime/robots/sir1.py) is consulted for each MOVE_FREE
target and for the deepest pose of each mating primitive; an unreachable pose
or a joint beyond its limit becomes a diagnostic on the instruction's line.
"""
from __future__ import annotations

import numpy as np

from runtime import plan as P
from runtime.cellmodel import Cell
from tal.diagnostics import Diagnostic, Span

_DEPTH_PRIMITIVES = (P.Insert, P.Press, P.Screw, P.MoveGuarded, P.Pull)


def _model():
    try:
        from runtime.robots import sir1
    except ImportError:
        return None
    return sir1.default_model() if hasattr(sir1, "default_model") else None


def poses_of(plan: P.Plan):
    """(line, why, wrist pose) for every pose the plan will command, in order."""
    last = None
    for prim in plan.primitives:
        if isinstance(prim, P.MoveFree):
            last = np.array(prim.wrist, dtype=float)
            yield prim.line, prim.why, tuple(last)
        elif isinstance(prim, _DEPTH_PRIMITIVES) and last is not None:
            d = np.array(getattr(prim, "direction", (0.0, 0.0, -1.0)), dtype=float)
            dist = getattr(prim, "distance_mm", None) or getattr(prim, "depth_mm", 0.0)
            if isinstance(prim, P.Insert):
                dist = prim.depth_mm
            end = last.copy()
            end[:3] = last[:3] + d * dist
            yield prim.line, prim.KIND.lower(), tuple(end)


def reach_diagnostics(cell: Cell, plan: P.Plan) -> list[Diagnostic]:
    model = _model()
    if model is None:
        return []
    from runtime.robots.sir1 import Unreachable
    diags, seen = [], set()
    for line, why, pose in poses_of(plan):
        try:
            model.reach(*pose)
        except Unreachable as exc:
            if line in seen:
                continue
            seen.add(line)
            x, y, z, roll, pitch = pose
            diags.append(Diagnostic(f"the SIR-1 cannot reach the {why} pose ({x:.1f}, {y:.1f}, {z:.1f} mm, roll {roll:.1f}°, "
                                    f"pitch {pitch:.1f}°): {exc}", Span.point(line, 1),
                                    "move the part or the fixture in the cell model within the arm's reach"))
    return diags
