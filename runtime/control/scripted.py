"""ScriptedIO: a MatingIO whose wrench is whatever a script says, for pinning
down a strategy's decisions (and for executor tests that need a mating cell
without physics).

The script is a function of the IO itself - read ``io.pose`` (commanded tip
pose x, y, z mm, rx, ry deg in {H}), ``io.t`` or ``io.moves`` - returning
(Fx, Fy, Fz, Mx, My, Mz).  Every move is recorded.
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from .io import sensor_reading


class ScriptedIO:
    def __init__(self, script: Callable[["ScriptedIO"], object] = lambda io: np.zeros(6), *,
                 start_depth_mm: float = -1.0, cycle_s: float = 1 / 240,
                 raise_after: Optional[int] = None, quantise: bool = True):
        self.script = script
        self.cycle_s = cycle_s
        self.pose = np.array([0.0, 0.0, -start_depth_mm, 0.0, 0.0])
        self.t = 0.0
        self.moves: list[tuple] = []
        self.reads = 0
        self.raise_after = raise_after      # raise StaleSensorError on this read
        self.quantise = quantise

    def wrench(self) -> np.ndarray:
        from .io import StaleSensorError
        self.reads += 1
        if self.raise_after is not None and self.reads > self.raise_after:
            raise StaleSensorError("scripted stale reading")
        w = np.asarray(self.script(self), dtype=float)
        return sensor_reading(w[:3], w[3:]) if self.quantise else w

    def move(self, dx_mm, dy_mm, dz_mm, drx_deg=0.0, dry_deg=0.0) -> None:
        d = (float(dx_mm), float(dy_mm), float(dz_mm), float(drx_deg), float(dry_deg))
        self.moves.append(d)
        self.pose = self.pose + np.array(d)
        self.t += self.cycle_s

    def depth_mm(self) -> float:
        return -float(self.pose[2])

    def time_s(self) -> float:
        return self.t

    # -- helpers for tests ----------------------------------------------------
    def total(self, start: int = 0, stop: Optional[int] = None) -> np.ndarray:
        """Sum of the moves [start:stop]: (dx, dy, dz, drx, dry)."""
        m = self.moves[start:stop]
        return np.sum(np.array(m), axis=0) if m else np.zeros(5)
