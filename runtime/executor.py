"""The executor: runs a Plan on a CellBackend (simulated or serial), the same code for both.

Poses go to the cell as the plan has them, the flange's full pose in {B}
(4×4, mm); the cell asks its robot for the joints.

It owns ROBSTATE (§6: ASMFREE, ASMBUSY, OBJFAIL, MATFAIL), the TOUT timeout of
every mating, the safety checks of every control cycle, and the trace.

* Before anything moves, every primitive is asked of the cell (`preflight`; each
  backend declares what it cannot execute, runtime.cell.Backend): a plan with a step
  this cell cannot execute does not start (PlanRefused), a step run alone fails
  `unsupported` before it moves. Primitives go to their handler through a table
  (_HANDLERS), by class.
* A failed task stops the program: the steps after it depend on it.
* Each control cycle of every motion reads the sensor once; |F| beyond the
  cell's force_limit, |M| beyond its torque_limit (each capped by the sensor's
  range), a reading that is not a number, a stale reading, or a joint target
  beyond its limit stops motion in that cycle. A limit that is not a finite
  positive number (NaN would switch its comparison off) refuses to run.
* After a failed task, `recover()` puts the cell in a safe, known state: the
  force relieved, the part returned to where it was presented (or let go where
  it is), the arm backed off (runtime/recovery.py describes the result).
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from numpy.typing import ArrayLike

from runtime import geometry, plan as P
from runtime.robots.pose import rotvec_from_matrix, rotvec_to_matrix
from runtime.cell import CellBackend, CellError, Limits, SafetyStop
from runtime.interrupts import Terminated
from runtime.recovery import RecoveryReport, Waypoint
from runtime.trace import Trace

if TYPE_CHECKING:
    from runtime.cellmodel import CellModel
    from runtime.control.result import CycleSample

ASMFREE, ASMBUSY, OBJFAIL, MATFAIL = "ASMFREE", "ASMBUSY", "OBJFAIL", "MATFAIL"
DEFAULT_STRATEGY = "admittance"


@dataclass
class StepResult:
    line: int
    source: str
    robstate: str = ASMBUSY
    failure: str | None = None         # jam | wedge | timeout | lost_hole | force_limit | torque_limit | stale_sensor | no_contact | objfail | interrupted | terminated | ...
    detail: str = ""
    time_s: float = 0.0                # cell time the task took
    depth_mm: float | None = None      # insertion depth reached
    peak_force_n: float = 0.0
    peak_torque_nm: float = 0.0
    corrections: dict = field(default_factory=dict)
    strategy: str = ""
    wall_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.robstate == ASMFREE

    def to_dict(self) -> dict:
        return {"line": self.line, "source": self.source, "robstate": self.robstate, "ok": self.ok,
                "failure": self.failure, "detail": self.detail, "time_s": round(self.time_s, 4),
                "depth_mm": None if self.depth_mm is None else round(self.depth_mm, 3),
                "peak_force_n": round(self.peak_force_n, 3), "peak_torque_nm": round(self.peak_torque_nm, 4),
                "corrections": self.corrections, "strategy": self.strategy, "wall_s": round(self.wall_s, 3)}


@dataclass
class RunResult:
    steps: list[StepResult]
    not_run: list[tuple[int, str]]     # steps after a failure
    time_s: float
    wall_s: float

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.steps) and not self.not_run


_MOTIONS = (P.MoveFree, P.MoveGuarded, P.Press, P.Pull, P.Insert, P.Twist, P.Screw)


def not_finite(prim: P.Primitive) -> str | None:
    """Why a primitive cannot run: a number of it (a speed, force, limit, time, pose) that is not
    finite. Every comparison with NaN is false, so one would switch a safety check off."""
    for f in dataclasses.fields(prim):
        v = getattr(prim, f.name)
        values = v if isinstance(v, tuple) else (v,)
        if any(isinstance(x, float) and not math.isfinite(x) for x in values):
            return f"L{prim.line} {prim.KIND}: {f.name} = {v!r} is not a finite number"
    return None


class PlanRefused(CellError):
    """The plan has instructions this cell cannot execute: nothing was run. `blocked`: (line, why)."""

    def __init__(self, backend: str, blocked: list[tuple[int, str]]):
        self.backend, self.blocked = backend, list(blocked)
        super().__init__(f"{len(self.blocked)} instruction(s) cannot be executed on the {backend} backend: "
                         + "; ".join(f"line {line}: {why}" for line, why in self.blocked))


class _TaskFailed(Exception):
    def __init__(self, robstate: str, failure: str, detail: str):
        super().__init__(detail)
        self.robstate, self.failure, self.detail = robstate, failure, detail


def between(start: np.ndarray, goal: np.ndarray, s: float) -> np.ndarray:
    """The pose a fraction s of the way from start to goal: the position on the straight line,
    the rotation about the one axis that turns start into goal (the short way round)."""
    t = np.array(start, dtype=float)
    t[:3, 3] = start[:3, 3] + (goal[:3, 3] - start[:3, 3]) * s
    turn = rotvec_from_matrix(start[:3, :3].T @ goal[:3, :3])
    t[:3, :3] = start[:3, :3] @ rotvec_to_matrix(turn * s)
    return t


class Executor:
    def __init__(self, model: CellModel, cell: CellBackend, trace: Trace | None = None, strategy: str | None = None,
                 on_cycle: Callable[[dict], None] | None = None):
        """model: the runtime.cellmodel.CellModel the plan was made for; cell: the backend."""
        self.model = model
        self.cell = cell
        self.trace = trace or Trace(None)
        # --strategy, else the cell's [defaults] strategy, else the registry's default
        self._asked = strategy.lower() if strategy not in (None, "", "auto") else None
        self.default_strategy = self._asked or (model.defaults.strategy or DEFAULT_STRATEGY).lower()
        self.grants: dict[str, np.ndarray] = {}
        self.on_cycle = on_cycle
        self.limits = Limits.of(model, cell.force_range_n, cell.torque_range_nm)   # CellError on NaN/inf
        self._line = 0
        self._prim = ""
        self._route: list[Waypoint] = []     # where each motion of the current task started
        self._held: tuple[str, int, bool] | None = None   # (part, its grasp's index in the route, presented)
        self._closed_empty = False           # the gripper closed on nothing (OBJFAIL)
        self._requested: set[str] = set()

    # ------------------------------------------------------------ checks
    def preflight(self, plan: P.Plan) -> list[tuple[int, str]]:
        """(line, reason) for each instruction this cell cannot execute; nothing has moved."""
        out = []
        for step in plan.steps:
            for prim in step.primitives:
                why = not_finite(prim) or self.cell.unsupported(prim)
                if why:
                    out.append((step.line, why))
                    break
        return out

    def refuse_unexecutable(self, plan: P.Plan) -> None:
        """PlanRefused, before anything moves, when the backend cannot execute a step of the plan.
        (A number that is not finite fails its own task `invalid`: preflight() lists both.)"""
        blocked = [(step.line, why) for step in plan.steps
                   if (why := next((w for w in map(self.cell.unsupported, step.primitives) if w), None))]
        if blocked:
            raise PlanRefused(self.cell.name, blocked)

    # ------------------------------------------------------------ running
    def run(self, plan: P.Plan, on_result: Callable[[StepResult], None] | None = None) -> RunResult:
        """Every step in order, a failed one ending the run; PlanRefused before anything moves
        when the cell cannot execute a step."""
        self.refuse_unexecutable(plan)
        t0, w0 = self.cell.time_s(), time.perf_counter()
        results, not_run = [], []
        failed = False
        for step in plan.steps:
            if failed:
                not_run.append((step.line, step.source))
                continue
            r = self.run_step(step)
            results.append(r)
            if on_result:
                on_result(r)
            failed = not r.ok
        return RunResult(results, not_run, self.cell.time_s() - t0, time.perf_counter() - w0)

    def run_step(self, step: P.Step) -> StepResult:
        r = StepResult(step.line, step.source)
        t0, w0 = self.cell.time_s(), time.perf_counter()
        self._line = step.line
        self._prim = ""              # task and result records belong to no one primitive
        self._event("task", robstate=ASMBUSY, source=step.source)
        self._peaks = [0.0, 0.0]
        self._route, self._held, self._closed_empty, self._requested = [], None, False, set()
        # a hold press not yet unloaded: (direction, distance, speed)
        self._pressed: tuple[tuple[float, float, float], float, float] | None = None
        try:
            why = next((w for w in map(not_finite, step.primitives) if w), None)
            if why:                      # before anything of the task moves
                raise _TaskFailed(MATFAIL, "invalid", why + ": refusing to run it")
            why = next((w for w in map(self.cell.unsupported, step.primitives) if w), None)
            if why:                      # a step run alone (the REPL, the scheduler) is refused too
                raise _TaskFailed(MATFAIL, "unsupported", why + ": refusing to run it")
            for i, prim in enumerate(step.primitives):
                self._prim = prim.KIND
                nxt = step.primitives[i + 1] if i + 1 < len(step.primitives) else None
                self.execute(prim, r, nxt)
            r.robstate = ASMFREE
        except _TaskFailed as f:
            r.robstate, r.failure, r.detail = f.robstate, f.failure, f.detail
        except SafetyStop as s:
            r.robstate, r.failure, r.detail = MATFAIL, s.kind, s.detail
            self._hold()
        except CellError as e:
            r.robstate, r.failure, r.detail = MATFAIL, "device", str(e)
            self._hold()
        except KeyboardInterrupt as stop:
            if isinstance(stop, Terminated):
                r.robstate, r.failure, r.detail = MATFAIL, "terminated", f"stopped by {stop.signal_name}"
            else:
                r.robstate, r.failure, r.detail = MATFAIL, "interrupted", "stopped by the operator"
            self._hold()
            self._finish(r, t0, w0)
            raise
        self._finish(r, t0, w0)
        return r

    def _finish(self, r: StepResult, t0: float, w0: float) -> None:
        self._prim = ""
        r.time_s = self.cell.time_s() - t0
        r.wall_s = time.perf_counter() - w0
        r.peak_force_n = max(r.peak_force_n, self._peaks[0])
        r.peak_torque_nm = max(r.peak_torque_nm, self._peaks[1])
        self._event("result", **{k: v for k, v in r.to_dict().items() if k not in ("line",)})

    def _hold(self) -> None:
        """Stop where we are: the current target, one cycle (best effort)."""
        try:
            self.cell.servo_flange(self.cell.flange())
        except Exception:   # the cell is already in trouble; the failure is reported
            pass

    # ------------------------------------------------------------ recovery
    def recover(self, failure: StepResult | None = None) -> RecoveryReport:
        """After a failed task, put the cell in a safe, known state, and say what was done.

        1. The force is relieved: every guarded, pressing or mating motion of the task that led
           to where the arm is now is retraced in straight servo cycles, the load watched (it may
           be beyond a limit at first; it must not grow).
        2. A held part goes back: one that was presented in this task is carried back along the
           task's own free motions to where it was grasped and let go there (the conveyor); one
           taken from the assembly is let go where it now is, back in its place. A part that
           cannot be carried back is let go where it is, and the report says so.
        3. The arm backs off to the pose above where it grasped (or tried to).
        Nothing is done after an interrupt (the operator stopped it) or for a task that ended
        ASMFREE. The task's route is used once: a second call does nothing."""
        rep = RecoveryReport(line=self._line if failure is None else failure.line)
        if failure is not None and (failure.ok or failure.failure in ("interrupted", "terminated")):
            rep.note(f"no recovery after {'success' if failure.ok else failure.failure}")
            return rep
        route, held, self._route, self._held = list(self._route), self._held, [], None
        self._prim = "RECOVER"
        self._event("recover", failure=None if failure is None else failure.failure, held=held and held[0])
        try:
            held = self._relieve(route, held, rep)
            if held is not None:
                self._put_back(held, route, rep)
            elif self._closed_empty or (route and route[-1].why == "grasp"):
                self.cell.release()
                rep.note("gripper opened")
                if route:
                    self._retreat_to(route[-1], rep, "backed off from the part")
            self._closed_empty = False
        except (SafetyStop, CellError) as exc:
            rep.fail(f"{exc}")
            self._hold()
        try:
            w = np.asarray(self.cell.wrench(), dtype=float)
            rep.force_n, rep.torque_nm = float(np.linalg.norm(w[:3])), float(np.linalg.norm(w[3:]))
        except CellError as exc:
            rep.fail(f"no reading after the recovery: {exc}")
        rep.flange = P.pose_of(self.cell.flange())
        self._event("recovered", **rep.to_dict())
        self._prim = ""
        return rep

    def _relieve(self, route: list[Waypoint], held: tuple | None, rep: RecoveryReport) -> tuple | None:
        """Retrace the task's contact motions; a part that will not come along is let go where it
        is stuck, and the arm backs off without it. Returns what is still held."""
        relieved = False
        while route and route[-1].guarded:
            wp = route.pop()
            goal = wp.flange            # set first: a pull-out that stops still backs off to it
            try:
                if isinstance(wp.prim, P.Insert) and held is not None:
                    self._pull_out(wp.prim)
                if isinstance(wp.prim, P.Screw):      # a stroke's roll is not retraced the short way round
                    goal = np.array(wp.flange, dtype=float)           # (it may cross the roll's range):
                    goal[:3, :3] = np.asarray(self.cell.flange())[:3, :3]   # backed off as the wrist is
                self._back_off(goal)
            except SafetyStop as exc:
                if held is None:
                    raise
                self.cell.release()
                rep.left[held[0]] = f"let go where it stuck at {P.format_pose(self.cell.flange())} ({exc.detail})"
                held = None
                self._back_off(goal)
            relieved = True
        if relieved:
            rep.note(f"force relieved: backed off to {P.format_pose(self.cell.flange())}")
        return held

    def _put_back(self, held: tuple[str, int, bool], route: list[Waypoint], rep: RecoveryReport) -> None:
        obj, at, presented = held
        if presented:
            try:
                for wp in reversed(route[at:]):          # the task's free motions since the grasp
                    self._free_move(wp.flange)
            except SafetyStop as exc:
                self.cell.release()
                rep.left[obj] = f"let go at {P.format_pose(self.cell.flange())}: it could not be carried back ({exc})"
                rep.ok = False
                return
            self.cell.release()
            rep.returned.append(obj)
            rep.note(f"{obj} put back where it was presented")
        else:
            self.cell.release()
            rep.released.append(obj)
            rep.note(f"{obj} let go in its place in the assembly")
            for wp in reversed(route[at:]):
                self._free_move(wp.flange)
        if at > 0:
            self._retreat_to(route[at - 1], rep, "backed off above the grasp")

    def _retreat_to(self, wp: Waypoint, rep: RecoveryReport, what: str) -> None:
        self._free_move(wp.flange)
        rep.note(f"{what}: {P.format_pose(wp.flange)}")

    def _free_move(self, pose: np.ndarray) -> None:
        self._event("move", why="recover", target=P.pose_of(pose))
        self.cell.move_flange(pose, self.model.defaults.speed_mm_s, self.limits.force_n)

    def _pull_out(self, prim: P.Insert) -> None:
        """Draw the peg straight out along the hole's axis, in its present tilt (turning it while
        it is in the bore would wedge it), until its end is clear of the entrance."""
        io = self.cell.mating_io(prim.peg_side, prim.hole_side)
        step = max(self.model.defaults.guarded_speed_mm_s * self.cell.cycle_s, 1e-3)
        depth = io.depth_mm()
        first = None
        for _ in range(max(1, math.ceil((depth + 1.0) / step)) + 10):
            if io.depth_mm() <= -1.0:
                return
            io.move(0.0, 0.0, step)
            w = np.asarray(io.wrench(), dtype=float)
            self._cycle("recover", w, depth=io.depth_mm())
            first = self._load_not_growing(w, first)

    def _load_not_growing(self, w: np.ndarray, first: tuple[float, float] | None) -> tuple[float, float]:
        """The load may be beyond a limit as a recovery starts (that may be why the task stopped);
        it must not grow. Returns the bound to hold the next cycles to."""
        f, m = float(np.linalg.norm(w[:3])), float(np.linalg.norm(w[3:]))
        if first is None:
            first = (max(f, self.limits.force_n), max(m, self.limits.torque_nm))
        if not (f <= first[0] * 1.05 + 1.0 and m <= first[1] * 1.05 + 0.05):
            raise SafetyStop("recovery", f"backing off made the load grow (|F| = {f:.1f} N, |M| = {m:.3f} N·m)")
        return first

    def _back_off(self, pose: np.ndarray) -> None:
        """Straight servo cycles to `pose` at the guarded speed (a degree of turn counts as a mm).
        The load may be beyond a limit at first (that may be why the task stopped); it is watched,
        and must not grow."""
        cell = self.cell
        start = np.asarray(cell.flange(), dtype=float)
        goal = np.asarray(pose, dtype=float)
        turn_deg = math.degrees(float(np.linalg.norm(rotvec_from_matrix(start[:3, :3].T @ goal[:3, :3]))))
        span = max(float(np.linalg.norm(goal[:3, 3] - start[:3, 3])), turn_deg)
        step = max(self.model.defaults.guarded_speed_mm_s * cell.cycle_s, 1e-3)
        n = max(1, math.ceil(span / step))
        first = None
        for i in range(1, n + 1):
            target = between(start, goal, i / n)
            try:
                cell.servo_flange(target)
            except SafetyStop as exc:
                if exc.kind not in ("force_limit", "torque_limit"):
                    raise
            w = np.asarray(cell.wrench(), dtype=float)
            self._cycle("recover", w)
            first = self._load_not_growing(w, first)

    # ------------------------------------------------------------ primitives
    def execute(self, prim: P.Primitive, r: StepResult, nxt: P.Primitive | None = None) -> None:
        """Execute one primitive of the current task (`nxt`: the one after it, or None), through
        the table of handlers by primitive class (_HANDLERS, below the class)."""
        kind = type(prim)
        if kind in _MOTIONS:
            self._route.append(Waypoint(self.cell.flange(), kind is not P.MoveFree,
                                        getattr(prim, "why", "") if kind is P.MoveFree else prim.KIND, prim))
        from runtime import verbs                     # the fastening verbs, each in its own module
        if verbs.run(self, prim, r, nxt):
            return
        handler = _HANDLERS.get(kind)
        if handler is None:
            raise _TaskFailed(MATFAIL, "unsupported", f"{prim.KIND} is not executable on the {self.cell.name} backend yet")
        handler(self, prim, r, nxt)

    def _request(self, prim: P.Request, r: StepResult, nxt: P.Primitive | None) -> None:
        self.grants[prim.obj] = np.asarray(self.cell.request(prim.obj), dtype=float)
        self._requested.add(prim.obj)
        # a moving belt's GNT also carries the part's velocity and the timestamp (runtime/conveyor.py)
        info = getattr(self.cell, "grant_info", None)
        self._event("grant", obj=prim.obj, pose=P.pose_of(self.grants[prim.obj]), **(info(prim.obj) if info else {}))

    def _move_free(self, prim: P.MoveFree, r: StepResult, nxt: P.Primitive | None) -> None:
        target = self._granted(prim)
        self._event("move", why=prim.why, target=P.pose_of(target))
        # free motion expects no contact: anything above the contact force is a collision
        self.cell.move_flange(target, prim.speed_mm_s, self._free_limit())

    def _grasp(self, prim: P.Grasp, r: StepResult, nxt: P.Primitive | None) -> None:
        if not self.cell.grasp(prim.obj):
            self._closed_empty = True
            raise _TaskFailed(OBJFAIL, "objfail", f"the gripper closed without {prim.obj} between its fingers")
        self._held = (prim.obj, len(self._route), prim.obj in self._requested)
        self._event("grasp", obj=prim.obj)
        self.cell.reset_bias()     # §5.3.1: RB before the peg touches, so readings are contact forces

    def _release(self, prim: P.Release, r: StepResult, nxt: P.Primitive | None) -> None:
        if self._pressed is not None:
            self._unload(*self._pressed)
        self.cell.release()
        self._held = None
        self._event("release", obj=prim.obj)

    def _move_guarded(self, prim: P.MoveGuarded, r: StepResult, nxt: P.Primitive | None) -> None:
        touched = self._guarded(prim.direction, prim.distance_mm, prim.speed_mm_s, stop_force=prim.stop_force_n,
                                timeout=None, phase="contact")
        if prim.contact and not touched and not isinstance(nxt, (P.Insert, P.Press)):
            raise _TaskFailed(MATFAIL, "no_contact", f"no contact within {prim.distance_mm:g} mm: the part is not where it should be")

    def _press(self, prim: P.Press, r: StepResult, nxt: P.Primitive | None) -> None:
        reached = self._guarded(prim.direction, prim.distance_mm, prim.speed_mm_s, stop_force=prim.force_n,
                                timeout=prim.timeout_s, phase=prim.why or "press")
        if prim.why in ("press_fit", "retain", "seat") and reached:
            raise _TaskFailed(MATFAIL, "jam", f"{prim.force_n:g} N reached before {prim.distance_mm:g} mm")
        if prim.why == "hold" and not reached:
            raise _TaskFailed(MATFAIL, "no_force", f"{prim.force_n:g} N not reached within {prim.distance_mm:g} mm")
        if prim.why == "hold":
            self._pressed = (prim.direction, prim.distance_mm, prim.speed_mm_s)

    def _pull(self, prim: P.Pull, r: StepResult, nxt: P.Primitive | None) -> None:
        if self._guarded(prim.direction, prim.distance_mm, prim.speed_mm_s, stop_force=prim.force_limit_n,
                         timeout=prim.timeout_s, phase="pull"):
            raise _TaskFailed(MATFAIL, "stuck", f"{prim.obj} holds with more than {prim.force_limit_n:g} N")

    def _dwell(self, prim: P.Dwell, r: StepResult, nxt: P.Primitive | None) -> None:
        self._event("dwell", seconds=prim.seconds, action=prim.action)
        self.cell.dwell(prim.seconds)

    def _flip(self, prim: P.Flip, r: StepResult, nxt: P.Primitive | None) -> None:
        from runtime.flip import flip_over          # the flip station's steps (runtime/flip.py)
        failed = flip_over(self, prim)
        if failed:
            raise _TaskFailed(MATFAIL, *failed)

    def _mated(self, prim: P.Mated, r: StepResult, nxt: P.Primitive | None) -> None:
        self._event("mated", obj=prim.obj, side=prim.side, relation=prim.relation, asm_side=prim.asm_side,
                    removed=prim.removed)
        if prim.removed:
            self.cell.carry_away(prim.obj)

    def _unload(self, direction: tuple[float, float, float], distance_mm: float, speed_mm_s: float) -> None:
        """Back a hold press off before the jaws open: the arm is bent by the press, and a hand let
        go springs on by its travel (the fingertips, 0.5 mm above the block around a sheet, struck
        it). Straight back along the press until the force is off (a fifth of the contact force)."""
        self._pressed = None
        cell = self.cell
        d = -np.asarray(direction, dtype=float)
        d = d / (np.linalg.norm(d) or 1.0)
        start = np.asarray(cell.flange(), dtype=float)
        target = start.copy()
        step = max(speed_mm_s * cell.cycle_s, 1e-4)
        s = 0.0
        while s < distance_mm:
            s = min(s + step, distance_mm)
            target[:3, 3] = start[:3, 3] + d * s
            cell.servo_flange(target)
            w = cell.wrench()
            self._cycle("unload", w)
            if float(np.linalg.norm(w[:3])) < self.model.defaults.contact_force_n / 5:
                return

    def _free_limit(self) -> float:
        return self.limits.force_n

    def _granted(self, prim: P.MoveFree) -> np.ndarray:
        """A move planned on a part's nominal pose, corrected by where GNT(POSOBJ) says it is."""
        t = P.pose_matrix(prim.pose)
        if prim.grant and prim.grant in self.grants:
            t = self.grants[prim.grant] @ geometry.inverse(self.model.object_in_base(prim.grant)) @ t
        return t

    def _guarded(self, direction: tuple[float, float, float], distance_mm: float, speed_mm_s: float,
                 stop_force: float, timeout: float | None, phase: str) -> bool:
        """Straight motion until |F| ≥ stop_force (True) or the distance is done (False)."""
        cell = self.cell
        d = np.asarray(direction, dtype=float)
        d = d / (np.linalg.norm(d) or 1.0)
        start = np.asarray(cell.flange(), dtype=float)
        target = start.copy()
        step = max(speed_mm_s * cell.cycle_s, 1e-4)
        n = max(1, math.ceil(distance_mm / step))
        # TOUT when the primitive has one; else ten times the nominal duration (a slowed approach is fine)
        t_end = cell.time_s() + (timeout if timeout else n * cell.cycle_s * 10 + 5.0)
        s, f = 0.0, 0.0
        while s < distance_mm - 1e-9:
            # Against a stiff contact a full step overshoots the force by far: once the force
            # builds up, the step shrinks with the force still to go (down to a tenth).
            s = min(s + step * max(0.1, 1.0 - f / stop_force), distance_mm)
            target[:3, 3] = start[:3, 3] + d * s
            cell.servo_flange(target)
            w = cell.wrench()
            f = float(np.linalg.norm(w[:3]))
            m = float(np.linalg.norm(w[3:]))
            self._peak(f, m)
            self._cycle(phase, w)
            self.limits.check(w, f"in {phase}")
            if f >= stop_force:
                return True
            if cell.time_s() > t_end:
                raise _TaskFailed(MATFAIL, "timeout", f"TOUT: {phase} did not finish in {timeout or 0:g} s")
        return False

    def _insert(self, prim: P.Insert, r: StepResult, nxt: P.Primitive | None = None) -> None:
        from runtime.control import DEFAULT_STRATEGY, get_strategy, resolve   # not needed to compile or check a program
        from runtime.control.strategy_params import THRESHOLDS, configured
        name = (prim.strategy if prim.strategy not in ("", "auto")
                else self._asked or resolve("auto", self.model.defaults.strategy, prim.pins))
        # the cell model's [strategies.NAME] table: the strategy's parameters, thresholds in place of the plan's
        table = dict(getattr(self.model, "strategies", {}).get(DEFAULT_STRATEGY if name == "auto" else name, {}))
        strategy = configured(DEFAULT_STRATEGY if name == "auto" else name, table) if table else get_strategy(name)
        r.strategy = name
        io = self.cell.mating_io(prim.peg_side, prim.hole_side)
        thresholds = {"fz_th1_n": prim.fz_th1_n, "fz_th2_n": prim.fz_th2_n, "fx_th_n": prim.fx_th_n,
                      "fy_th_n": prim.fy_th_n, "mx_th_nm": prim.mx_th_nm, "my_th_nm": prim.my_th_nm,
                      "max_rep": prim.max_rep, "timeout_s": prim.timeout_s}
        thresholds.update({k: v for k, v in table.items() if k in THRESHOLDS})
        self._event("insert", strategy=name, depth_mm=prim.depth_mm, thresholds=thresholds,
                    **({"strategy_params": table} if table else {}))

        def hook(sample: CycleSample) -> None:
            w = getattr(sample, "wrench", None)
            if w is not None:
                self._cycle(getattr(sample, "phase", "insert"), w, depth=getattr(sample, "depth_mm", None))
                if not np.all(np.isfinite(np.asarray(w, dtype=float))):    # the strategy's checks pass NaN
                    raise SafetyStop("force_limit", f"the sensor's reading {list(w)} is not a number")

        t0 = self.cell.time_s()
        try:
            res = strategy.run(io, prim, hook)
        except SafetyStop:
            raise                          # the cell's own stop, not the strategy's failure
        except Exception as exc:
            res = getattr(exc, "mating_result", None)
            if res is None:
                raise
        r.depth_mm = res.depth_mm
        r.peak_force_n = max(r.peak_force_n, res.peak_force_n)
        r.peak_torque_nm = max(r.peak_torque_nm, res.peak_torque_nm)
        corrections: Any = res.corrections      # a strategy's Corrections, or a mapping from a strategy of its own
        r.corrections = corrections.as_dict() if hasattr(corrections, "as_dict") else dict(corrections)
        if self.cell.time_s() - t0 > prim.timeout_s + 1e-9 and res.ok:
            raise _TaskFailed(MATFAIL, "timeout", f"TOUT: the insertion took longer than {prim.timeout_s:g} s")
        if not res.ok:
            raise _TaskFailed(MATFAIL, res.failure or "failed", f"insertion stopped at {res.depth_mm:.2f} mm: {res.failure}"
                              + (f" ({res.detail})" if getattr(res, "detail", "") else ""))

    # ------------------------------------------------------------ bookkeeping
    def _peak(self, f: float, m: float) -> None:
        self._peaks[0] = max(self._peaks[0], f)
        self._peaks[1] = max(self._peaks[1], m)

    def _cycle(self, phase: str, w: ArrayLike, depth: float | None = None, **extra: Any) -> None:
        snap = self.cell.snapshot()
        rec = dict(t=self.cell.time_s(), line=self._line, prim=self._prim, event="cycle", phase=phase,
                   wrench=list(np.asarray(w, dtype=float)), depth_mm=depth, **snap, **extra)
        self.trace.write(**rec)
        if self.on_cycle:
            self.on_cycle(rec)

    def _event(self, event: str, **kw: Any) -> None:
        self.trace.write(t=self.cell.time_s(), line=self._line, prim=self._prim, event=event, **kw)


# What the executor does with each primitive class. A primitive with none (Twist, Screw: only the
# fastening verbs' modules, runtime/verbs, execute them) fails its task "unsupported"; a backend
# that cannot execute a class says so in its own refusals (runtime.cell.Backend), before anything moves.
# Each handler takes its own primitive class; the table erases that to Any for the lookup.
_HANDLERS: dict[type, Callable[[Executor, Any, StepResult, P.Primitive | None], None]] = {
    P.Request: Executor._request,
    P.MoveFree: Executor._move_free,
    P.Grasp: Executor._grasp,
    P.Release: Executor._release,
    P.MoveGuarded: Executor._move_guarded,
    P.Press: Executor._press,
    P.Pull: Executor._pull,
    P.Dwell: Executor._dwell,
    P.Insert: Executor._insert,
    P.Flip: Executor._flip,
    P.Mated: Executor._mated,
}
