"""Compile-time reachability: every wrist pose a plan commands, through the cell's robot.

The cell's robot (runtime.robots, by `[robot] kind`) is asked for each
MOVE_FREE target and for the deepest pose of each mating primitive, from the
joints of the pose before (the home joints at first), as the executor will;
an unreachable pose or a joint beyond its limit becomes a diagnostic on the
instruction's line, naming the joint, the angle and its range.
"""
from __future__ import annotations

import numpy as np

from runtime import plan as P
from runtime.cellmodel import CellModel
from runtime.robots.base import Unreachable
from tal.diagnostics import Diagnostic, Span

_DEPTH_PRIMITIVES = (P.Insert, P.Press, P.Screw, P.MoveGuarded, P.Pull)


def poses_of(plan: P.Plan):
    """(line, why, pose) for every task-space pose the plan will command, in order.

    A contact primitive's pose is where it would end: the last free-motion pose
    moved along its direction by its full distance (the deepest it may go).
    """
    last = None
    for prim in plan.primitives:
        if type(prim) is P.MoveFree:
            last = prim.pose
            yield prim.line, prim.why, last
        elif isinstance(prim, _DEPTH_PRIMITIVES) and last is not None:
            dx, dy, dz = getattr(prim, "direction", (0.0, 0.0, -1.0))
            dist = prim.depth_mm if type(prim) is P.Insert else prim.distance_mm if hasattr(prim, "distance_mm") else 0.0
            if type(prim) is P.Screw:
                dist = prim.turns * prim.pitch_mm
            x, y, z = last[:3]
            yield prim.line, prim.KIND.lower(), (round(x + dx * dist, 3), round(y + dy * dist, 3), round(z + dz * dist, 3), *last[3:])


def reach_diagnostics(cell: CellModel, plan: P.Plan, spans: dict | None = None) -> list[Diagnostic]:
    """Diagnostics for unreachable poses; `spans` maps a line to its instruction's span (for the caret)."""
    spans = spans or {}
    robot = cell.robot
    diags, seen = [], set()
    verdict: dict[tuple, Unreachable | np.ndarray] = {}   # programs revisit the same poses: solve each once
    current = np.asarray(robot.home_joints_deg, dtype=float)
    for line, why, pose in poses_of(plan):
        if pose not in verdict:
            try:
                verdict[pose] = robot.move_joints(P.pose_matrix(pose), current).joints_deg
            except Unreachable as exc:
                verdict[pose] = exc
        found = verdict[pose]
        if not isinstance(found, Unreachable):
            current = found
            continue
        if line in seen:
            continue
        seen.add(line)
        x, y, z, roll, pitch, yaw = pose
        diags.append(Diagnostic(f"the {robot.name} cannot reach the {why} pose ({x:.1f}, {y:.1f}, {z:.1f} mm, "
                                f"rpy {roll:.1f}°, {pitch:.1f}°, {yaw:.1f}°): {found}", spans.get(line) or Span.point(line, 1),
                                "move the part or the fixture in the cell model within the arm's reach"))
    return diags
