"""Grasping a part on the moving belt by tracking it (thesis §2.2 and its ref. [4], Petriu, Goguen
and Karoui, "Multi-sensor robotic tracking and grasping", 1987).

The plan's grasp pose is made for the part at the pick point; GNT said where the part was, how
fast it moves and when (runtime.conveyor.Grant), so the executor's free motion has brought the
hand to the grasp pose over the point where the part *will* be (SimBackend.request returns the
grant predicted for the pick point). From there, every control cycle:

  1. predict: the part's offset from the pick point is v·(t − t_pick), v and t_pick from the grant;
  2. servo to intercept: the hand holds until the part comes, then moves with it, starting a
     little early on a parabola that meets the part's motion with its velocity (no step in speed);
     a hand that arrived late closes the gap at most CATCH_MM_S faster than the belt;
  3. guarded close: once the hand moves with the part, the gripper closes over CLOSE_S while the
     hand keeps tracking, and the grasp is what the closed gripper holds (SimCell.grasp: the part
     between the jaws, or OBJFAIL). A part that passes the end of the belt first has fallen off.

The servo's lag at 30 mm/s is 0.27 mm here (9 ms), under the gripper's 3 mm capture: no lag
compensation; the error that matters is the prediction's (the vision's position, velocity and
timestamp errors over the seconds from the image to the grasp).
"""
from __future__ import annotations

import math

import numpy as np

CLOSE_S = 0.3           # the gripper closes in this (assumed: the thesis gives no figure)
RAMP_S = 0.2            # half the parabola that brings the hand to the belt's speed
CATCH_MM_S = 40.0       # how much faster than the belt a late hand closes the gap
MATCHED_MM = 0.5        # the hand moves with the part once it is this close to its predicted offset


def track_and_grasp(backend, obj: str, grant, t_pick: float, belt) -> tuple[bool, dict]:
    """Track the part `obj` from the grasp pose over the pick point and close on it. Returns
    (grasped, what happened: for the trace). Raises SafetyStop as any servo cycle does."""
    v = np.asarray(grant.velocity_mm_s, float)
    start = np.asarray(backend.flange(), float)       # 4x4: the hand keeps its orientation
    cmd = start.copy()
    dt = backend.cycle_s
    speed = float(np.linalg.norm(v))
    t_arrive = backend.time_s()
    # the part is past the end of the belt after this (and the belt's service parks it)
    t_gone = t_pick + (belt.c.run_out_mm + 1.0) / max(speed, 1e-6)
    closing_at = None
    while True:
        t = backend.time_s() + dt
        s = t - t_pick
        if s <= -RAMP_S:
            offset = 0.0
        elif s < RAMP_S:
            offset = (s + RAMP_S) ** 2 / (4 * RAMP_S)         # meets v·s with speed v at s = RAMP_S
        else:
            offset = s
        desired = start[:3, 3] + v * offset
        gap = desired - cmd[:3, 3]
        step = (speed + CATCH_MM_S) * dt
        n = float(np.linalg.norm(gap))
        cmd[:3, 3] = desired if n <= step else cmd[:3, 3] + gap * (step / n)
        backend.servo_flange(cmd)
        if obj not in belt.riders:                              # off the end (or taken away)
            return False, _info("fell off the end of the belt", t_arrive, t_pick, closing_at, backend)
        # n is the gap before this cycle's step: the command is on the prediction when the step closed it
        # (at 18.6 Hz the belt alone moves the prediction 1.6 mm a cycle, beyond MATCHED_MM)
        matched = s >= RAMP_S and (n <= MATCHED_MM or n <= step)
        if closing_at is None and matched:
            closing_at = backend.time_s()
        if closing_at is not None and backend.time_s() >= closing_at + CLOSE_S - 1e-9:
            ok = bool(backend.sim.grasp(obj))
            if ok:
                belt.riders.pop(obj, None)                      # held: the belt moves on under it
            return ok, _info("grasped" if ok else "the part was not between the jaws as they closed",
                             t_arrive, t_pick, closing_at, backend)
        if backend.time_s() > t_gone:
            return False, _info("the part passed the end before the hand caught it", t_arrive, t_pick,
                                closing_at, backend)


def _info(what: str, t_arrive: float, t_pick: float, closing_at, backend) -> dict:
    return {"outcome": what, "hand_early_s": round(t_pick - t_arrive, 3),
            "close_start_s": None if closing_at is None else round(closing_at, 4),
            "t": round(backend.time_s(), 4)}


def lateral_error_mm(backend, obj: str) -> float:
    """How far the gripper's centre is from the part's grasp frame across the approach (a test's view)."""
    sim = backend.sim
    T_G = sim.hand_pose() @ sim.cell.tool.matrix()
    T = sim.object_pose(obj) @ sim.cell.objects[obj].grasp.matrix()
    d = np.linalg.inv(T) @ T_G
    return math.hypot(d[0, 3], d[1, 3])
