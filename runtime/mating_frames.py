"""What every mating IO shares: the frames from the cell model (the peg in the wrist, the hole
in the base and the sensor), the joints for a peg-tip pose and the cycle's move.

The simulator's MatingIO (runtime/sim/mating_io.py) and the serial devices'
(runtime/devices/mating_io.py) are this class plus how they reach the cell: both see one
{P}, one {H} and one R_H^S (thesis §4.2, §5.3.1), and one construction of the joints.

The sensor is where the cell model mounts it: under the fixture ({S} = T_S_B,
fixed; it reads the load the parts put on the block) or at the flange ({S} is
the flange and moves with the arm; it reads the load the gripper and its part
put on the flange, the opposite of what the part exerts on the hole's part).
`sensor_to_hole` gives the strategies the same wrench at either mount.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from runtime import geometry as G
from runtime.host_filter import reading_sigma
from runtime.robots.base import Unreachable


def _rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


class MatingFrames:
    """The shared half of a MatingIO. A subclass sets `target` ({P} in {H}, 4×4 mm) and gives:
    `_robot()` (the runtime.robots Robot), `_five_joints()` (the SIR-1's own model, whose
    ik(x, y, z, roll, pitch) takes the hand pose five joints can make, or None for an arm
    that makes any pose), `_present_joints()` (what the arm holds to when a pose is out of
    reach), `_servo(q)` (one control cycle towards the joints q) and `_update_cf()`."""

    def _init_frames(self, cell, peg_side: str, hole_side: str) -> None:
        if cell.sides[hole_side].kind != "hole":
            raise ValueError(f"{hole_side} is not a hole")
        self.peg_side, self.hole_side = peg_side, hole_side
        self.T_P_W = cell.T_P_W(peg_side)                 # nominal, mm
        self._W_P = G.inverse(self.T_P_W)
        self.T_H_B = cell.side_in_base(hole_side)
        self._B_H = G.inverse(self.T_H_B)
        self.sensor_on_flange = bool(cell.sensor.on_flange)
        self._R_H_S = cell.T_H_S(hole_side)[:3, :3]           # under the fixture (fixed)
        self._T_S_B_inv = G.inverse(cell.T_S_B.matrix())
        self.unreachable_deg = 0.0
        # What a strategy may know of its sensor: the 1σ of a reading as the host takes it (the
        # datasheet's, not the simulator's noise setting).
        self.reading_sigma = reading_sigma(cell.sensor)

    def sensor_in_base_inv(self, flange_in_base: np.ndarray) -> np.ndarray:
        """{B} in {S}: fixed under the fixture, the inverse flange pose at the flange."""
        return G.inverse(flange_in_base) if self.sensor_on_flange else self._T_S_B_inv

    def sensor_to_hole(self, w: np.ndarray, flange_in_base: np.ndarray | None) -> np.ndarray:
        """A reading in {S} as the wrench the peg exerts on the hole's part, in {H}
        (pressing down reads Fz < 0 at either mount; `flange_in_base` only for a flange sensor)."""
        if self.sensor_on_flange:
            if flange_in_base is None:
                raise ValueError("the sensor is at the flange: its reading needs the flange's pose")
            r = flange_in_base[:3, :3].T @ self.T_H_B[:3, :3]     # {H} in {S}, now
            return -np.concatenate([w[:3] @ r, w[3:] @ r]) + 0.0
        r = self._R_H_S
        return np.concatenate([w[:3] @ r, w[3:] @ r]) + 0.0       # {S} -> {H}: R_S^H^T · w

    target: np.ndarray

    # -- what each IO gives (abstract: SimMatingIO and SerialMatingIO implement them)
    def _robot(self) -> Any:
        raise NotImplementedError

    def _five_joints(self) -> Any:
        raise NotImplementedError

    def _present_joints(self) -> np.ndarray:
        raise NotImplementedError

    def _servo(self, q: np.ndarray) -> None:
        raise NotImplementedError

    def _update_cf(self) -> None:
        raise NotImplementedError

    # ------------------------------------------------------------ the cycle
    def move(self, dx_mm: float, dy_mm: float, dz_mm: float,
             drx_deg: float = 0.0, dry_deg: float = 0.0, drz_deg: float = 0.0) -> None:
        """As MatingIO.move: the peg-tip target shifted in {H} (rotations about the {H} axes
        through the tip), its joints (joints_for) and one control cycle towards them.
        `drz_deg` also turns the part about {H} z through the tip (a pin pattern's yaw: the
        roll joint when the hand points down)."""
        t = G.moved_in_frame(self.target, dx_mm, dy_mm, dz_mm, drx_deg, dry_deg)
        if drz_deg:
            t[:3, :3] = G.rot_z(drz_deg) @ t[:3, :3]
        self.target = t
        self._servo(self.joints_for(t))
        self._update_cf()

    def joints_for(self, tip_in_hole: np.ndarray) -> np.ndarray:
        """Joint angles that put the peg frame at this pose of {H}: the solution nearest the
        present joints; with five joints (the SIR-1), the nearest pose they can take: the hand
        can pitch only in the arm's vertical plane and roll about its approach, so a tilt out
        of that plane is left out and its size kept in `unreachable_deg` (the target keeps
        the whole command, so a later opposite tilt undoes it). Out of reach: the present
        joints (stay)."""
        rm = self._five_joints()
        want = self.T_H_B @ tip_in_hole                 # {P} in {B}
        if rm is None:
            try:
                return self._robot().move_joints(want @ self._W_P, self._present_joints()).joints_deg
            except Unreachable:
                return self._present_joints()
        r_d = want[:3, :3] @ self._W_P[:3, :3]           # wanted {W} rotation, maybe tilted sideways
        n, o, a = r_d[:, 0], r_d[:, 1], r_d[:, 2]
        reach_w = self.T_P_W[:3, 3]                      # the tip in {W}
        p_w = want[:3, 3] - r_d @ reach_w
        for _ in range(2):                               # θ1 depends on where the wrist ends up
            t1 = math.atan2(p_w[1], p_w[0])
            c1, s1 = math.cos(t1), math.sin(t1)
            t5 = math.atan2(-s1 * n[0] + c1 * n[1], -s1 * o[0] + c1 * o[1])    # eq. 4.20
            t234 = math.atan2(c1 * a[0] + s1 * a[1], a[2])                    # eq. 4.21
            # the reachable rotation Rz(θ1)·Ry(θ234)·Rz(θ5) (sir1.py's FK)
            r = _rz(t1) @ _ry(t234) @ _rz(t5)
            p_w = want[:3, 3] - r @ reach_w
        cos_err = (np.trace(r.T @ r_d) - 1.0) / 2.0
        self.unreachable_deg = math.degrees(math.acos(max(-1.0, min(1.0, cos_err))))
        try:
            q = rm.ik(p_w[0], p_w[1], p_w[2], math.degrees(t1 - t5), math.degrees(t234))
        except Unreachable:
            return self._present_joints()
        return self._quantised(q)

    def _quantised(self, q: np.ndarray) -> np.ndarray:
        """The IK's joints as the IO commands them (the sim may round them to whole motor steps)."""
        return q
