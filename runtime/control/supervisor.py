"""The bookkeeping every strategy shares: one sensor read per cycle, the safety
limits, the timeout, peaks, correction counts, phase spans and the trace hook.

A strategy's decision code calls ``read()`` and ``move()``; any limit breach
raises ``Abort``, which ``run()`` turns into a failed MatingResult, so no
strategy can forget a check or hang past its timeout.
"""
from __future__ import annotations

import math
from typing import Callable, Optional, cast

import numpy as np

from .io import MatingIO, TwistingIO
from .params import check_params
from .result import Corrections, CycleSample, MatingResult, PhaseHook, PhaseSpan


class Abort(Exception):
    """Stop the attempt now with this failure kind."""

    def __init__(self, failure: str, detail: str = ""):
        super().__init__(f"{failure}: {detail}" if detail else failure)
        self.failure = failure
        self.detail = detail


class Supervisor:
    def __init__(self, io: MatingIO, params, hook: Optional[PhaseHook] = None,
                 phase: str = "approach"):
        self.io = io
        self.p = params
        self.hook = hook
        self.dt = float(io.cycle_s)
        self.t0 = io.time_s()
        self.phase = phase
        self._counts = {"lateral": 0, "angular": 0, "wedge_recovery": 0, "search": 0, "yaw": 0}
        self.peak_f = self.peak_m = self.peak_fz = 0.0
        self._spans: list[PhaseSpan] = []
        self._span_t = 0.0
        self._span_d = io.depth_mm()
        self._reading: Optional[np.ndarray] = None  # this cycle's, until move()

    # -- what the strategy sees -------------------------------------------
    def elapsed(self) -> float:
        return self.io.time_s() - self.t0

    def depth(self) -> float:
        return self.io.depth_mm()

    def read(self) -> np.ndarray:
        """This cycle's wrench; checks the force/torque limits and the timeout."""
        if self._reading is not None:
            return self._reading
        try:
            w = np.asarray(self.io.wrench(), dtype=float)
        except Exception as exc:
            # The executor stops motion; it still gets what happened so far.
            # an attribute on whatever the IO raised (the executor and bench read it with getattr)
            setattr(exc, "mating_result", self.result("stale_sensor", f"sensor: {exc}"))
            raise
        self._reading = w
        f = float(np.linalg.norm(w[:3]))
        m = float(np.linalg.norm(w[3:]))
        self.peak_f = max(self.peak_f, f)
        self.peak_m = max(self.peak_m, m)
        self.peak_fz = max(self.peak_fz, abs(float(w[2])))
        if self.hook is not None:
            self.hook(CycleSample(self.elapsed(), tuple(float(v) for v in w),
                                  self.depth(), self.phase))
        # written `not (x <= limit)` so that a NaN reading or limit stops, never passes
        if not (f <= self.p.force_limit_n):
            raise Abort("force_limit", f"|F| = {f:.1f} N > {self.p.force_limit_n:g} N")
        if not (m <= self.p.torque_limit_nm):
            raise Abort("torque_limit",
                        f"|M| = {m:.3f} N·m > {self.p.torque_limit_nm:g} N·m")
        stop = float(getattr(self.p, "moment_stop_nm", 0.0) or 0.0)
        if stop > 0.0 and not (m <= stop):
            # the instruction's TORQTHR: a stop above the §5.3.3 correction triggers
            raise Abort("torque_limit", f"|M| = {m:.3f} N·m > TORQTHR {stop:g} N·m")
        if self.elapsed() >= self.p.timeout_s:
            raise Abort("timeout", f"no success within {self.p.timeout_s:g} s "
                        f"(last phase {self.phase}, depth {self.depth():.2f} mm)")
        return w

    # -- what the strategy does -------------------------------------------
    def move(self, dx=0.0, dy=0.0, dz=0.0, drx=0.0, dry=0.0, drz=0.0) -> None:
        if drz:                 # a turn about the hole's axis: only a pin pattern's IO makes one (yaw.py)
            io = cast(TwistingIO, self.io)
            io.move(float(dx), float(dy), float(dz), float(drx), float(dry), drz_deg=float(drz))
        else:
            self.io.move(float(dx), float(dy), float(dz), float(drx), float(dry))
        self._reading = None

    def ramp(self, dx=0.0, dy=0.0, dz=0.0, drx=0.0, dry=0.0, drz=0.0, *,
             speed_mm_s: float, rot_speed_deg_s: float,
             until: Optional[Callable[[np.ndarray], bool]] = None) -> np.ndarray:
        """One relative motion spread over as many cycles as the speeds need,
        reading (and so checking limits) every cycle; stops early when
        ``until(wrench)`` holds.  Returns the last reading."""
        # the speed across the axis is the vector's, so a diagonal step is not √2 too fast
        lin = max(math.hypot(dx, dy), abs(dz)) / (speed_mm_s * self.dt)
        rot = max(abs(drx), abs(dry), abs(drz)) / (rot_speed_deg_s * self.dt)
        n = max(1, math.ceil(max(lin, rot) - 1e-9))
        w = self.read()
        for _ in range(n):
            if until is not None and until(w):
                break
            self.move(dx / n, dy / n, dz / n, drx / n, dry / n, drz / n)
            w = self.read()
        return w

    def set_phase(self, name: str) -> None:
        if name == self.phase:
            return
        self._close_span()
        self.phase = name

    def count(self, kind: str) -> None:
        self._counts[kind] += 1

    # -- the outcome ---------------------------------------------------------
    def _close_span(self) -> None:
        t, d = self.elapsed(), self.depth()
        if t > self._span_t or not self._spans:
            self._spans.append(PhaseSpan(self.phase, self._span_t, t, self._span_d, d))
        self._span_t, self._span_d = t, d

    def result(self, failure: Optional[str] = None, detail: str = "") -> MatingResult:
        if failure is None:
            self.set_phase("done")
        self._close_span()
        return MatingResult(
            ok=failure is None, failure=failure, depth_mm=self.depth(),
            time_s=self.elapsed(), corrections=Corrections(**self._counts),
            peak_force_n=self.peak_f, peak_torque_nm=self.peak_m,
            peak_fz_n=self.peak_fz, phases=tuple(self._spans), detail=detail)

    def run(self, body: Callable[[], str]) -> MatingResult:
        """Run a strategy body that returns a success detail or raises Abort."""
        try:
            detail = body()
        except Abort as stop:
            return self.result(stop.failure, stop.detail)
        if self.hook is not None:
            w = self._reading if self._reading is not None else np.zeros(6)
            self.hook(CycleSample(self.elapsed(), tuple(float(v) for v in w),
                                  self.depth(), "done"))
        return self.result(None, detail)


class SupervisedStrategy:
    """What every strategy's run() is: the plan's parameters checked, a Supervisor for this
    attempt, and the strategy's own body (`_insert`), whose Abort ends it with a failure kind.
    A subclass keeps its own constructor (what the registry and [strategies.NAME] tables call
    with its PARAMS)."""
    name = ""

    def run(self, io: MatingIO, params, hook: Optional[PhaseHook] = None) -> MatingResult:
        check_params(params)
        sup = Supervisor(io, params, hook)
        return sup.run(lambda: self._insert(sup, params))

    def _insert(self, sup: "Supervisor", p) -> str:
        """Insert; return the success detail or raise Abort."""
        raise NotImplementedError
