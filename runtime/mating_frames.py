"""The frames every mating IO needs, from the cell model: the peg in the wrist, the hole in the base and the sensor.

Shared by the simulator's and the serial devices' MatingIO so that both see one
{P}, one {H} and one R_H^S (thesis §4.2, §5.3.1).
"""
from __future__ import annotations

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
        self._R_H_S = cell.T_H_S(hole_side)[:3, :3]
        self._T_S_B_inv = G.inverse(cell.T_S_B.matrix())
        self.unreachable_deg = 0.0
