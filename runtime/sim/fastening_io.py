"""FasteningIO: what a fastening verb (SCREW, FORCE_FIT, PEG_RETAIN, PUSH_TWIST) sees of the sim cell.

The controller's view, as SimMatingIO's for an insertion:
  * depth_mm(), turn_deg(): the held side's frame {P} in the assembly side's
    frame {H} by FK of the ENCODER angles and the nominal T_P^W — what the
    robot knows. {H} is the cell model's pose of a fixed side; for a side on a
    movable part (PEG1_SIDE2) it is taken where {P} is when the model couples,
    so the depth is the advance since then;
  * wrench(): the sensor's reading turned into {H}, its moments about {H}'s
    origin (on the axis): Fz < 0 is pushing in, Mz the torque about the axis.
    Under the fixture (the FS6-120A) {S} is fixed; at the flange (the UR5e's)
    {S} is the flange by FK of the encoders, and the sensor reads the host's
    reaction on the held part: its opposite, as SimMatingIO's;
  * move(dz, dturn, dxy): one control cycle with the {P} target moved along {H}'s z,
    turned about it and shifted across it, sent through the backend's servo_flange (the cell's
    limits and the arm's joint ranges are checked on every cycle).
The model's own state (the thread's clamp force, the latch) is in `state()`, for
the trace; the verbs decide from the controller's view only.
"""
from __future__ import annotations

import math

import numpy as np

from runtime import geometry as G
from runtime.cell import CellError
from runtime.sim.fs6 import _cross3


class FasteningIO:
    def __init__(self, backend, kind: str, part: str, host_side: str | None = None):
        self._fk: tuple[bytes, np.ndarray] | None = None   # (encoder angles, their FK): the last one asked
        self._backend = backend
        sim = self.sim = backend.sim
        cell = sim.cell
        found = [mt for mt in sim.mounts.all if mt.kind == kind and mt.part == part
                 and (host_side is None or mt.host_side == host_side)]
        if not found:
            raise CellError(f"the simulated cell has no {kind} contact model for {part}"
                            + (f" in {host_side}" if host_side else ""))
        if len(found) > 1:        # the side the part is at (nominal poses of fixed sides)
            tip = self._tip_b(cell.T_P_W(found[0].part_side))[:3, 3]
            found.sort(key=lambda mt: float(np.linalg.norm(cell.side_in_base(mt.host_side)[:3, 3] - tip)))
        self.mount = found[0]
        self.kind, self.part, self.part_side, self.host_side = kind, part, self.mount.part_side, self.mount.host_side
        self.spec = self.mount.spec
        self.T_P_W = cell.T_P_W(self.part_side)
        self._W_P = G.inverse(self.T_P_W)
        fixed = cell.objects[cell.sides[self.host_side].obj].location.kind == "fixed"
        self.T_H_B = cell.side_in_base(self.host_side) if fixed else None
        self.cycle_s = backend.cycle_s
        self.target: np.ndarray | None = None     # {P}'s servo target in {B}, set by retarget()
        self.depth_offset_mm = 0.0

    # ------------------------------------------------------------ coupling
    @property
    def coupled(self) -> bool:
        return self.mount.coupled

    def couple(self) -> None:
        if self.T_H_B is None:           # a side on a moving part: {H} where {P} faces it now
            self.T_H_B = self._tip_b(self.T_P_W, self.sim.joint_targets_deg()) @ G.FLIP
        self._B_H = G.inverse(self.T_H_B)
        self._T_S_H = G.inverse(self.sim.cell.T_S_B.matrix()) @ self.T_H_B    # under the fixture: fixed
        self.sim.mounts.couple(self.mount)
        self.retarget()

    def decouple(self) -> None:
        self.sim.mounts.decouple(self.mount)

    # ------------------------------------------------------------ the controller's view
    def _tip_b(self, T_P_W, joints=None) -> np.ndarray:
        q = np.asarray(self.sim.arm_joints_deg() if joints is None else joints, dtype=float)
        # a cycle asks the same encoder angles' FK several times (depth, turn, the record): once
        key = q.tobytes()
        if self._fk is None or self._fk[0] != key:
            self._fk = (key, np.asarray(self.sim.robot.forward(q)))
        return self._fk[1] @ T_P_W

    def tip_in_host(self, joints=None) -> np.ndarray:
        return self._B_H @ self._tip_b(self.T_P_W, joints)

    def depth_mm(self) -> float:
        return float(-self.tip_in_host()[2, 3]) - self.depth_offset_mm

    def regrasped(self, depth_before_mm: float) -> None:
        """After a regrasp the part is where it was let go: its depth carries on from there
        (the grasp closes where the part is, not where the plan's nominal depth put it)."""
        self.depth_offset_mm = 0.0
        self.depth_offset_mm = self.depth_mm() - depth_before_mm

    def turn_deg(self) -> float:
        """{P}'s turn about {H}'s z axis (right-handed about z out of the side)."""
        t = self.tip_in_host()
        return math.degrees(math.atan2(t[1, 0], t[0, 0]))

    def lead_deg(self) -> float:
        """How far the commanded turn is ahead of the encoders' (signed, locking sense +): the
        position servo's error, whose stiffness is the torque the wrist can put through the part."""
        t, e = self.target, self.tip_in_host()
        if t is None:                         # nothing commanded yet: no lead
            return 0.0
        lead = math.degrees(math.atan2(t[1, 0], t[0, 0]) - math.atan2(e[1, 0], e[0, 0]))
        return (lead + 180.0) % 360.0 - 180.0

    def wrench(self) -> np.ndarray:
        """(Fx, Fy, Fz, Mx, My, Mz) in {H}, moments about {H}'s origin; SafetyStop when over range."""
        self._backend.wrench()                                     # staleness and over-range stop
        w = self.sim.sensor.reading_about_origin()
        if self.sim.flange_sensor:          # {H} in the flange's frame now, and the reaction's opposite
            T = G.inverse(self._tip_b(self.T_P_W) @ self._W_P) @ self.T_H_B
            w = -w
        else:
            T = self._T_S_H
        f, m = w[:3], w[3:] - _cross3(T[:3, 3], w[:3]) * 1e-3   # r in mm -> N·m
        R = T[:3, :3]
        return np.concatenate([R.T @ f, R.T @ m]) + 0.0

    def sensor_moment_nm(self) -> float:
        """|M| of the last reading about the sensor's origin: what the cell's torque_limit bounds."""
        return float(np.linalg.norm(self.sim.sensor.reading_about_origin()[3:]))

    def state(self) -> dict:
        return self.sim.mounts.state(self.mount)

    # ------------------------------------------------------------ motion
    def retarget(self) -> None:
        self.target = self.tip_in_host(self.sim.joint_targets_deg())

    def move(self, dz_mm: float = 0.0, dturn_deg: float = 0.0,
             dxy_mm: tuple[float, float] = (0.0, 0.0)) -> None:
        """One cycle: the {P} target dz_mm along {H}'s z (negative: in), turned dturn_deg about it
        (about the target's own origin), and shifted dxy_mm across it."""
        if self.target is None:
            raise CellError("FasteningIO.move before retarget()")
        t = self.target.copy()
        if dturn_deg:
            t = _turn_about_z(t, dturn_deg)
        t[0, 3] += dxy_mm[0]
        t[1, 3] += dxy_mm[1]
        t[2, 3] += dz_mm
        self.target = t
        self._backend.servo_flange(self.T_H_B @ t @ self._W_P)


def _turn_about_z(t: np.ndarray, deg: float) -> np.ndarray:
    """Turn a pose of {H} about {H}'s z axis through the pose's own origin."""
    out = t.copy()
    out[:3, :3] = G.rot_z(deg) @ t[:3, :3]
    return out
