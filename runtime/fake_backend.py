"""A fast, deterministic CellBackend (`tal run --backend fake`, and the executor's tests): a rigid
floor under the flange, a scripted presenter; no dynamics, no contact models.

Poses come and go as 4×4 flange poses (the CellBackend interface); `moves`, `servos`, `released_at`
and `pose()` give them as plan poses (x, y, z, roll, pitch, yaw), easy to compare.
The force is a spring against a floor at `floor_z` (flange z, mm): F = k · penetration,
straight up, pushing `lever_mm` off the sensor's axis (a moment |F| · lever); the presenter
grants each part at its nominal pose plus `grant_offset`.
Insertions run on the control engineer's quasi-static peg-in-hole model. By default there is no
floor (contact moves feel nothing) and the fastening verbs' primitives (SCREW, TWIST, the fastening
presses) are refused before anything moves: there is no contact model to run them on.
"""
from __future__ import annotations

import numpy as np

from runtime import geometry as G
from runtime import plan as P
from runtime.cell import Backend, SafetyStop
from runtime.verbs import fastening_kind


class FakeBackend(Backend):
    name = "fake"
    cycle_s = 1 / 240
    force_range_n = 200.0
    torque_range_nm = 4.0

    def __init__(self, model, floor_z=-1e9, k_n_mm=50.0, grasp_ok=True, grant_offset=(0.0, 0.0, 0.0),
                 stale_after=None, unsupported=None, floor_where=lambda w: True, lever_mm=0.0):
        self.model = model
        self.t = 0.0
        self.T = G.transform((204.0, 0.0, 250.0), G.rot_y(90.0))   # the SIR-1's soft home
        self.floor_z, self.k = floor_z, k_n_mm
        self.floor_where = floor_where
        self.lever_mm = lever_mm
        self.released_at = []
        self.grasp_ok = grasp_ok
        self.grant_offset = np.array(grant_offset)
        self.stale_after = stale_after
        self.reads = 0
        self.moves, self.servos, self.requests, self.carried = [], [], [], []
        self.bias_resets = 0
        self.held = None
        self._unsupported = unsupported     # KIND -> why it is refused; None: the fastening verbs

    def time_s(self) -> float:
        return self.t

    def refusal(self, prim) -> str | None:
        """What the test asked it to refuse (`unsupported`: KIND -> why); else a fastening verb's
        primitive, which needs a contact model."""
        if self._unsupported is not None:
            return self._unsupported.get(prim.KIND)
        kind = fastening_kind(prim)
        return f"{prim.KIND} is not executable on the fake backend: it has no {kind} contact model" if kind else None

    def request(self, obj: str) -> np.ndarray:
        self.requests.append(obj)
        t = np.array(self.model.object_in_base(obj))
        t[:3, 3] += self.grant_offset
        return t

    def flange(self) -> np.ndarray:
        return self.T.copy()

    def pose(self):
        """The flange now, as a plan pose."""
        return P.pose_of(self.T)

    def _force(self):
        w = self.pose()
        pen = self.floor_z - w[2] if self.floor_where(w) else 0.0
        fz = -self.k * pen if pen > 0 else 0.0
        return np.array([0, 0, fz, 0, -fz * self.lever_mm / 1000.0, 0])

    def move_flange(self, pose: np.ndarray, speed_mm_s: float, force_limit_n: float) -> None:
        self.T = np.array(pose, dtype=float)
        self.moves.append(self.pose())
        self.t += 1.0
        f = abs(self._force()[2])
        if f > force_limit_n:
            raise SafetyStop("collision", f"{f:.1f} N")

    def servo_flange(self, pose: np.ndarray) -> None:
        self.T = np.array(pose, dtype=float)
        self.servos.append(self.pose())
        self.t += self.cycle_s

    def wrench(self) -> np.ndarray:
        self.reads += 1
        if self.stale_after is not None and self.reads > self.stale_after:
            raise SafetyStop("stale_sensor", "the same reading 50 times while moving")
        return self._force()

    def reset_bias(self) -> None:
        self.bias_resets += 1

    def grasp(self, obj: str) -> bool:
        self.held = obj if self.grasp_ok else None
        return self.grasp_ok

    def release(self) -> None:
        self.released_at.append((self.held, self.pose()))
        self.held = None

    def dwell(self, seconds: float) -> None:
        self.t += seconds

    def carry_away(self, obj: str) -> None:
        self.carried.append(obj)

    def mating_io(self, peg_side: str, hole_side: str):
        from runtime.control.quasistatic import QuasiStaticPegHole
        io = QuasiStaticPegHole(offset_mm=(0.3, 0.0), seed=1)
        base = self.t
        io_time = io.time_s
        setattr(io, "time_s", lambda: base + io_time())     # cell time goes on inside the mating
        return io

    def snapshot(self) -> dict:
        return {"joints_deg": [0, 0, 0, 0, 0], "steps": [0, 0, 0, 0, 0], "flange": list(self.pose())}

    def close(self) -> None:
        pass
