"""The parameters of the station's net: each a firing-time distribution or a
probability, with where it came from and on how many samples.

`defaults(plan)` gives every parameter without measured data: times of the
arm's motions from the plan (distance over commanded speed, straight lines, no
acceleration), TOUT from the plan, the rest assumed and said so.
`runtime.gspn.calibrate` replaces them with measured values.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from runtime import plan as P
from runtime.gspn.net import Deterministic, Distribution, Exponential, Fitted

ASSUMED = "assumed"


@dataclass(frozen=True)
class Param:
    name: str
    value: Distribution | float   # a distribution (times) or a float (probabilities)
    source: str               # "plan: ...", "assumed: ...", "bench FILE: ...", "trace FILE: ..."
    n: int = 0                # samples behind it (0: none, i.e. not measured)

    @property
    def measured(self) -> bool:
        return self.n > 0

    @property
    def dist(self) -> Distribution:
        if isinstance(self.value, (int, float)):
            raise TypeError(f"{self.name} is a probability, not a distribution")
        return self.value

    @property
    def probability(self) -> float:
        if not isinstance(self.value, (int, float)):
            raise TypeError(f"{self.name} is a distribution, not a probability")
        return self.value

    def to_dict(self) -> dict:
        v = self.value
        val: dict[str, object]
        if isinstance(v, float):
            val = {"probability": round(v, 6)}
        else:
            val = {"distribution": type(v).__name__.lower(), "mean_s": round(v.mean, 6), "cv": round(v.cv, 4)}
        return {"name": self.name, **val, "source": self.source, "samples": self.n}


# Stage kinds of a task, in the order of Fig 2.4 / ch. 6
MATING_KINDS = (P.MoveGuarded, P.Insert, P.Press, P.Pull, P.Twist, P.Screw, P.Dwell, P.Flip)
TIMEOUT_KINDS = (P.Insert, P.Press, P.Pull, P.Twist, P.Screw)


@dataclass(frozen=True)
class TaskShape:
    """What of ch. 6's sequence a task goes through, read off its plan step."""
    line: int
    source: str
    obj: str
    presented: bool           # REQ/GNT from the conveyor (a REQUEST primitive)
    mating: bool              # a force-guarded mating phase (TOUT applies)
    removes: bool             # the part leaves the assembly and is put on the conveyor
    timeout_s: float          # TOUT of the mating (0: no mating)
    stage_s: dict             # grasp / orient / mate / retract -> nominal seconds from the plan
    stage_why: dict           # the same -> how it was computed
    insert_s: float = 0.0     # of the mate stage, the INSERT's own nominal seconds (what a bench measures)
    insert_sides: tuple = ()  # (peg side, hole side) of its INSERT


def task_shapes(plan: P.Plan) -> list[TaskShape]:
    out = []
    pos = None
    for step in plan.steps:
        stage = "grasp"
        secs = {"grasp": 0.0, "orient": 0.0, "mate": 0.0, "retract": 0.0}
        why: dict[str, list[str]] = {k: [] for k in secs}
        obj, presented, removes, tout = "", False, False, 0.0
        mating_seen = False
        insert_s = 0.0
        sides: tuple[str, ...] = ()
        for prim in step.primitives:
            if isinstance(prim, P.Request):
                presented, obj = True, prim.obj
                continue
            if isinstance(prim, MATING_KINDS):
                stage, mating_seen = "mate", True
            elif stage == "mate" or (stage == "orient" and isinstance(prim, P.Release)):
                stage = "retract"
            dt, how, pos = _duration(prim, pos)
            secs[stage] += dt
            if how:
                why[stage].append(how)
            if isinstance(prim, P.Insert):
                insert_s, sides = dt, (prim.peg_side, prim.hole_side)
            if isinstance(prim, TIMEOUT_KINDS):
                tout = max(tout, prim.timeout_s)
            if isinstance(prim, P.Grasp):
                obj = obj or prim.obj
                stage = "orient"
            if isinstance(prim, P.Mated) and prim.removed:
                removes = True
        out.append(TaskShape(step.line, step.source, obj, presented, mating_seen and tout > 0, removes, tout,
                             secs, {k: "; ".join(v) for k, v in why.items()}, insert_s, sides))
    return out


def _duration(prim, pos):
    """Nominal seconds of one primitive from the plan, how, and the wrist position after it."""
    if isinstance(prim, P.MoveFree):
        target = np.asarray(prim.pose[:3], dtype=float)
        d = 0.0 if pos is None else float(np.linalg.norm(target - pos))
        return d / prim.speed_mm_s, f"{prim.why or 'move'} {d:.0f} mm at {prim.speed_mm_s:g} mm/s", target
    if isinstance(prim, (P.MoveGuarded, P.Press, P.Pull)):
        return prim.distance_mm / prim.speed_mm_s, f"{prim.KIND} {prim.distance_mm:g} mm at {prim.speed_mm_s:g} mm/s", pos
    if isinstance(prim, P.Insert):
        return prim.depth_mm / prim.speed_mm_s, f"INSERT {prim.depth_mm:g} mm at {prim.speed_mm_s:g} mm/s", pos
    if isinstance(prim, P.Dwell):
        return prim.seconds, f"DWELL {prim.seconds:g} s", pos
    return 0.0, "", pos


# Assumed values where nothing in the plan or the cell model gives them.  Each says so in its source.
ASSUMED_TIMES: dict[str, tuple[Distribution, str]] = {
    "feed": (Exponential(2.0), "assumed: a requested part is fed onto the belt in 2 s on average (exponential)"),
    "convey": (Deterministic(5.0), "assumed: the belt carries a part to its end in 5 s (500 mm at 100 mm/s)"),
    "locate": (Deterministic(0.5), "assumed: the vision system and position sensor locate a part in 0.5 s"),
    "carry_off": (Deterministic(5.0), "assumed: a part put on the belt is carried off in 5 s"),
    "unload": (Deterministic(10.0), "assumed: unloading the product and setting up a fresh base part takes 10 s"),
}
ASSUMED_MATE_CV = 0.1           # measured insertion times vary little (bench medians vs p95)
ASSUMED_P_OBJFAIL = 0.01
ASSUMED_P_TIMEOUT = 0.01
ASSUMED_P_OTHERFAIL = 0.01
MIN_STAGE_S = 0.05              # a stage the plan gives no time for still takes a cycle or so


def defaults(plan: P.Plan) -> tuple[list[TaskShape], dict]:
    shapes = task_shapes(plan)
    params: dict[str, Param] = {}
    for key, (dist, src) in ASSUMED_TIMES.items():
        params[key] = Param(key, dist, src)
    for s in shapes:
        L = f"L{s.line}"
        for stage in ("grasp", "orient", "retract"):
            sec = max(s.stage_s[stage], MIN_STAGE_S)
            src = f"plan: {s.stage_why[stage] or 'no motion'} (straight lines, no acceleration)"
            if stage == "grasp":
                # §6: "Tracking and grasping and mating are considered herein as being stochastically timed"
                params[f"{L}.grasp"] = Param(f"{L}.grasp", Exponential(sec), src + "; exponential (§6)")
            else:
                params[f"{L}.{stage}"] = Param(f"{L}.{stage}", Deterministic(sec), src)
        if s.mating or s.stage_s["mate"] > 0:
            sec = max(s.stage_s["mate"], MIN_STAGE_S)
            params[f"{L}.mate"] = Param(f"{L}.mate", Fitted(sec, ASSUMED_MATE_CV),
                                        f"plan: {s.stage_why['mate']}; CV {ASSUMED_MATE_CV} assumed")
        if s.mating:
            params[f"{L}.tout"] = Param(f"{L}.tout", Deterministic(s.timeout_s),
                                        f"plan: TOUT {s.timeout_s:g} s (TIMEOUT or [defaults] timeout)")
            params[f"{L}.p_timeout"] = Param(f"{L}.p_timeout", ASSUMED_P_TIMEOUT, f"{ASSUMED}: MATFAIL by TOUT")
            params[f"{L}.p_otherfail"] = Param(f"{L}.p_otherfail", ASSUMED_P_OTHERFAIL,
                                               f"{ASSUMED}: MATFAIL before TOUT (jam, lost hole, ...)")
            params[f"{L}.fail_time"] = Param(f"{L}.fail_time", Exponential(max(s.stage_s["mate"], MIN_STAGE_S) / 2),
                                             f"{ASSUMED}: a failed attempt stops after half the nominal mating time")
        if s.presented:
            params[f"{L}.p_objfail"] = Param(f"{L}.p_objfail", ASSUMED_P_OBJFAIL,
                                             f"{ASSUMED}: the robot fails to grasp the part at the end of the belt")
    return shapes, params


AT_ONCE_S = 0.01                # a stage measured as taking no time still needs a finite rate in the CTMC


def from_cell(params: dict, cell) -> tuple[dict, list[str]]:
    """The values the cell model gives: the changeover between products ([defaults] unload_time +
    setup_time, themselves assumed there) and the belt of its [conveyor] (speed, length, presence
    sensor, vision latency, feed interval). Returns the parameters and notes."""
    out, notes = dict(params), []
    d = cell.defaults
    change = d.unload_time_s + d.setup_time_s
    if change > 0:
        out["unload"] = with_value(params["unload"], Deterministic(change),
                                   f"cell model {cell.path}: [defaults] unload_time {d.unload_time_s:g} s + setup_time "
                                   f"{d.setup_time_s:g} s (assumed there)", 0)
    c = getattr(cell, "conveyor", None)
    if c is None or not c.given:
        notes.append("the cell model has no [conveyor]: the belt's times are assumed")
        return out, notes
    src = f"cell model {cell.path}: [conveyor]"
    if c.mode == "track":
        convey = (c.length_mm - c.sense_at_mm) / c.speed_mm_s
        how = f"{c.length_mm - c.sense_at_mm:g} mm from the feeder to the presence sensor at {c.speed_mm_s:g} mm/s"
        off = c.run_out_mm / c.speed_mm_s
        off_how = f"from the pick point off the end: {c.run_out_mm:g} mm at {c.speed_mm_s:g} mm/s"
    else:
        convey = c.length_mm / c.speed_mm_s
        how = f"{c.length_mm:g} mm to the end stop at {c.speed_mm_s:g} mm/s"
        off, off_how = 0.2, "stop_at_end: the simulator takes a part put down at the end stop away in 0.2 s"
    out["feed"] = with_value(params["feed"], Exponential(max(c.feed_interval_s, AT_ONCE_S)),
                             f"{src} feed_interval {c.feed_interval_s:g} s (exponential, as the simulator feeds)", 0)
    out["convey"] = with_value(params["convey"], Deterministic(max(convey, AT_ONCE_S)), f"{src} {how}", 0)
    out["locate"] = with_value(params["locate"], Deterministic(max(c.locate_time_s, AT_ONCE_S)),
                               f"{src} locate_time {c.locate_time_s:g} s", 0)
    out["carry_off"] = with_value(params["carry_off"], Deterministic(max(off, AT_ONCE_S)), f"{src} {off_how}", 0)
    notes.append(f"belt from the cell model: mode {c.mode}, {c.speed_mm_s:g} mm/s, capacity {c.capacity}")
    return out, notes


def with_value(p: Param, value, source: str, n: int) -> Param:
    return replace(p, value=value, source=source, n=n)


def fit_times(samples, what: str) -> tuple[Fitted, str]:
    """Mean and CV of measured times; the CV from one sample cannot be known."""
    x = np.asarray([s for s in samples if s is not None and math.isfinite(s) and s > 0], dtype=float)
    if len(x) == 0:
        raise ValueError(f"no positive times for {what}")
    mean = float(x.mean())
    if len(x) == 1:
        return Fitted(mean, ASSUMED_MATE_CV), f"1 sample, CV {ASSUMED_MATE_CV} assumed"
    cv = float(x.std(ddof=1) / mean)
    return Fitted(mean, cv, tuple(float(v) for v in x)), f"{len(x)} samples, CV {cv:.3g}"
