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

The SIR-1 has five joints: move() makes the nearest pose they can take
(runtime/mating_frames.py's joints_for, shared with the serial cell's
runtime/devices/mating_io.py); a six-joint arm makes every tilt.
"""
from __future__ import annotations

import numpy as np

from runtime import geometry as G
from runtime.control.io import StaleSensorError
from runtime.mating_frames import MatingFrames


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

    def _servo(self, q: np.ndarray) -> None:
        """One control cycle: the servo targets to q, the cycle simulated."""
        self.sim.command_joints_deg(q)
        self.sim.advance(self.cycle_s)

    def depth_mm(self) -> float:
        return float(-self.tip_in_hole()[2, 3])

    def time_s(self) -> float:
        return self.sim.time

    @property
    def pin_lever_mm(self) -> float:
        """How far the farthest pin of the part's end stands from the pattern's centre (0: one peg)."""
        pattern = self.sim.cell.sides[self.peg_side].pattern_mm or ()
        return max((float(np.hypot(px, py)) for px, py in pattern), default=0.0) if len(pattern) > 1 else 0.0

    @property
    def pin_pattern_mm(self) -> tuple:
        """The pins' (x, y) about the pattern's centre in the part's end frame (() for one peg)."""
        pattern = self.sim.cell.sides[self.peg_side].pattern_mm or ()
        return tuple((float(px), float(py)) for px, py in pattern) if len(pattern) > 1 else ()

    # ------------------------------------------------------------ helpers
    def _robot(self):
        return self.sim.robot

    def _five_joints(self):
        return self.sim.sir1

    def _present_joints(self) -> np.ndarray:
        return self.sim.joint_targets_deg()

    def _quantised(self, q: np.ndarray) -> np.ndarray:
        if self.step_quantised:
            rm = self.sim.sir1
            return rm.steps_to_joints(rm.joints_to_steps(q))
        return q

    def _update_cf(self) -> None:
        """CF: moments about the tip as the robot believes it to be, in {S} (mm)."""
        tip_b = self.T_H_B @ self.tip_in_hole()[:, 3]
        to_s = self.sensor_in_base_inv(self._flange_now()) if self.sensor_on_flange else self._T_S_B_inv
        self.sim.sensor.change_frame((to_s @ tip_b)[:3])
