"""What the fastening verbs share: the task's coupling to its contact model, the per-cycle record,
relieving the push, and MATFAIL."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from runtime.executor import MATFAIL, _TaskFailed
from runtime.host_filter import reading_lag_s

if TYPE_CHECKING:
    from runtime.sim.fastening_io import FasteningIO

UNLOAD_N = 0.5          # the push is relieved when the axial force is below this
UNLOAD_MAX_MM = 3.0     # ... or after backing off this far (the part is held by its model)


@dataclass
class Session:
    """One task's fastening: its model's IO and what the verb keeps between primitives (strokes)."""
    line: int
    kind: str
    io: FasteningIO
    done: bool = False
    notes: dict = field(default_factory=dict)


def start(ex, kind: str, host_side: str | None) -> Session:
    """Couple the held part to its contact model (before the guarded contact)."""
    if ex._held is None:
        raise _TaskFailed(MATFAIL, "invalid", f"{kind.upper()}: no part in the gripper to drive")
    io = ex.cell.fastening_io(kind, ex._held[0], host_side)
    io.couple()
    s = ex._fastening = Session(ex._line, kind, io)
    ex._event("couple", model=kind, part=io.part, side=io.host_side, state=io.state())
    return s


def session(ex, kind: str) -> Session:
    s = getattr(ex, "_fastening", None)
    if s is None or s.line != ex._line or s.kind != kind:
        s = start(ex, kind, None)               # no guarded contact before (FREE_MOVE): couple here
    return s


def cycle(ex, s: Session, phase: str, **extra) -> np.ndarray:
    """The cycle's reading in {H} (about the side's axis), recorded with the signature's values."""
    io = s.io
    w = io.wrench()
    ex._peak(float(np.linalg.norm(w[:3])), abs(float(w[5])))
    ex._cycle(phase, w, depth=round(io.depth_mm(), 4), axial_n=round(-float(w[2]), 3),
              axis_torque_nm=round(-float(w[5]), 4), sensor_m_nm=round(io.sensor_moment_nm(), 4),
              turn_deg=round(io.turn_deg(), 3), model=io.state(), **extra)
    return w


@dataclass
class Start:
    """What a verb's guarded motion opens with: its session, the IO re-targeted where the arm is,
    the deadline of its TOUT and the step of one cycle at the primitive's speed."""
    s: Session
    io: FasteningIO
    spec: Any                   # the model's spec: PressFitSpec | SnapSpec | BayonetSpec | ThreadSpec
    t_end: float
    step_mm: float


def begin(ex, kind: str, prim) -> Start:
    s = session(ex, kind)
    s.io.retarget()
    speed = getattr(prim, "speed_mm_s", 0.0) or 0.0
    return Start(s, s.io, s.io.spec, deadline(ex, prim.timeout_s), max(speed * ex.cell.cycle_s, 1e-4))


def gain_scale(ex) -> float:
    """What an admittance gain per cycle is scaled by at this loop. The verbs' gains g (mm/N a cycle)
    were tuned where the host's reading is at most one cycle old (the FS6-120A at 240 Hz, the SIR-1's
    paced 18.6 Hz); a reading that lags by L acts as L/dt cycles of delay, and an integrating loop with
    g·k·L/dt past ~π/2 rings (on the UR5e, 0.5 per 2 ms cycle on its 26 ms lag lifted the bolt 1 mm off
    the mouth and slammed it back, 125 N past the sensor's 50 N range). Cut by dt/L, g·k·L/dt stays
    what it was tuned at."""
    return min(1.0, ex.cell.cycle_s / reading_lag_s(ex.model.sensor))


def deadline(ex, timeout_s: float) -> float:
    return ex.cell.time_s() + timeout_s


def check_deadline(ex, t_end: float, timeout_s: float, what: str) -> None:
    if ex.cell.time_s() > t_end:
        raise _TaskFailed(MATFAIL, "timeout", f"TOUT: {what} did not finish in {timeout_s:g} s")


def unload(ex, s: Session, phase: str = "unload", speed_mm_s: float = 2.0) -> None:
    """Back off along the axis until the part is no longer pushed (the model holds it)."""
    io = s.io
    io.retarget()
    step = speed_mm_s * ex.cell.cycle_s
    moved = 0.0
    while moved < UNLOAD_MAX_MM:
        w = io.wrench()
        if -float(w[2]) < UNLOAD_N:
            return
        io.move(dz_mm=step)
        moved += step
        cycle(ex, s, phase)


def fail(ex, s: Session, kind: str, detail: str, relieve: bool = True):
    """MATFAIL with its kind, the push relieved first (nothing is left forced)."""
    if relieve:
        try:
            unload(ex, s, "relieve")
        except Exception:        # noqa: BLE001 -- a safety stop on the way; the failure is reported
            pass
    ex._event("fastening_failed", model=s.kind, failure=kind, state=s.io.state())
    raise _TaskFailed(MATFAIL, kind, detail)


def step_toward(step: float, value: float, stop: float) -> float:
    """The guarded move's step, shrunk as the force nears its stop (down to a tenth)."""
    return step * max(0.1, 1.0 - max(0.0, value) / stop) if stop > 0 else step


def fmt(x: float) -> str:
    return f"{x:.2f}" if math.isfinite(x) else "inf"
