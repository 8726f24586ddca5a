"""SimMatingIO: the MatingIO interface of runtime/control/io.py on the SimCell.

A strategy sees the cell as the thesis's host program saw it:
  * wrench(): the FS6-120A's reading with its frame changed (CF) to the peg
    tip as the robot believes it to be (§5.3.1: "as the peg slides in the hole
    the value of Z has to be updated"), turned into the hole frame {H} — the
    force the peg exerts on the hole part, so pressing down reads Fz < 0;
  * move(): the peg-tip target shifted in {H}, turned into joint targets by
    the robot's IK (the solution nearest the present targets), and one
    control cycle simulated;
  * depth_mm(): the tip depth from the ENCODER angles through FK and the
    nominal T_P^W — what the robot knows, not where the peg really is (the
    backlash and the grasp error are invisible to it).

The SIR-1 has five joints: the hand can pitch only in the arm's vertical
plane and roll about its approach. A commanded tilt out of that plane cannot
be made; move() makes the nearest reachable pose and keeps the unreachable
part in `unreachable_deg` (the target keeps the whole command, so a later
opposite tilt undoes it). A six-joint arm makes every tilt.
"""
from __future__ import annotations

import math

import numpy as np

from runtime import geometry as G
from runtime.mating_frames import MatingFrames
from runtime.robots.base import Unreachable

from runtime.control.io import StaleSensorError


def _rz(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


class SimMatingIO(MatingFrames):
    """Drive `peg` (an end side, e.g. "PEG3_SIDE1", or a part name) into
    `hole_side` (e.g. "BLOCKS_SIDE4") on a SimCell, one cycle per move."""

    def __init__(self, sim, peg: str, hole_side: str, cycle_s: float | None = None,
                 step_quantised: bool = False):
        self.sim = sim
        cell = sim.cell
        self.peg_side = sim._end_side(peg)
        self._init_frames(cell, self.peg_side, hole_side)
        self.cycle_s = float(cycle_s) if cycle_s else 1.0 / sim.sensor.rate_hz
        self.step_quantised = step_quantised
        self.realised: dict = {}      # the placement error a bench trial really starts from (runtime.bench)
        self._fk_cache: tuple[object, np.ndarray | None] = (None, None)       # (sim time and step, pose)
        self._flange_cache: tuple[object, np.ndarray | None] = (None, None)
        self.retarget()

    # ------------------------------------------------------------ state
    def tip_in_hole(self, joints_deg=None) -> np.ndarray:
        """The peg frame {P} in {H} (4×4 mm) by FK of these (default: encoder) joints."""
        if joints_deg is None:
            key = (self.sim.time, self.sim.step_count)
            seen, pose = self._fk_cache
            if seen != key or pose is None:
                pose = self.tip_in_hole(self.sim.arm_joints_deg())
                self._fk_cache = (key, pose)
            return pose
        return self._B_H @ self.sim.robot.forward(joints_deg) @ self.T_P_W

    def _flange_now(self) -> np.ndarray:
        """The flange in {B} by FK of the encoders (where a flange sensor's frame is)."""
        key = (self.sim.time, self.sim.step_count)
        seen, pose = self._flange_cache
        if seen != key or pose is None:
            pose = self.T_H_B @ self.tip_in_hole() @ self._W_P
            self._flange_cache = (key, pose)
        return pose

    def retarget(self) -> None:
        """Take the target from where the encoders say the tip is now."""
        self.target = self.tip_in_hole(self.sim.joint_targets_deg())
        self._update_cf()
        self.turns_about = self._turns_about()

    def _turns_about(self) -> tuple[str, ...]:
        """The {H} axes the arm can turn the part about from here (a 5-DOF arm
        cannot make both): a 1° turn about each, asked of joints_for."""
        out = []
        for name, rx, ry in (("x", 1.0, 0.0), ("y", 0.0, 1.0)):
            self.joints_for(G.moved_in_frame(self.target, 0.0, 0.0, 0.0, rx, ry))
            if self.unreachable_deg < 0.5:
                out.append(name)
        self.unreachable_deg = 0.0
        return tuple(out)

    @property
    def grip_lever_mm(self) -> float:
        """From the peg tip to the grip point {G}: the lever of the part's pivot in the fingers."""
        return float(np.linalg.norm(self.T_P_W[:3, 3] - np.asarray(self.sim.cell.tool.xyz_mm, float)))

    # ------------------------------------------------------ the interface
    def wrench(self) -> np.ndarray:
        s = self.sim.sensor
        if self.sim.time - s.sample_time_s > 2.0 * s.period_s + 1e-9:
            raise StaleSensorError(f"no FS6-120A reading for {self.sim.time - s.sample_time_s:.4f} s")
        flange = self._flange_now() if self.sensor_on_flange else None
        return self.sensor_to_hole(s.reading(), flange)

    @property
    def over_range(self) -> bool:
        return self.sim.sensor.over_range

    def move(self, dx_mm: float, dy_mm: float, dz_mm: float,
             drx_deg: float = 0.0, dry_deg: float = 0.0, drz_deg: float = 0.0) -> None:
        """As MatingIO.move; `drz_deg` also turns the part about {H} z through the tip (a pin
        pattern's yaw: the roll joint when the hand points down)."""
        t = G.moved_in_frame(self.target, dx_mm, dy_mm, dz_mm, drx_deg, dry_deg)
        if drz_deg:
            t[:3, :3] = G.rot_z(drz_deg) @ t[:3, :3]
        self.target = t
        q = self.joints_for(t)
        self.sim.command_joints_deg(q)
        self.sim.advance(self.cycle_s)
        self._update_cf()

    def depth_mm(self) -> float:
        return float(-self.tip_in_hole()[2, 3])

    def time_s(self) -> float:
        return self.sim.time

    @property
    def pin_lever_mm(self) -> float:
        """How far the farthest pin of the part's end stands from the pattern's centre (0: one peg)."""
        pattern = self.sim.cell.sides[self.peg_side].pattern_mm or ()
        return max((float(np.hypot(px, py)) for px, py in pattern), default=0.0) if len(pattern) > 1 else 0.0

    # ------------------------------------------------------------ helpers
    def joints_for(self, tip_in_hole: np.ndarray) -> np.ndarray:
        """Joint angles that put the peg frame at this pose of {H}: the solution nearest
        the present targets; on the SIR-1, as near as five joints can (see the module notes)."""
        rm = self.sim.sir1
        want = self.T_H_B @ tip_in_hole                 # {P} in {B}
        if rm is None:
            try:
                return self.sim.robot.nearest(want @ self._W_P, self.sim.joint_targets_deg()).joints_deg
            except Unreachable:
                return self.sim.joint_targets_deg()      # stay: beyond the arm's reach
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
            return self.sim.joint_targets_deg()          # stay: beyond the arm's reach
        if self.step_quantised:
            q = rm.steps_to_joints(rm.joints_to_steps(q))
        return q

    def _update_cf(self) -> None:
        """CF: moments about the tip as the robot believes it to be, in {S} (mm)."""
        tip_b = self.T_H_B @ self.tip_in_hole()[:, 3]
        to_s = self.sensor_in_base_inv(self._flange_now()) if self.sensor_on_flange else self._T_S_B_inv
        self.sim.sensor.change_frame((to_s @ tip_b)[:3])
