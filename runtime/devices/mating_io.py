"""SerialMatingIO: the MatingIO interface of runtime/control/io.py on the serial cell
(runtime/devices/backend.py's SerialBackend), the counterpart of runtime/sim/mating_io.py."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from runtime.cell import SafetyStop
from runtime.mating_frames import MatingFrames

from . import astek_protocol as ap

if TYPE_CHECKING:
    from .backend import SerialBackend


class SerialMatingIO(MatingFrames):
    """The MatingIO of runtime/control/io.py over the serial cell, with the
    conventions of runtime.sim.mating_io.SimMatingIO exactly (the two share
    runtime/mating_frames.py's frames, joints_for and move):

    * move(): the peg-tip target shifted in {H} (rotations about the {H} axes
      through the tip), the nearest pose five joints can take (joints_for,
      runtime/mating_frames.py: the same as the sim's), IK, then whole motor steps:
      one servo cycle. Sub-step commands accumulate in the target, so a slow
      motion still moves, a step at a time (§5.3.2's resolution).
    * depth_mm(): from the commanded steps through FK and the nominal T_P^W.
    * wrench(): the FS6-120A's reading turned into {H} (R_S^H, §5.3.1), the
      force the peg exerts on the hole part, moments about the peg tip:
      pressing down reads Fz < 0. The sensor can move its moment point only
      along its positive axes, in whole mm (CF x 0..500): we set CF Z to the
      tip's height in {S} and update it as the peg goes in, as §5.3.1 says;
      the host adds the rest (the tip's x, y in {S}, the sub-mm part of z)
      with the rigid-body rule M_tip = M_cf - (p_tip - p_cf) x F.
    """

    def __init__(self, backend: SerialBackend, peg_side: str, hole_side: str, cf_step_mm: float = 1.0):
        cell = backend.model
        self._init_frames(cell, peg_side, hole_side)
        self.b = backend
        self.robot = backend.robot
        self.cycle_s = backend.cycle_s
        self.cf_step_mm = float(cf_step_mm)
        backend.verify_position()
        self.target = self.tip_in_hole()
        self._update_cf()

    # ------------------------------------------------------------ state
    def tip_in_hole(self, joints_deg=None) -> np.ndarray:
        """{P} in {H} (4x4 mm) by FK of these joints (default: the commanded steps)."""
        q = self.b.joints_deg() if joints_deg is None else joints_deg
        return self._B_H @ np.asarray(self.robot.fk(q).matrix) @ self.T_P_W

    def _tip_in_sensor_mm(self) -> np.ndarray:
        return (self._T_S_B_inv @ self.T_H_B @ self.tip_in_hole()[:, 3])[:3]

    # ------------------------------------------------------ the interface
    def wrench(self) -> np.ndarray:
        w, cf_z = self.b.reading()
        f = w[:3]
        lever_m = (self._tip_in_sensor_mm() - np.array([0.0, 0.0, cf_z])) / 1000.0
        m = w[3:] - np.cross(lever_m, f)
        r = self._R_H_S
        return np.concatenate([f @ r, m @ r]) + 0.0

    def _servo(self, q: np.ndarray) -> None:
        """One servo cycle: q in whole motor steps, checked against the robot model, sent."""
        steps = self.robot.joints_to_steps(q)
        bad = self.robot.step_violations(steps) or self.robot.joint_violations(self.robot.steps_to_joints(steps))
        if bad:
            raise SafetyStop("joint_limit", f"mating target not sent: {'; '.join(v.message() for v in bad)}")
        self.b.servo_steps(steps)

    def depth_mm(self) -> float:
        return float(-self.tip_in_hole()[2, 3])

    def time_s(self) -> float:
        return self.b.time_s()

    # ------------------------------------------------------------ helpers
    def _robot(self):
        return self.robot

    def _five_joints(self):
        return self.robot                                # the SIR-1's model: five joints

    def _present_joints(self) -> np.ndarray:
        return self.b.joints_deg()

    def _update_cf(self) -> None:
        """CF Z to the tip's height in {S} when it has moved by cf_step_mm."""
        z = int(round(min(max(self._tip_in_sensor_mm()[2], 0.0), ap.FRAME_MAX_MM)))
        if abs(z - self.b._cf_z) >= self.cf_step_mm:
            self.b._sensor(self.b.fs.change_frame, 3, z)
            self.b._cf_z = z
