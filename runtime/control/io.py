"""What a mating strategy may see and do: one small interface, the same on the
MuJoCo cell and over the serial SIR-1 + FS6-120A.

Conventions (every implementation must keep them):

* Frame {H}: origin on the hole axis at the hole entrance, z out of the hole.
  Insertion goes along -z; ``depth_mm()`` is positive into the hole.
* ``wrench()`` is what the FS6-120A under the fixture reports after the bias
  reset (RB) and the frame change to the peg tip (thesis §5.3.1): the force and
  moment the *peg exerts on the hole part*, expressed in {H}, moments about the
  peg tip.  Pressing the peg down therefore reads Fz < 0 - the same sign the
  Appendix G listing tests (``Fz() >= -thr``).  The force *on the peg* is the
  negative of the reading, so "comply" always means "move along -wrench".
* ``move()`` rotations are about the {H} x and y axes through the peg tip, in
  degrees; a positive ``dry_deg`` turns the peg axis from +z towards +x, a
  positive ``drx_deg`` turns it from +z towards -y (right-hand rule).
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

# FS6-120A figures (thesis Appendix B/F): what a reading can resolve and hold.
FORCE_RESOLUTION_N = 0.1
TORQUE_RESOLUTION_NM = 0.002
FORCE_RANGE_N = 200.0
TORQUE_RANGE_NM = 4.0


class StaleSensorError(RuntimeError):
    """The sensor had no fresh, valid reading for this cycle."""


@runtime_checkable
class MatingIO(Protocol):
    """The cell as a mating strategy drives it, one control cycle per move."""

    cycle_s: float  # control period, e.g. 1/240 s

    def wrench(self) -> np.ndarray:
        """(Fx, Fy, Fz, Mx, My, Mz) in N and N·m, see the module notes.

        May raise (e.g. StaleSensorError); strategies let it propagate."""
        ...

    def move(self, dx_mm: float, dy_mm: float, dz_mm: float,
             drx_deg: float = 0.0, dry_deg: float = 0.0) -> None:
        """Shift the peg-tip servo target by this much and run one cycle.

        On the SIR-1 this becomes whole motor steps, so sub-step amounts are
        not honoured exactly."""
        ...

    def depth_mm(self) -> float:
        """Tip depth below the hole entrance as the robot's kinematics know it."""
        ...

    def time_s(self) -> float:
        """Cell time in seconds (simulated time on the sim)."""
        ...


class TwistingIO(MatingIO, Protocol):
    """A MatingIO that also turns the part about {H} z (a pin pattern's, for yaw.py)."""

    def move(self, dx_mm: float, dy_mm: float, dz_mm: float,
             drx_deg: float = 0.0, dry_deg: float = 0.0, drz_deg: float = 0.0) -> None:
        ...


def sensor_reading(force_n: ArrayLike, torque_nm: ArrayLike) -> np.ndarray:
    """Quantise and saturate a true wrench the way the FS6-120A reports it.

    For fakes and simulators that compute an exact contact wrench."""
    f = np.clip(np.asarray(force_n, dtype=float), -FORCE_RANGE_N, FORCE_RANGE_N)
    m = np.clip(np.asarray(torque_nm, dtype=float), -TORQUE_RANGE_NM, TORQUE_RANGE_NM)
    f = np.round(f / FORCE_RESOLUTION_N) * FORCE_RESOLUTION_N
    m = np.round(m / TORQUE_RESOLUTION_NM) * TORQUE_RESOLUTION_NM
    return np.concatenate([f, m]) + 0.0  # + 0.0 turns -0.0 into 0.0
