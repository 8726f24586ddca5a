"""Insertion for a six-joint arm with a noisy force/torque sensor at its flange (the UR5e):
centre on the lateral forces, and turn the wrist only on what a stall says.

The UR5e's sensor gives 3.5 N and 0.2 N·m 1σ per 500 Hz reading; the host's 50 ms mean
(runtime.host_filter) leaves 0.7 N and 0.04 N·m. The moment about the peg tip, 180 mm below
the sensor, is the flange's moment less that lever times the force: the force's 0.7 N becomes
0.13 N·m of tip-moment noise, ten times the ~0.015 N·m the admittance and thesis strategies
turn on every cycle. This strategy never turns on one cycle's moment. What it uses:

* lateral forces (0.7 N 1σ) against the chamfer's push, several newtons: the tip follows them
  into the bore, at a gain per second from the loop's lag and the arm's stiffness (WristGains
  .loop_margin), and at SPEED on the chamfer, which has no lateral stiffness;
* the depth, from the encoders (no noise): a tilted peg in the bore stalls in two-point
  contact where Whitney's l = (D − d)/θ puts it, so the stall's depth past the chamfer's foot
  says how large the tilt is;
* the tip moment while the peg stands stalled, pushed harder, with the lateral force nulled
  (no deadband: the arm's own lateral reaction to the push would read as a moment): the two
  contacts' couple, which points along the tilt (measured on the simulated cell: about x for a
  tilt about x, about y for y, 0.1-0.2 N·m at 25 N, though in two-point contact its direction
  was seen up to ~90° off the true tilt), averaged over 11 independent host means (0.55 s):
  0.13/√11 ≈ 0.04 N·m. (The moment about the sensor's origin has less noise, 0.04 N·m, but
  carries the lever times whatever lateral force is left: 0.25 N·m for 1.4 N, measured.)
* the wrist: the six joints turn the peg about its tip about both axes of the hole, so the
  correction is one turn by the estimated tilt, back along that couple.

Phases: approach at SPEED; chamfer and bore with the lateral loop and a push tracked at
Fz_th1 (feed-forward descent at SPEED below 3/4 of it, as the admittance strategy); a stall
on the top face (the rim outside the chamfer) slides towards the hole, the way the rim's
moment about the axis points; a stall on the chamfer (by its depth: WristGains.tilt_bound_deg)
is centred on, then probed and turned by half the tilt bound; a stall in the bore is probed
(push raised, couple averaged) and turned out by Whitney's tilt. The probe repeats deeper
with what is left of the tilt; too many without progress is "wedge". No motion in contact is
faster than the plan's SPEED (rotations are about the tip).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from runtime.host_filter import HOST_AVERAGE_S

from .params import geometry
from .supervisor import Abort, SupervisedStrategy, Supervisor


@dataclass(frozen=True)
class WristGains:
    # The sensor as the host reads it, when the IO does not say (io.reading_sigma): the UR5e's
    # 3.5 N / 0.2 N·m over the √25 readings of the host's 50 ms mean.
    force_sigma_n: float = 0.7
    moment_sigma_nm: float = 0.04
    # Loop gains, derived at run time from the loop's lag and the stiffest contact: a velocity
    # gain g (mm/s per N) against a stiffness k through a lag τ is well damped while g·k·τ stays
    # at loop_margin. τ: half the host's mean (runtime.host_filter, 50 ms: its centroid), the
    # filter below (lateral only) and one cycle. k: the arm at the tip, as AdmittanceGains has
    # it (k_axial_max_n_mm, k_lateral_max_n_mm). On the UR5e (2 ms cycles): axial
    # 0.5 / (50 N/mm × 27 ms) = 0.37 mm/s/N, lateral 0.5 / (20 N/mm × 47 ms) = 0.53 mm/s/N
    # (1.0 and 1.5 before: g·k·τ of 1.35 and 1.4, the probe's push overshot by ~15 N).
    loop_margin: float = 0.5
    k_axial_max_n_mm: float = 50.0
    k_lateral_max_n_mm: float = 20.0
    lateral_deadband_sigma: float = 2.0     # ×σ: noise alone crosses it 5 % of the time
    filter_s: float = 0.02                  # first-order filter on top of the host's mean
    # On the chamfer the contact has no lateral stiffness (the push is force-tracked, and it
    # sets the lateral force), so there the tip crosses at SPEED once the lateral force is
    # chamfer_sigma σ past the deadband: the bore's gain would take ~1.4 s for its 1 mm.
    chamfer_sigma: float = 2.0
    # Axial: the push tracked at Fz_th1 (the plan's FORCETHR), descent at SPEED below 3/4 of it.
    feedforward_push_ratio: float = 0.75
    contact_sigma: float = 4.0              # first contact: a push of 4σ (2.8 N)
    # A stall: the depth going on at less than half of SPEED over stall_s with the push at
    # 0.8·Fz_th1 or more (a peg creeping on friction in two-point contact is stalled too: its
    # tilt is what holds it). 60 ms is the host's 50 ms mean and a margin: a stall shows within it.
    stall_s: float = 0.06
    stall_speed_ratio: float = 0.5
    # Where a stall is, by the encoders' depth (the grasp is rigid, so it is the tip's depth
    # plus the grasp's axial error): the grasp's axial uncertainty (the cell's ±0.5 mm vision
    # noise along the part) and the rim's height over the tip, r·sin θ at the largest tilt
    # expected (the cell's 1° about each axis, √2 across both, and a margin: 1.5°). The rim may
    # be on the top face below grasp_axial + r·sin θ (0.83 mm for PEG3), on the chamfer below
    # chamfer + that (1.83 mm); deeper both rims are in the bore, where a stall is two-point
    # contact (Whitney's l = (D − d)/θ past the chamfer's foot: 1.3 mm at 1.5° for C = 0.001).
    grasp_axial_mm: float = 0.5
    tilt_bound_deg: float = 1.5
    # A stall on the chamfer is first the tip not yet centred: keep centring. One that stays
    # (max_chamfer_stalls) is the tilted peg's lower rim at the wall, its upper rim on the
    # chamfer: the tip then stands r·sin θ past the foot, which the grasp's ±0.5 mm hides
    # (±2.3° for PEG3), and Whitney's l, under 1 mm, said 2.5°, past the tilt, and the turn
    # jammed it (the 48 N stops of f008de0). So the probe's couple gives the direction and the
    # turn is chamfer_turn_deg, half the tilt bound: what is left (≤ 0.75°) stalls deeper, in
    # the bore, where l gives it.
    max_chamfer_stalls: int = 2
    chamfer_turn_deg: float = 0.75
    # The probe of a stall: the push raised to probe_push_n (inside the 48 N limit with the
    # approach's overshoot; the couple grows with it) and the tip moment averaged long enough
    # that its direction is off by direction_error_deg (1σ) or less for a couple of
    # couple_ref_nm (0.1-0.2 N·m measured at 25-30 N): the tip moment's noise per host mean is
    # the sensor's moment and its force on the lever to the tip (a flange sensor: 0.04 N·m and
    # 0.7 N × 0.18 m, 0.13 N·m), so the probe averages (0.13 / (0.15 · tan 15°))² = 11 host
    # means, 0.55 s on the UR5e (0.4 s before: 8, a direction off by ~20° 1σ; a draw of 0.7°,
    # -0.6° took a +0.46° turn about y with y aligned and wedged).
    probe_push_n: float = 30.0
    couple_ref_nm: float = 0.15
    direction_error_deg: float = 15.0
    turn_speed_deg_s: float = 20.0          # about the tip: the flange moves 180 mm × 0.35 rad/s
    max_turn_deg: float = 2.5               # never more than the largest tilt the bench draws, ×√2, and some
    max_probes: int = 10
    # Top face: slide towards the hole with a light push, as far as the chamfer's width past
    # the largest landing error; the rim's drop of search_drop_mm says the chamfer is found.
    search_push_ratio: float = 0.4
    search_mm: float = 1.5
    search_drop_mm: float = 0.1
    max_searches: int = 3


class WristInsert(SupervisedStrategy):
    name = "wrist"
    PARAMS = WristGains
    MIN_JOINTS = 6          # its turns are about both axes of the hole: a 5-joint arm lacks one
    NOISE_AWARE = True      # its deadbands come from the sensor's noise, not the plan's Mx/My/Fx/Fy
    PIN_PATTERNS = False    # no turn about the hole's axis (yaw.py): a cell's default sends pins elsewhere

    def __init__(self, gains: WristGains = WristGains()):
        self.g = gains

    def _insert(self, sup: Supervisor, p) -> str:
        return _Run(sup, p, self.g).insert()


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
        rim = geometry(p, "peg_d_mm") / 2 * math.sin(math.radians(g.tilt_bound_deg))
        self.face_mm = g.grasp_axial_mm + rim              # the rim may be on the top face below this
        self.entrance_mm = self.foot_mm + self.face_mm     # ... on the chamfer below this
        lag_s = HOST_AVERAGE_S / 2 + self.dt               # see loop_margin
        self.g_axial = g.loop_margin / (g.k_axial_max_n_mm * lag_s)
        self.g_lateral = g.loop_margin / (g.k_lateral_max_n_mm * (lag_s + g.filter_s))
        self.g_chamfer = self.v / (g.chamfer_sigma * g.force_sigma_n)
        self.chamfer_stalls = 0
        self.alpha = min(1.0, self.dt / g.filter_s)
        io = sup.io
        lever_m = (float(np.linalg.norm(np.asarray(io.T_P_W)[:3, 3])) / 1000.0
                   if getattr(io, "sensor_on_flange", False) and hasattr(io, "T_P_W") else 0.0)
        tip_sigma = math.hypot(g.moment_sigma_nm, lever_m * g.force_sigma_n)
        means = (tip_sigma / (g.couple_ref_nm * math.tan(math.radians(g.direction_error_deg)))) ** 2
        self.probe_s = max(means, 1.0) * HOST_AVERAGE_S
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
                elif depth < self.entrance_mm and self.chamfer_stalls < g.max_chamfer_stalls:
                    self.chamfer_stalls += 1          # on the chamfer: centring goes on
                    sup.count("lateral")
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
        dz = -float(np.clip(max(self.g_axial * dt * (f_d - push), ff), -self.v * dt, self.v * dt))
        dz = max(dz, -(self.p.depth_mm - depth))
        dx, dy = self._lateral(wf, depth, deadband)
        self.sup.move(float(dx), float(dy), dz)

    def _lateral(self, wf, depth: float, deadband: bool = True) -> np.ndarray:
        g, dt = self.g, self.dt
        f = -wf[:2]                                       # the lateral force on the peg
        n = float(np.hypot(*f))
        band = g.lateral_deadband_sigma * g.force_sigma_n if deadband else 0.0
        if n <= band or n == 0.0:
            return np.zeros(2)
        gain = self.g_chamfer if depth < self.entrance_mm and deadband else self.g_lateral
        dxy = gain * dt * f * ((n - band) / n)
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
        moment over probe_s (see direction_error_deg): its 0.13 N·m 1σ per host mean (the force's
        0.7 N on the 180 mm lever) over 11 independent host means is ~0.04 N·m, against a couple of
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

                if sup.elapsed() - t0 >= self.probe_s:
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
            if depth < self.entrance_mm:                  # on the chamfer (see max_chamfer_stalls)
                theta = g.chamfer_turn_deg
            else:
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
            dz = -float(np.clip(self.g_axial * dt * (f_s + w[2]), -self.v * dt, self.v * dt))
            sup.move(-u[0] * step, -u[1] * step, dz)
            moved += step
        sup.set_phase("compliant_insertion")
