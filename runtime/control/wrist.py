"""Insertion for a six-joint arm with a noisy force/torque sensor at its flange (the UR5e):
centre on the lateral forces, and turn the wrist only on what a stall says.

The UR5e's sensor gives 3.5 N and 0.2 N·m 1σ per 500 Hz reading; the host's 50 ms mean
(runtime.host_filter) leaves 0.7 N and 0.04 N·m. The moment about the peg tip, 180 mm below
the sensor, is the flange's moment less that lever times the force: the force's 0.7 N becomes
0.13 N·m of tip-moment noise, ten times the ~0.015 N·m the admittance and thesis strategies
turn on every cycle. This strategy never turns on one cycle's moment. What it uses:

* lateral forces (0.7 N 1σ) against the chamfer's push, several newtons: the tip follows them
  into the bore, the admittance's lateral rule at a gain per second (the 500 Hz loop);
* the depth, from the encoders (no noise): a tilted peg in the bore stalls in two-point
  contact where Whitney's l = (D − d)/θ puts it, so the stall's depth past the chamfer's foot
  says how large the tilt is;
* the tip moment while the peg stands stalled, pushed harder, with the lateral force nulled
  (no deadband: the arm's own lateral reaction to the push would read as a moment): the two
  contacts' couple, which points along the tilt (measured on the simulated cell: about x for a
  tilt about x, about y for y, 0.1-0.2 N·m at 25 N), averaged over 0.4 s, ~8 independent host
  means: 0.13/√8 ≈ 0.05 N·m. (The moment about the sensor's origin has less noise, 0.04 N·m, but
  carries the lever times whatever lateral force is left: 0.25 N·m for 1.4 N, measured.)
* the wrist: the six joints turn the peg about its tip about both axes of the hole, so the
  correction is one turn by the estimated tilt, back along that couple.

Phases: approach at SPEED; chamfer and bore with the lateral loop and a push tracked at
Fz_th1 (feed-forward descent at SPEED below 3/4 of it, as the admittance strategy); a stall
on the top face (the rim outside the chamfer) slides towards the hole, the way the rim's
moment about the axis points; a stall in the bore is probed (push raised, couple averaged) and
turned out. The probe repeats deeper with what is left of the tilt; too many without progress
is "wedge". No motion in contact is faster than the plan's SPEED (rotations are about the tip).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from .io import MatingIO
from .params import check_params, geometry
from .result import MatingResult, PhaseHook
from .supervisor import Abort, Supervisor


@dataclass(frozen=True)
class WristGains:
    # The sensor as the host reads it, when the IO does not say (io.reading_sigma): the UR5e's
    # 3.5 N / 0.2 N·m over the √25 readings of the host's 50 ms mean.
    force_sigma_n: float = 0.7
    moment_sigma_nm: float = 0.04
    # Lateral loop: velocity = gain × (force beyond the deadband), a gain per second. Against
    # the arm's ~20 N/mm at the tip (AdmittanceGains.k_lateral_max_n_mm) and the ~50 ms the host's
    # mean and this filter lag, g·k·lag = 2 mm/s/N × 20 N/mm × 0.05 s... is kept under 1 by the
    # contact being softer than the arm (the chamfer's slope); measured stable on the cell.
    lateral_gain_mm_s_n: float = 1.5
    lateral_deadband_sigma: float = 2.0     # ×σ: noise alone crosses it 5 % of the time
    filter_s: float = 0.02                  # first-order filter on top of the host's mean
    # Axial: the push tracked at Fz_th1 (the plan's FORCETHR), descent at SPEED below 3/4 of it.
    axial_gain_mm_s_n: float = 1.0          # g·k with k ≤ 50 N/mm: 50 /s, a 20 ms time constant
    feedforward_push_ratio: float = 0.75
    contact_sigma: float = 4.0              # first contact: a push of 4σ (2.8 N)
    # A stall: the depth going on at less than half of SPEED over stall_s with the push at
    # 0.8·Fz_th1 or more (a peg creeping on friction in two-point contact is stalled too: its
    # tilt is what holds it). 60 ms is the host's 50 ms mean and a margin: a stall shows within it.
    stall_s: float = 0.06
    stall_speed_ratio: float = 0.5
    # The grasp's axial uncertainty (the cell's ±0.5 mm vision noise along the part): where the
    # robot's depth is when the rim sits on the top face.
    grasp_axial_mm: float = 0.5
    # The probe of a stall: the push raised to probe_push_n (inside the 48 N limit with the
    # approach's overshoot; the couple grows with it) and the tip moment averaged over probe_s.
    probe_push_n: float = 30.0
    probe_s: float = 0.4
    turn_speed_deg_s: float = 20.0          # about the tip: the flange moves 180 mm × 0.35 rad/s
    max_turn_deg: float = 2.5               # never more than the largest tilt the bench draws, ×√2, and some
    max_probes: int = 10
    # Top face: slide towards the hole with a light push, as far as the chamfer's width past
    # the largest landing error; the rim's drop of search_drop_mm says the chamfer is found.
    search_push_ratio: float = 0.4
    search_mm: float = 1.5
    search_drop_mm: float = 0.1
    max_searches: int = 3


class WristInsert:
    name = "wrist"
    PARAMS = WristGains
    MIN_JOINTS = 6          # its turns are about both axes of the hole: a 5-joint arm lacks one
    NOISE_AWARE = True      # its deadbands come from the sensor's noise, not the plan's Mx/My/Fx/Fy

    def __init__(self, gains: WristGains = WristGains()):
        self.g = gains

    def run(self, io: MatingIO, params, hook: Optional[PhaseHook] = None) -> MatingResult:
        check_params(params)
        sup = Supervisor(io, params, hook)
        return sup.run(lambda: _Run(sup, params, self.g).insert())


class _Run:
    def __init__(self, sup: Supervisor, p, g: WristGains):
        self.sup, self.p, self.g = sup, p, g
        self.dt = sup.dt
        self.v = p.speed_mm_s
        sigma = getattr(sup.io, "reading_sigma", None)
        if sigma is not None:
            g = replace(g, force_sigma_n=sigma[0], moment_sigma_nm=sigma[1])
            self.g = g
        self.f_d = p.fz_th1_n
        self.clearance = geometry(p, "hole_d_mm") - geometry(p, "peg_d_mm")
        self.foot_mm = geometry(p, "chamfer_mm")
        # the rim on the top face stalls at a robot depth of 0 ± the grasp's axial error, and
        # the push over the arm's axial stiffness (8 N / 15-50 N/mm) ahead of the tip
        self.face_mm = g.grasp_axial_mm + self.f_d / 15.0
        self.alpha = min(1.0, self.dt / g.filter_s)
        self.wf: Optional[np.ndarray] = None
        self.stall_n = max(2, int(round(g.stall_s / self.dt)))
        self.history: deque = deque(maxlen=self.stall_n)
        self.probes = 0
        self.searches = 0
        self.turned = np.zeros(2)

    # -- signals ----------------------------------------------------------------
    def _filter(self, w: np.ndarray) -> np.ndarray:
        self.wf = w.copy() if self.wf is None else self.wf + self.alpha * (w - self.wf)
        return self.wf

    # -- the main loop ---------------------------------------------------------
    def insert(self) -> str:
        sup, p, g = self.sup, self.p, self.g
        sup.set_phase("approach")
        while True:
            w = sup.read()
            wf = self._filter(w)
            depth = sup.depth()
            if depth >= p.depth_mm - 1e-6:
                return f"depth {depth:.2f} mm reached"
            push = -w[2]
            if sup.phase == "approach":
                if push < g.contact_sigma * g.force_sigma_n:
                    sup.move(dz=-min(self.v * self.dt, p.depth_mm - depth))
                    continue
                sup.set_phase("compliant_insertion")
            self.history.append((depth, push))
            if self._stalled():
                self.history.clear()
                if depth < self.face_mm:
                    self._search(w)
                else:
                    self._probe_and_turn(depth)
                continue
            self._comply(w, wf, depth, self.f_d)

    def _comply(self, w, wf, depth: float, f_d: float, deadband: bool = True) -> None:
        """One cycle: the lateral loop on the filtered force, the push tracked at f_d."""
        g, dt = self.g, self.dt
        push = -w[2]
        fade = (1.0 - g.feedforward_push_ratio) * f_d
        ff = self.v * dt * min(1.0, max(0.0, (f_d - push) / fade)) if fade > 0.0 else 0.0
        dz = -float(np.clip(max(g.axial_gain_mm_s_n * dt * (f_d - push), ff), -self.v * dt, self.v * dt))
        dz = max(dz, -(self.p.depth_mm - depth))
        dx, dy = self._lateral(wf, deadband)
        self.sup.move(float(dx), float(dy), dz)

    def _lateral(self, wf, deadband: bool = True) -> np.ndarray:
        g, dt = self.g, self.dt
        f = -wf[:2]                                       # the lateral force on the peg
        n = float(np.hypot(*f))
        band = g.lateral_deadband_sigma * g.force_sigma_n if deadband else 0.0
        if n <= band or n == 0.0:
            return np.zeros(2)
        dxy = g.lateral_gain_mm_s_n * dt * f * ((n - band) / n)
        step = float(np.hypot(*dxy))
        cap = self.v * dt
        return dxy * (cap / step) if step > cap else dxy

    def _stalled(self) -> bool:
        h = self.history
        if len(h) < self.stall_n:
            return False
        slow = h[-1][0] - h[0][0] < self.g.stall_speed_ratio * self.v * (len(h) - 1) * self.dt
        return slow and min(ph for _, ph in h) >= 0.8 * self.f_d

    # -- a stall: what the moment says, averaged --------------------------------------
    def _probe(self, depth: float) -> Optional[np.ndarray]:
        """Push at probe_push_n, keep centring with no deadband (so the arm's own lateral
        reaction to the push is nulled: it would read as a moment L·F), and average the tip
        moment over probe_s: its 0.13 N·m 1σ per host mean (the force's 0.7 N on the 180 mm lever)
        over the ~6 independent host means of 0.3 s is ~0.05 N·m, against a couple of
        0.1-0.2 N·m at 20-30 N in two-point contact and the rim's 0.25 N·m on the top face.
        None when the peg reached the depth meanwhile."""
        sup, g = self.sup, self.g
        m_sum, n = np.zeros(2), 0
        t0 = None
        while True:
            w = sup.read()
            wf = self._filter(w)
            d = sup.depth()
            if d >= self.p.depth_mm - 1e-6:
                return None
            if t0 is None and -w[2] >= 0.8 * g.probe_push_n:
                t0 = sup.elapsed()
            if t0 is not None:
                m_sum += w[3:5]
                n += 1

                if sup.elapsed() - t0 >= g.probe_s:
                    return m_sum / n
            self._comply(w, wf, d, g.probe_push_n, deadband=False)

    def _probe_and_turn(self, depth: float) -> None:
        sup, g = self.sup, self.g
        if self.probes >= g.max_probes:
            raise Abort("wedge", f"stalled at {depth:.2f} mm after {g.max_probes} tilt corrections "
                                 f"(turned {self.turned[0]:+.2f}°, {self.turned[1]:+.2f}° about x, y)")
        sup.set_phase("angular_correction")
        mean = self._probe(depth)
        if mean is not None:
            self.probes += 1
            sup.count("angular")
            m = float(np.hypot(*mean))
            # Whitney: two-point contact at l = (D − d)/θ past the bore's top, l as the robot counts it.
            l_mm = max(depth - self.foot_mm, self.clearance / math.radians(g.max_turn_deg))
            theta = min(math.degrees(self.clearance / l_mm), g.max_turn_deg)
            turn = -theta * mean / max(m, 1e-12)          # back along the couple (it points along the tilt)
            self.turned += turn
            sup.ramp(drx=float(turn[0]), dry=float(turn[1]), speed_mm_s=self.v,
                     rot_speed_deg_s=g.turn_speed_deg_s)
        sup.set_phase("compliant_insertion")

    # -- the rim on the top face ---------------------------------------------------
    def _search(self, w: np.ndarray) -> None:
        """Slide towards the hole: the rim touches where the moment about the axis says
        (M = r × F, F up on the peg: the rim at u = (−My, Mx)/|M| on the peg), so the hole
        is at −u; averaged as a stall in the bore is (_probe), the push raised: 12.7 mm × 30 N.)"""
        sup, g, dt = self.sup, self.g, self.dt
        self.searches += 1
        if self.searches > g.max_searches:
            raise Abort("lost_hole", f"no chamfer within {g.search_mm:g} mm of the landing point, "
                                     f"{g.max_searches} times")
        sup.set_phase("search")
        sup.count("search")
        mean = self._probe(sup.depth())
        if mean is None:
            sup.set_phase("compliant_insertion")
            return
        mo = -mean
        u = np.array([-mo[1], mo[0]])
        u = u / max(float(np.linalg.norm(u)), 1e-12)
        start = sup.depth()
        f_s = g.search_push_ratio * self.f_d
        step = self.v * dt
        moved = 0.0
        while moved < g.search_mm:
            w = sup.read()
            self._filter(w)
            d = sup.depth()
            if d > start + g.search_drop_mm or d >= self.p.depth_mm:
                break
            dz = -float(np.clip(g.axial_gain_mm_s_n * dt * (f_s + w[2]), -self.v * dt, self.v * dt))
            sup.move(-u[0] * step, -u[1] * step, dz)
            moved += step
        sup.set_phase("compliant_insertion")
