"""What the executor needs from a cell: an arm, a force sensor and an object
presenter behind one small interface, implemented by the MuJoCo simulation
(runtime/sim/backend.py) and by the serial SIR-1 + FS6-120A (runtime/devices).

Units: mm, degrees, N, N·m, seconds. A pose is a 4×4 matrix in mm in {B}: the
flange's full pose (the SIR-1's hand frame {W}), or a part's. The cell asks
its robot for the joints of a flange pose; one it cannot take stops the
motion (SafetyStop joint_limit).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from runtime.cellmodel import CellModel
    from runtime.control.io import MatingIO
    from runtime.plan import Primitive


class CellError(RuntimeError):
    """The cell cannot do what was asked (a device fault, an unreachable target)."""


class SafetyStop(CellError):
    """Motion was stopped by a safety check in this control cycle."""

    def __init__(self, kind: str, detail: str):
        super().__init__(f"{kind}: {detail}")
        # force_limit | torque_limit | collision | joint_limit | stale_sensor | timeout | device
        # | recovery (backing off made the load grow) | injected (runtime.scheduler.inject's fault)
        self.kind = kind
        self.detail = detail


def finite_positive(what: str, value: Any) -> float:   # anything: a non-number is a CellError
    """A safety quantity as a float, or CellError: a NaN or an infinity would switch its check off
    (every comparison with NaN is false), so nothing runs with one."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise CellError(f"{what} is {value!r}, not a number: refusing to run") from None
    if not (math.isfinite(v) and v > 0.0):
        raise CellError(f"{what} is {v!r}, not a finite positive number: refusing to run")
    return v


@dataclass(frozen=True)
class Limits:
    """The cell's two safety limits on the sensor's reading, checked in every control cycle of
    every motion: |F| against force_n, |M| (about the sensor's origin) against torque_nm. Each
    is the cell model's limit or the sensor's range, whichever is lower.

    The comparisons are written `not (x <= limit)`, so a NaN reading stops motion too."""
    force_n: float
    torque_nm: float

    @classmethod
    def of(cls, model: CellModel, force_range_n: float, torque_range_nm: float) -> "Limits":
        d = model.defaults
        return cls(min(finite_positive("the cell model's force_limit", d.force_limit_n),
                       finite_positive("the sensor's force range", force_range_n)),
                   min(finite_positive("the cell model's torque_limit", d.torque_limit_nm),
                       finite_positive("the sensor's torque range", torque_range_nm)))

    def check(self, wrench: ArrayLike, during: str, force_n: float | None = None, force_kind: str = "force_limit") -> None:
        """SafetyStop when the reading is beyond a limit (or not a number). `force_n`: a lower
        force bound of this motion (free motion: the collision threshold)."""
        w = np.asarray(wrench, dtype=float)
        f = float(np.linalg.norm(w[:3]))
        m = float(np.linalg.norm(w[3:]))
        bound = self.force_n if force_n is None else force_n
        if not (f <= bound and f <= self.force_n):
            raise SafetyStop(force_kind, f"|F| = {f:.1f} N {during} (limit {min(bound, self.force_n):g} N)")
        if not (m <= self.torque_nm):
            raise SafetyStop("torque_limit", f"|M| = {m:.3f} N·m at the sensor {during} (limit {self.torque_nm:g} N·m)")


class CellBackend(Protocol):
    name: str                  # "sim" | "serial"
    cycle_s: float             # the control period (the sensor's data rate)
    force_range_n: float
    torque_range_nm: float

    def time_s(self) -> float: ...

    def unsupported(self, prim: Primitive) -> str | None:
        """Why this primitive cannot be executed on this cell yet, or None (Backend does it)."""

    def request(self, obj: str) -> np.ndarray:
        """REQ(OBJNAME) -> GNT(POSOBJ): the presented part's pose in {B}, as located. On a moving
        belt, the pose predicted for when the part reaches the pick point (runtime/conveyor.py); a
        cell with a belt may also have grant_info(obj), the GNT's velocity and timestamp, which the
        executor writes into the trace."""

    def flange(self) -> np.ndarray:
        """The flange pose the arm is commanded to now (4×4, mm, in {B})."""

    def move_flange(self, pose: np.ndarray, speed_mm_s: float, force_limit_n: float) -> None:
        """Free point-to-point motion of the flange to `pose`; returns when the arm has arrived.
        The sensor is read every control cycle and a force beyond force_limit_n stops it
        (SafetyStop)."""

    def servo_flange(self, pose: np.ndarray) -> None:
        """Set the flange target and run one control cycle (guarded motion). Raises SafetyStop."""

    def wrench(self) -> np.ndarray:
        """The sensor's reading (Fx Fy Fz Mx My Mz) after the bias reset. Raises SafetyStop when stale."""

    def reset_bias(self) -> None: ...

    def grasp(self, obj: str) -> bool:
        """Close the gripper; False when the part is not between the fingers (OBJFAIL)."""

    def release(self) -> None: ...

    def dwell(self, seconds: float) -> None: ...

    def carry_away(self, obj: str) -> None:
        """A removed part, put down on the conveyor, is carried off (the real conveyor does it)."""

    def mating_io(self, peg_side: str, hole_side: str) -> MatingIO:
        """The runtime.control.io.MatingIO for force-controlled insertion at this hole."""

    def snapshot(self) -> dict:
        """joints_deg, steps (the SIR-1's, else None), flange (x, y, z, roll, pitch, yaw) — for the trace."""

    def close(self) -> None: ...


class Backend:
    """What every CellBackend shares: it declares what it cannot execute in one place, and the
    executor asks `unsupported()` of every primitive of a plan before anything moves.

    * NOT_EXECUTABLE: primitive class -> why no primitive of that class runs here;
    * refusal(prim): why this one primitive cannot run here (the simulator has no contact model
      for its part), or None; a backend whose refusals depend on the primitive overrides it.
    """
    NOT_EXECUTABLE: ClassVar[dict[type, str]] = {}

    def refusal(self, prim: Primitive) -> str | None:
        return None

    def unsupported(self, prim: Primitive) -> str | None:
        why = self.NOT_EXECUTABLE.get(type(prim))
        if why:
            return f"{prim.KIND} is not executable on this backend yet: {why}"
        return self.refusal(prim)
