"""Checks of a finished plan that need its numbers: time against TIMEOUT, moments at the sensor, TORQTHR.

The checker judges each constraint alone; these judge what the planner made
of them: a mating that cannot cover its distance within its TOUT (a warning:
it will end in MATFAIL), a force whose moment at the FS6-120A exceeds the
cell's torque_limit (the safety stop would end it first), a TORQTHR stop
below the insertion's own correction trigger, and an insertion's thresholds
below the noise of a sensor that has a precision (the UR5e's: a warning, the
strategy would act on noise), and a fastening verb's thresholds (TORQTHR, FORCETHR, its
pull and turn-back checks) within 3σ of that noise (a warning: a single reading's noise
would stop it, or pass its check, by itself).
"""
from __future__ import annotations

import math

import numpy as np

from runtime import plan as P
from runtime.cellmodel import CellModel
from tal.checker import Task
from tal.diagnostics import Diagnostic, Span

_TIMED = (P.Insert, P.Press, P.Pull)


def plan_diagnostics(cell: CellModel, plan: P.Plan, tasks: list[Task]) -> list[Diagnostic]:
    by_line = {t.line: t for t in tasks}
    diags: list[Diagnostic] = []
    for step in plan.steps:
        task = by_line.get(step.line)
        if task is None:
            continue
        diags.extend(_timing(step, task))
        diags.extend(_moments(cell, step, task))
        diags.extend(_moment_stop(step, task))
        diags.extend(_below_noise(cell, step, task))
        diags.extend(_fastening_below_noise(cell, step, task))
    return diags


def _span(task: Task, *names: str) -> Span:
    for n in names:
        if n in task.constraint_spans:
            return task.constraint_spans[n]
    return task.span or Span.point(task.line, 1)


def _timing(step: P.Step, task: Task) -> list[Diagnostic]:
    out = []
    for prim in step.primitives:
        if not isinstance(prim, _TIMED) or prim.speed_mm_s <= 0:
            continue
        dist = prim.depth_mm if isinstance(prim, P.Insert) else prim.distance_mm
        need = dist / prim.speed_mm_s
        if need > prim.timeout_s:
            out.append(Diagnostic(
                f"the {prim.KIND.lower()} covers {dist:g} mm at {prim.speed_mm_s:g} mm/s, which takes {need:.3g} s: "
                f"longer than its TIMEOUT of {prim.timeout_s:g} s, so it would end in MATFAIL (timeout)",
                _span(task, "TIMEOUT", "SPEED"), f"raise TIMEOUT to more than {need:.3g} s, or SPEED",
                severity="warning"))
    return out


def _moments(cell: CellModel, step: P.Step, task: Task) -> list[Diagnostic]:
    """The moment each force of the step makes at the sensor: |r × F| plus any torque about the axis."""
    if not task.sensed:
        return []
    limit = cell.defaults.torque_limit_nm
    origin = cell.T_S_B.matrix()[:3, 3]
    held = cell.T_P_W(task.obj_side)
    point, direction = None, np.array([0.0, 0.0, -1.0])
    worst = None
    for prim in step.primitives:
        if type(prim) is P.MoveFree and prim.why in ("position", "grasp"):
            wrist = P.pose_matrix(prim.pose)
            point = (wrist @ held)[:3, 3]
            if cell.sensor.on_flange:       # the sensor's axis is the flange's: it rides with the part
                origin = wrist[:3, 3]
        if hasattr(prim, "direction"):
            direction = np.asarray(prim.direction, dtype=float)
        force, twist = _force_of(prim)
        if not force or point is None:
            continue
        d = direction / (np.linalg.norm(direction) or 1.0)
        r = point - origin               # |r × d| by hand: np.cross cost a 10,000-line check a second
        arm_mm = math.sqrt((r[1] * d[2] - r[2] * d[1]) ** 2 + (r[2] * d[0] - r[0] * d[2]) ** 2
                           + (r[0] * d[1] - r[1] * d[0]) ** 2)
        moment = float(np.hypot(force * arm_mm / 1000.0, twist))
        if moment > limit and (worst is None or moment > worst[0]):
            worst = (moment, force, arm_mm, twist, prim)
    if worst is None:
        return []
    moment, force, arm_mm, twist, prim = worst
    extra = f" and {twist:g} N·m about its axis" if twist else ""
    most = max(0.0, (limit ** 2 - twist ** 2)) ** 0.5 * 1000.0 / arm_mm if arm_mm else 0.0
    return [Diagnostic(
        f"a force of {force:g} N ({prim.KIND.lower()}) at {task.asm_side}, {arm_mm:.0f} mm off the sensor's axis{extra}, "
        f"makes {moment:.2f} N·m at the sensor: beyond the cell's torque_limit ({limit:g} N·m), which would stop it",
        _span(task, "FORCETHR", "TORQTHR"),
        f"at most {most:.3g} N there, or move the spot closer to the sensor's axis in the cell model")]


def _force_of(prim) -> tuple[float, float]:
    """(force along the motion, torque about it) that a primitive pushes to by design."""
    kind = type(prim)
    if kind is P.Press:
        return prim.force_n, 0.0
    if kind is P.Insert:
        return prim.fz_th1_n, 0.0
    if kind is P.Screw:
        return prim.push_force_n, prim.torque_nm
    if kind is P.Twist:
        return prim.push_force_n, 0.0      # its torque_limit_nm is a stop, not a torque it seeks
    # a PULL's force_limit_n and a contact's stop force are limits too
    return 0.0, 0.0


def _moment_stop(step: P.Step, task: Task) -> list[Diagnostic]:
    out = []
    for prim in step.primitives:
        if type(prim) is P.Insert and prim.moment_stop_nm:
            trigger = max(prim.mx_th_nm, prim.my_th_nm)
            if prim.moment_stop_nm <= trigger:
                out.append(Diagnostic(
                    f"TORQTHR of {prim.moment_stop_nm:g} N·m would stop the insertion at or below its own correction "
                    f"trigger (Mx/My threshold {trigger:g} N·m): the corrections of §5.3.3 could never act",
                    _span(task, "TORQTHR"),
                    "TORQTHR on an insertion is a stop: set it above the moments a normal insertion meets"))
    return out


def _below_noise(cell: CellModel, step: P.Step, task: Task) -> list[Diagnostic]:
    """Insertion thresholds (Whitney's, from the cell's angular_error, or the instruction's) that the
    sensor's 1σ noise crosses by itself: the strategy would take noise for contact."""
    from runtime.host_filter import host_average, reading_sigma
    s = cell.sensor
    sigma = reading_sigma(s)              # the host's mean of n readings: σ / √n
    if sigma is None:
        return []
    n = host_average(s)
    sf, sm = sigma
    out = []
    from runtime.control import STRATEGIES, resolve
    for prim in step.primitives:
        if type(prim) is not P.Insert:
            continue
        if getattr(STRATEGIES.get(resolve(prim.strategy, cell.defaults.strategy, prim.pins)), "NOISE_AWARE", False):
            continue                      # its deadbands come from this noise, not from these thresholds
        low = [f"{name} {value:g} {unit}" for name, value, unit, sigma in (
            ("Fz_th2", prim.fz_th2_n, "N", sf),
            ("Fx", prim.fx_th_n, "N", sf), ("Fy", prim.fy_th_n, "N", sf),
            ("Mx", prim.mx_th_nm, "N·m", sm), ("My", prim.my_th_nm, "N·m", sm))
            if value < sigma]
        if low:
            out.append(Diagnostic(
                f"the insertion's thresholds {', '.join(low)} are below the {s.kind} sensor's precision "
                f"as the host reads it ({sf:.2g} N, {sm:.2g} N·m 1σ: {s.force_precision_n:g} N, "
                f"{s.torque_precision_nm:g} N·m per reading, the mean of {n}): "
                "the strategy would correct on noise",
                _span(task, "FORCETHR"), "a sensor with less noise, or a part whose forces are larger",
                severity="warning"))
    return out


NOISE_SIGMAS = 3.0     # a stop or a check this close to the noise is crossed by one reading (0.1 % each)


def _fastening_thresholds(prim) -> list[tuple[str, float, str]]:
    """(what, value, N | N·m) of a fastening primitive's stops and checks that the sensor decides."""
    from runtime.verbs import fastening_kind, peg_retain, push_twist
    kind = fastening_kind(prim)
    if type(prim) is P.Screw:
        return [("TORQTHR", prim.torque_nm, "N·m")]
    if type(prim) is P.Twist:
        return [("TORQTHR", prim.torque_limit_nm, "N·m"),
                ("the lock check's turn back", push_twist.CHECK_TORQUE_NM, "N·m")]
    if type(prim) is P.Press and kind == "push_twist":
        return [("FORCETHR", prim.force_n, "N"), ("the lock check's pull", push_twist.CHECK_PULL_N, "N")]
    if type(prim) is P.Press and kind == "peg_retain":
        return [("FORCETHR", prim.force_n, "N"), ("the retention check's pull", peg_retain.CHECK_PULL_N, "N")]
    if type(prim) is P.Press and kind == "force_fit":
        return [("FORCETHR", prim.force_n, "N")]
    return []


def _fastening_below_noise(cell: CellModel, step: P.Step, task: Task) -> list[Diagnostic]:
    """A fastening verb's stops and checks within NOISE_SIGMAS of the sensor's 1σ noise."""
    s = cell.sensor
    if s.force_precision_n is None or s.torque_precision_nm is None:
        return []
    low: list[str] = []
    for prim in step.primitives:
        for what, value, unit in _fastening_thresholds(prim):
            sigma = s.torque_precision_nm if unit == "N·m" else s.force_precision_n
            text = f"{what} {value:g} {unit}"
            if value < NOISE_SIGMAS * sigma and text not in low:
                low.append(text)
    if not low:
        return []
    return [Diagnostic(
        f"{', '.join(low)} within {NOISE_SIGMAS:g}σ of the {s.kind} sensor's noise "
        f"({s.force_precision_n:g} N, {s.torque_precision_nm:g} N·m 1σ): one noisy reading can stop the "
        "verb or pass its check by itself",
        _span(task, "TORQTHR", "FORCETHR"),
        f"thresholds above {NOISE_SIGMAS:g}σ ({NOISE_SIGMAS * s.force_precision_n:g} N, "
        f"{NOISE_SIGMAS * s.torque_precision_nm:g} N·m), or a sensor with less noise", severity="warning")]
