"""A fast, deterministic CellBackend for executor tests: a rigid floor under the flange, a scripted presenter.

Poses come and go as 4×4 flange poses (the CellBackend interface); `moves`, `servos`, `released_at`
and `pose()` give them as plan poses (x, y, z, roll, pitch, yaw), easy to compare.
The force is a spring against a floor at `floor_z` (flange z, mm): F = k · penetration,
straight up, pushing `lever_mm` off the sensor's axis (a moment |F| · lever); the presenter
grants each part at its nominal pose plus `grant_offset`.
Insertions run on the control engineer's quasi-static peg-in-hole model.
"""
import numpy as np

from runtime import geometry as G
from runtime import plan as P
from runtime.cell import SafetyStop


class FakeCell:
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
        self._unsupported = unsupported or {}

    def time_s(self):
        return self.t

    def unsupported(self, prim):
        return self._unsupported.get(prim.KIND)

    def request(self, obj):
        self.requests.append(obj)
        t = np.array(self.model.object_in_base(obj))
        t[:3, 3] += self.grant_offset
        return t

    def flange(self):
        return self.T.copy()

    def pose(self):
        """The flange now, as a plan pose."""
        return P.pose_of(self.T)

    def _force(self):
        w = self.pose()
        pen = self.floor_z - w[2] if self.floor_where(w) else 0.0
        fz = -self.k * pen if pen > 0 else 0.0
        return np.array([0, 0, fz, 0, -fz * self.lever_mm / 1000.0, 0])

    def move_flange(self, pose, speed, force_limit_n):
        self.T = np.array(pose, dtype=float)
        self.moves.append(self.pose())
        self.t += 1.0
        f = abs(self._force()[2])
        if f > force_limit_n:
            raise SafetyStop("collision", f"{f:.1f} N")

    def servo_flange(self, pose):
        self.T = np.array(pose, dtype=float)
        self.servos.append(self.pose())
        self.t += self.cycle_s

    def wrench(self):
        self.reads += 1
        if self.stale_after is not None and self.reads > self.stale_after:
            raise SafetyStop("stale_sensor", "the same reading 50 times while moving")
        return self._force()

    def reset_bias(self):
        self.bias_resets += 1

    def grasp(self, obj):
        self.held = obj if self.grasp_ok else None
        return self.grasp_ok

    def release(self):
        self.released_at.append((self.held, self.pose()))
        self.held = None

    def dwell(self, s):
        self.t += s

    def carry_away(self, obj):
        self.carried.append(obj)

    def mating_io(self, peg_side, hole_side):
        from runtime.control.quasistatic import QuasiStaticPegHole
        io = QuasiStaticPegHole(offset_mm=(0.3, 0.0), seed=1)
        base = self.t
        io_time = io.time_s
        io.time_s = lambda: base + io_time()     # cell time goes on inside the mating
        return io

    def snapshot(self):
        return {"joints_deg": [0, 0, 0, 0, 0], "steps": [0, 0, 0, 0, 0], "flange": list(self.pose())}

    def close(self):
        pass
