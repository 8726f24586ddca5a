"""The yaw of a pin pattern about the hole's axis (MULT_PEG_IN_HOLE), sensed and corrected.

One peg in one hole has no yaw: it turns about its own axis freely. Two pins
have: turned by ψ about the pattern's centre, each pin stands s·ψ off its hole's
axis (s the pin's lever from the centre), the two the opposite ways. In the
chamfers and in the bores the walls push the pins back with a *pair* of lateral
forces, equal and opposite, which the FS6-120A under the fixture reads as no net
lateral force and a moment Mz about the hole axis (through the tip point of the
CF, the pattern's centre): Mz = 2·s·t, t each pin's force of the pair. A lateral
error of the whole part gives the opposite signature: a net force, no Mz. So the
one sensor separates them: the common force F_xy (both pins the same way) and the
pair t = Mz / (2 s) (each pin its own way).

What is added to the thesis's algorithm (§5.3.3, Fig 5.5), in its own style:

* step 4, the correction round, gets a third pass after the lateral forces and
  the moments: when |Mz| reaches the moments' threshold (Mz_th = Mx_th, §5.3.3's
  λ·r·Fz_th1: 0.010 N·m for the FORK, a pair force t of 0.33 N on each pin at
  s = 15 mm; s·Fx_th, the lateral threshold on the pair, is 0.054 N·m and was
  never reached: the chamfers' pair stays near 1 N at a 6 N push), turn one
  rotation step (Table 5.1's 0.18°) about the hole's axis along the moment on
  the part (−Mz), and count a "yaw" correction;
  that pass sets the round's "corrected" flag like the other two, so a yaw that
  needs no correction leads to the wedging recovery of step 6 as before.
* the admittance strategy turns about the axis every cycle along −Mz (low-
  passed, a deadband of two counts), with the loop gain on the hand's stiffest
  yaw (the roll servo's 100 N·m/rad, arm.py), and never further than 2.5° in all.
* the admittance strategy's search, when the pattern stalls on the face, turns
  it about the hole axis before the one-peg slide and spiral
  (admittance._pin_sweeps): about the centre along -Mz when the pair shows; else
  about the pin in its chamfer when the push's lever (M = p × F) says the other
  pin carries it (a pin's lateral error plus its share of the yaw, up to
  0.5 + 15·sin 1° = 0.76 mm, is beyond the 0.5 mm chamfer: that pin lands on
  the face while its chamfer centres the other); the far pin crosses a chamfer
  width in four loop cycles at most.

The dual-peg contact states (two pins each on a chamfer; one pin in its bore and
the other on its rim, a three-point state that jams when the yaw pins the part)
are what the pair force shows: in the second the pin in the bore takes the
pattern's turn as its pivot, so Mz is read about the wrong centre by s · F_xy;
the rule still turns the right way (the sign of Mz is the sign of ψ while the
pinned pin's lateral force is below the pair's), and the wedging recovery of
step 6 lifts the part when it does not.

On the SIR-1 the turn about the axis is its roll joint (θ5, the hand pointing
down), whose 0.9° motor step is coarser than a bore's yaw tolerance (C·D/(2s):
0.06° for the FORK); the simulator sends the turn unquantised, and joint 5's
±0.5° backlash (arm.py) gives the pins a passive yaw compliance of that size.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class YawRule:
    lever_mm: float            # each pin's distance from the pattern's centre
    mz_th_nm: float            # |Mz| that calls for a turn (thesis rule): the moments' threshold
    step_deg: float = 0.18     # Table 5.1's rotation step
    k_yaw_max_nm_deg: float = 100.0 * np.pi / 180.0    # the roll servo's stiffness, N·m per degree
    loop_gain: float = 0.5
    deadband_nm: float = 0.004
    speed_deg_s: float = 5.0
    max_deg: float = 2.5
    turned_deg: float = 0.0

    @classmethod
    def of(cls, io, p) -> "YawRule | None":
        """The rule for this insertion, or None: one peg, or an IO that cannot turn."""
        lever = float(getattr(io, "pin_lever_mm", 0.0) or 0.0)
        if lever <= 0.0 or int(getattr(p, "pins", 1) or 1) < 2:
            return None
        return cls(lever, max(float(p.mx_th_nm), float(p.my_th_nm)))

    def pair_force_n(self, w) -> float:
        """t = Mz / (2 s): each pin's share of the lateral force pair (N, reading's sign)."""
        return float(w[5]) / (2e-3 * self.lever_mm)

    def step(self, w) -> float:
        """The thesis's pass: one rotation step along −Mz when |Mz| ≥ the threshold, else 0."""
        mz = float(w[5])
        if abs(mz) < self.mz_th_nm or abs(self.turned_deg) >= self.max_deg and mz * self.turned_deg < 0:
            return 0.0
        d = -self.step_deg if mz > 0 else self.step_deg
        self.turned_deg += d
        return d

    def comply(self, w, dt: float) -> float:
        """The admittance strategy's turn this cycle (degrees)."""
        mo = -float(w[5])
        if abs(mo) <= self.deadband_nm:
            return 0.0
        d = float(np.clip(self.loop_gain / self.k_yaw_max_nm_deg * mo, -self.speed_deg_s * dt, self.speed_deg_s * dt))
        d = float(np.clip(self.turned_deg + d, -self.max_deg, self.max_deg)) - self.turned_deg
        self.turned_deg += d
        return d
