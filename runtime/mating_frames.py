"""The frames every mating IO needs, from the cell model: the peg in the wrist, the hole in the base and the sensor.

Shared by the simulator's and the serial devices' MatingIO so that both see one
{P}, one {H} and one R_H^S (thesis §4.2, §5.3.1).

The sensor is where the cell model mounts it: under the fixture ({S} = T_S_B,
fixed; it reads the load the parts put on the block) or at the flange ({S} is
the flange and moves with the arm; it reads the load the gripper and its part
put on the flange, the opposite of what the part exerts on the hole's part).
`sensor_to_hole` gives the strategies the same wrench at either mount.
"""
from __future__ import annotations

import numpy as np

from runtime import geometry as G


class MatingFrames:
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
