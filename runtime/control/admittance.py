"""Admittance insertion with active tilt alignment, hole search and
force-limited wedge relief - what a modern engineer would put in place of the
thesis's threshold rules.

Every cycle the servo target moves in proportion to the wrench error
(velocity ∝ force error, a discrete admittance):

* axial: track a small push F_d = 0.75·Fz_th1 (6 N for the thesis's 8 N):
  approach at the plan's speed, then descend while the push is below F_d and
  back off when it is above;
* lateral: move along the lateral force on the peg, driving Fx, Fy to zero -
  the peg follows the chamfer and centres in the bore;
* tilt: turn about the tip along the moment on the peg, driving it to zero -
  the active form of an RCC's compliance centre at the tip, which is what
  keeps the tilt under Whitney's C/μ.  At the entrance the push sits on the
  rim, a lever r from the tip; that moment says where the rim touches, not how
  the peg leans, so there the moment is taken about the rim contact instead
  (see _alignment_moment);
* search: a peg that lands on the top face beside the chamfer stalls at depth
  ~0 with its rim carrying the push; the moment (M = r × F) says where the rim
  touches, so the hole is the other way: slide that way with a light push,
  and spiral if that finds nothing;
* wedge relief: a stall in the bore with the push at F_d is a wedge; back off
  a little with the push relieved so the compliance can re-align, then go
  on.  Too many reliefs without progress: "wedge" (or "jam" when the lateral
  force stays up).

Gains from the geometry and the stiffness: the arm meets the hole at 15-50
N/mm (the sim's servo arm; a soft geared arm of the thesis's kind).  A
per-cycle admittance step g·ΔF against a stiffness k changes the force by
g·k·ΔF, so g·k must stay below 1 for a monotone, stable loop; with g = 0.5/k_max
the loop gain is 0.5 on the stiffest arm and the force settles in a few
cycles, slower on softer arms.  The radial clearance (D - d)/2 = 16.5 µm is far
smaller than a cycle's step, so in the bore the lateral loop only unloads the
walls; the chamfer (1 mm) is what it has to cross, at a few mm/s.  Whitney's
two-point contact comes at l = (D - d)/θ (1.9 mm for 1°), so a 1° tilt must be
aligned within about 2 mm of engagement: the descent slows while the moment
is large (speed / (1 + |M|/M_ref), |M| above the sensor's own floor at the tip)
so the tilt loop (up to 5 °/s) keeps ahead.

The peg diameter and the chamfer come from the parameters' peg_d_mm and
chamfer_mm when the plan carries them, else the thesis parts' (params.py).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from .params import geometry
from .supervisor import Abort, SupervisedStrategy, Supervisor
from .yaw import YawRule


@dataclass(frozen=True)
class AdmittanceGains:
    k_axial_max_n_mm: float = 50.0      # stiffest arm expected along z
    k_axial_min_n_mm: float = 15.0      # softest: the robot's depth runs ahead of the tip by push/k
    k_lateral_max_n_mm: float = 20.0    # ... sideways at the tip: the grasp pivots, 4-25 N/mm (runtime.sim.bench)
    k_tilt_max_nm_deg: float = 2.0      # ... in tilt at the tip
    loop_gain: float = 0.5              # g·k on the stiffest arm, per cycle of at least settle_s
    # The arm answers a command in a few ms (its servos), so the gain per cycle holds for
    # cycles that long; a faster loop (the UR5e's 500 Hz) keeps the gain per second instead:
    # 0.5 per 2 ms cycle acts on readings that lag the command by more than a cycle and
    # chatters (measured on the simulated UR5e: 40 s and 22 N for a 0.3 mm offset, against
    # 4.6 s and 4 N with the gain per second of 240 Hz).
    settle_s: float = 1.0 / 240.0
    push_ratio: float = 1.0             # F_d = push_ratio · Fz_th1: a peg turning in the pads
                                        # needs the whole 8 N to slide (0.75 crawled at ~0.2 mm/s)
    contact_n: float = 1.0              # first contact
    # The plan's SPEED is a promise in contact too: every speed below is
    # capped at it (_Run.__init__), so a SPEED of 5 mm/s is never exceeded.
    contact_speed_mm_s: float = 10.0
    lateral_speed_mm_s: float = 5.0
    tilt_speed_deg_s: float = 5.0
    back_speed_mm_s: float = 5.0        # fastest retreat when pushed too hard
    force_deadband_n: float = 0.2       # 2 sensor counts
    moment_deadband_nm: float = 0.004   # 2 sensor counts
    # The lateral and tilt loops act on a low-passed wrench (first order,
    # this weight per cycle: ~15 ms at 240 Hz): the frame change to the tip
    # turns force noise into moment noise of ~0.01 N·m, as big as the
    # alignment moments.  The axial loop takes the raw push (it must be quick).
    filter_weight: float = 0.25
    moment_ref_nm: float = 0.1          # descent halves at this moment (0.03 before the grasp could
                                        # pivot: the parts' own tilt then had to be turned out first)
    # ... above this floor: what the low-passed moment at the tip reads with nothing to align,
    # the sensor's noise (σ 0.5 counts) and drift (±1 count) on every channel carried to the tip
    # (0.0056 N·m median, 0.0082 p99 in a free bore, the thesis cell at 74.2 Hz). Slowing for
    # it cost 7 % of the speed over the whole bore (4.67 of 5 mm/s).
    moment_floor_nm: float = 0.01
    # Feed-forward descent: the force loop's step g·ΔF is per cycle, so alone it
    # descends at g·F_d·rate (1.1 mm/s at the cell's 18.6 Hz). Below this share
    # of F_d the peg also moves down at the contact speed, fading from there to
    # nothing at F_d: the speed of a free bore no longer depends on the loop rate.
    feedforward_push_ratio: float = 0.75
    # Pivot in the grasp: about an {H} axis the arm cannot turn the part about
    # (the 5-DOF SIR-1: {H} x at BLOCKS_SIDE4; io.turns_about says), the part
    # still turns about its tip, held by the bore, when the hand shifts
    # sideways: it pivots in the pads. A shift dy = -L·dθx turns it by dθx
    # (L: io.grip_lever_mm). The gain is from the pads' tilt stiffness seen at
    # the tip: 0.1 N·m/deg over L = 32.5 mm is ~0.18 N·m per mm of shift.
    k_pivot_max_nm_mm: float = 0.15
    max_tilt_deg: float = 2.5           # alignment never turns the peg further than this
    stall_s: float = 0.3                # no progress this long at full push: stalled
    stall_mm: float = 0.05
    relief_mm: float = 0.3
    # Reliefs without 0.5 mm of progress before "wedge"/"jam". A tilt near 2° (±2 mm / ±2°, in
    # the grasp) is turned out a little at each relief: 12 gave up on 6 of 62 such trials
    # (commit 96d3685); all 6 re-run with 40 inserted, after 13-29, in 19-39 s. A true wedge costs
    # ~0.4 s a relief at the cell's 18.6 Hz (the stall and the back-off), within the timeout.
    max_reliefs: int = 40
    face_depth_mm: float = 0.4          # a stall shallower than this is on the top face
                                        # (the cell's chamfers are 0.5-1 mm deep)
    search_force_ratio: float = 0.4     # push while searching, of F_d
    search_speed_mm_s: float = 4.0
    search_pitch_mm: float = 0.5        # spiral pitch: under the chamfer width
    search_radius_mm: float = 3.0       # beyond this the hole is lost
    search_block_n: float = 3.0         # a lateral force this big against the way blocks a leg
    search_drop_mm: float = 0.1         # the tip dropping this much: the chamfer is found
    # A pin pattern stalled on the face (the entrance's three-point state: one pin in its
    # chamfer, centred by it, the other off its hole by the pattern's yaw, 2·s·ψ across the
    # pattern, 0.52 mm for the FORK at 1°, beyond its 0.5 mm chamfer): a turn about the
    # hole axis carries the pin on the face across its hole's mouth (_pin_sweeps). The pin
    # farthest from the pivot crosses a chamfer width in no fewer than this many cycles,
    # so the light push has the cycles to drop it in; 4 cycles of the sensor's ±0.1 N noise
    # average to well under the 0.1 mm drop that ends the search.
    sweep_cycles_per_chamfer: float = 4.0
    sweep_loaded_ratio: float = 0.5     # the push acts past half a pin's lever: that pin carries it
                                        # (both on the face share it: lever ~0; one alone: ~s)


class AdmittanceInsert(SupervisedStrategy):
    name = "admittance"
    PARAMS = AdmittanceGains           # what a [strategies.admittance] table may set (strategy_params.py)

    def __init__(self, gains: AdmittanceGains = AdmittanceGains()):
        self.g = gains

    def _insert(self, sup: Supervisor, p) -> str:
        return _Run(sup, p, self.g).insert()


class _Run:
    """One insertion's state."""

    def __init__(self, sup: Supervisor, p, g: AdmittanceGains):
        v = p.speed_mm_s
        # No motion in contact faster than the plan's SPEED, along or across the axis.
        g = replace(g, contact_speed_mm_s=min(g.contact_speed_mm_s, v),
                    lateral_speed_mm_s=min(g.lateral_speed_mm_s, v),
                    back_speed_mm_s=min(g.back_speed_mm_s, v),
                    search_speed_mm_s=min(g.search_speed_mm_s, v))
        self.sup, self.p, self.g = sup, p, g
        dt = sup.dt
        self.dt = dt
        self.f_d = g.push_ratio * p.fz_th1_n
        gain = g.loop_gain * min(1.0, dt / g.settle_s)       # per cycle (see settle_s)
        self.gz = gain / g.k_axial_max_n_mm                  # mm per N per cycle
        self.gxy = gain / g.k_lateral_max_n_mm
        self.grot = gain / g.k_tilt_max_nm_deg               # deg per N·m per cycle
        self.v = p.speed_mm_s
        self.tilt = np.zeros(2)                               # alignment so far (deg)
        self.r = geometry(p, "peg_d_mm") / 2
        # Deeper than this (as the robot counts depth, ahead of the tip by the
        # push over the arm's stiffness) the rim is past the chamfer even with
        # the peg tilted.
        self.entrance_mm = (geometry(p, "chamfer_mm") + self.r * math.sin(math.radians(g.max_tilt_deg))
                            + self.f_d / g.k_axial_min_n_mm)
        self.reliefs = 0
        self.best_depth = -math.inf
        self.relief_depth = -math.inf
        self.stall_n = max(2, int(round(g.stall_s / dt)))
        self.history: deque = deque(maxlen=self.stall_n)
        self.wf: Optional[np.ndarray] = None                  # low-passed wrench
        self.yaw = YawRule.of(sup.io, p)                      # a pin pattern's turn about the axis
        self._yawing = False

    # -- the main loop ------------------------------------------------------
    def insert(self) -> str:
        sup, p, g = self.sup, self.p, self.g
        sup.set_phase("approach")
        while True:
            w = sup.read()
            depth = sup.depth()
            if depth >= p.depth_mm - 1e-6:
                return f"depth {depth:.2f} mm reached"
            push = -w[2]
            if sup.phase == "approach":
                if push < g.contact_n:
                    sup.move(dz=-min(self.v * self.dt, p.depth_mm - depth))
                    continue
                sup.set_phase("compliant_insertion")
            self.best_depth = max(self.best_depth, depth)
            self.history.append((depth, push))
            stalled = self._stalled()
            if stalled and depth < g.face_depth_mm:
                self._search(w)
                self.history.clear()
                continue
            if stalled:
                self._relieve(w)
                self.history.clear()
                continue
            self._comply(w, depth, self.f_d)

    # -- one admittance cycle -------------------------------------------------
    def _filtered(self, w: np.ndarray) -> np.ndarray:
        self.wf = w.copy() if self.wf is None else self.wf + self.g.filter_weight * (w - self.wf)
        return self.wf

    def _comply(self, w: np.ndarray, depth: float, f_d: float, tilt: bool = True) -> None:
        g, dt = self.g, self.dt
        push = -w[2]
        w = self._filtered(w)
        m = float(np.hypot(w[3], w[4]))
        v_down = g.contact_speed_mm_s / (1.0 + max(0.0, m - g.moment_floor_nm) / g.moment_ref_nm)
        fade = (1.0 - g.feedforward_push_ratio) * f_d
        ff = v_down * dt * min(1.0, max(0.0, (f_d - push) / fade)) if fade > 0.0 else 0.0
        dz = -float(np.clip(max(self.gz * (f_d - push), ff), -g.back_speed_mm_s * dt, v_down * dt))
        dz = max(dz, -(self.p.depth_mm - depth))
        f = -w[:2]                                   # lateral force on the peg
        f = np.where(np.abs(f) > g.force_deadband_n, f, 0.0)
        dxy = self.gxy * f
        n_xy = float(np.hypot(*dxy))
        if n_xy > g.lateral_speed_mm_s * dt:         # the speed across the axis, not per component
            dxy = dxy * (g.lateral_speed_mm_s * dt / n_xy)
        drot = np.zeros(2)
        if tilt:
            mo = self._alignment_moment(w, depth)
            mo = np.where(np.abs(mo) > g.moment_deadband_nm, mo, 0.0)
            drot = np.clip(self.grot * mo, -g.tilt_speed_deg_s * dt, g.tilt_speed_deg_s * dt)
            drot = np.clip(self.tilt + drot, -g.max_tilt_deg, g.max_tilt_deg) - self.tilt
            self.tilt += drot
        if tilt and depth >= self.entrance_mm:
            dxy = dxy + self._pivot(w, dt)
            n_xy = float(np.hypot(*dxy))
            if n_xy > g.lateral_speed_mm_s * dt:     # the two together within SPEED too
                dxy = dxy * (g.lateral_speed_mm_s * dt / n_xy)
        drz = self.yaw.comply(w, dt) if self.yaw is not None else 0.0
        if drz and not self._yawing:
            self.sup.count("yaw")                    # one correction: a spell of turning
        self._yawing = bool(drz)
        self.sup.move(dxy[0], dxy[1], dz, drot[0], drot[1], drz)

    def _pivot(self, w: np.ndarray, dt: float) -> np.ndarray:
        """The hand's sideways shift that turns the part about its tip in the
        fingers, for the axes the arm cannot turn it about (see the gains)."""
        io, g = self.sup.io, self.g
        axes = getattr(io, "turns_about", ("x", "y"))
        if getattr(io, "grip_lever_mm", None) is None or len(axes) == 2:
            return np.zeros(2)
        mo = -w[3:5]
        mo = np.where(np.abs(mo) > g.moment_deadband_nm, mo, 0.0)
        gain = g.loop_gain / g.k_pivot_max_nm_mm              # mm per N·m per cycle
        # turning by +dθ about x moves the grip by -L·dθ along y; about y by +L·dθ along x
        shift = np.array([gain * mo[1] if "y" not in axes else 0.0,
                          -gain * mo[0] if "x" not in axes else 0.0])
        n = float(np.hypot(*shift))
        cap = g.lateral_speed_mm_s * dt
        return shift * (cap / n) if n > cap else shift

    def _alignment_moment(self, w: np.ndarray, depth: float) -> np.ndarray:
        """The moment on the peg that says how to turn it (N·m, about x, y).

        In the bore: the moment about the tip.  At the entrance the push is
        carried by the rim, at a lever r from the tip; that moment says where
        the rim touches, not how the peg is tilted (complying with it would
        tip the peg further over).  There the moment is taken about the rim
        contact, which leaves only what the peg's other side - against the
        bore's edge - adds: the true alignment moment.  The rim touches where
        the moment about the tip points to: u = (-My, Mx)/|M| (on the peg)."""
        mo = -w[3:5]
        if depth >= self.entrance_mm:
            return mo
        m = float(np.hypot(*mo))
        push = -w[2]
        if push <= 0.0 or 1000.0 * m / push < 0.25 * self.r:
            return np.zeros(2)          # no clear rim lever: nothing to go on
        u = np.array([-mo[1], mo[0], 0.0]) / m
        f_peg = -w[:3]
        # M_rim = M_tip - (r u) x F  (lever in mm, hence 1e-3 to N·m)
        return mo - 1e-3 * np.cross(self.r * u, f_peg)[:2]

    # -- stalls -----------------------------------------------------------------
    def _stalled(self) -> bool:
        h = self.history
        if len(h) < self.stall_n:
            return False
        progress = h[-1][0] - h[0][0]
        pushing = min(ph for _, ph in h) >= 0.8 * self.f_d
        return pushing and progress < self.g.stall_mm

    def _relieve(self, w: np.ndarray) -> None:
        """Back off a little, push relieved, compliance on; count it."""
        sup, g = self.sup, self.g
        if self.best_depth > self.relief_depth + 0.5:
            self.reliefs = 0                         # progress since the last relief
        self.relief_depth = self.best_depth
        self.reliefs += 1
        if self.reliefs > g.max_reliefs:
            lateral = float(np.hypot(w[0], w[1]))
            kind = "jam" if lateral >= max(self.p.fx_th_n, self.p.fy_th_n) else "wedge"
            raise Abort(kind, f"stuck at {sup.depth():.2f} mm after {g.max_reliefs} reliefs "
                        f"(|Fxy| = {lateral:.1f} N, Fz = {w[2]:.1f} N)")
        sup.set_phase("wedge_recovery")
        sup.count("wedge_recovery")
        n = max(1, int(math.ceil(g.relief_mm / (g.back_speed_mm_s * self.dt))))
        for _ in range(n):
            w = sup.read()
            self._comply(w, sup.depth(), 0.0)        # track zero push: compliance re-aligns
            sup.move(dz=g.relief_mm / n)
        sup.set_phase("compliant_insertion")

    def _search(self, w: np.ndarray) -> None:
        """The rim sits on the top face: slide towards the hole, then spiral."""
        sup, g = self.sup, self.g
        sup.set_phase("search")
        sup.count("search")
        self._search_start = sup.depth()
        self._here = np.zeros(2)
        # M = r × F with F = (0, 0, push) up on the peg: the rim touches at
        # u = (-My, Mx)/|M| of the moment on the peg, so the hole lies at -u.
        if self._pin_sweeps():
            return
        mo = -w[3:5]
        u = np.array([-mo[1], mo[0]])
        u = u / max(float(np.linalg.norm(u)), 1e-12)
        if self._go_to(-u * g.search_radius_mm) or self._go_to(np.zeros(2)):
            return
        theta, r = 0.0, 0.0
        step = g.search_speed_mm_s * self.dt
        while r < g.search_radius_mm:
            r = g.search_pitch_mm * theta / (2 * math.pi)
            if self._go_to(np.array([r * math.cos(theta), r * math.sin(theta)])):
                return
            theta += step / max(r, g.search_pitch_mm / 4)
        raise Abort("lost_hole", f"no hole within {g.search_radius_mm:g} mm of the landing point")

    def _go_to(self, target: np.ndarray) -> bool:
        """Slide to `target` (relative to where the search began) with a light
        push; True as soon as the tip drops (into the chamfer)."""
        sup, g, dt = self.sup, self.g, self.dt
        f_search = g.search_force_ratio * self.f_d
        step = g.search_speed_mm_s * dt
        while True:
            w = sup.read()
            self._filtered(w)
            depth = sup.depth()
            if depth > self._search_start + g.search_drop_mm or depth >= self.p.depth_mm:
                sup.set_phase("compliant_insertion")
                return True
            d = target - self._here
            dist = float(np.linalg.norm(d))
            if dist < 1e-9:
                return False
            # Blocked: a big lateral force on the peg (-reading) that this
            # way would only push harder; a way out of it stays open.
            f_peg = -w[:2]
            if float(np.hypot(*f_peg)) > g.search_block_n and float(f_peg @ d) < 0.0:
                return False                         # give this leg up
            if dist > step:
                d = d * (step / dist)
            self._here = self._here + d
            dz = -float(np.clip(self.gz * (f_search + w[2]), -g.back_speed_mm_s * dt, self.v * dt))
            sup.move(d[0], d[1], dz)

    # -- a pin pattern: one pin on the face ---------------------------------------
    def _pin_sweeps(self) -> bool:
        """A pin pattern stalled at the entrance: turn it about the hole axis until the tip
        drops (True), before the slide and spiral of one peg. Which turn the wrench says:
        * the pair force of a yaw (|Mz| at the yaw rule's threshold, both pins on their
          chamfers pushed opposite ways): about the pattern's centre, along -Mz first;
        * one pin carrying the push (the three-point state, the other in its chamfer):
          about the pin in the hole, then about the loaded one. A vertical push F on the
          part at (px, py) is a moment on it of (py·F, -px·F): that says where it acts;
        * neither (both pins on the face): about the centre, both ways."""
        pins = tuple(getattr(self.sup.io, "pin_pattern_mm", ()) or ())
        if self.yaw is None or len(pins) < 2:
            return False
        w = self.wf if self.wf is not None else self.sup.read()
        push = -float(w[2])
        centre = np.zeros(2)
        if abs(float(w[5])) >= self.yaw.mz_th_nm or push <= 0.0:
            return self._sweep_about(centre, -1.0 if w[5] > 0 else 1.0)
        at = np.array([float(w[4]), -float(w[3])]) * 1000.0 / push       # (px, py), mm
        loaded = max(pins, key=lambda q: float(np.dot(q, at)))
        if float(np.dot(loaded, at)) < self.g.sweep_loaded_ratio * float(np.dot(loaded, loaded)):
            return self._sweep_about(centre, 1.0)
        pivot = min((q for q in pins if q is not loaded), key=lambda q: float(np.dot(q, at)))
        return self._sweep_about(np.array(pivot), 1.0) or self._sweep_about(np.array(loaded), 1.0)

    def _sweep_speed(self, reach_mm: float) -> float:
        """deg/s: the farthest pin crosses a chamfer width in sweep_cycles_per_chamfer cycles,
        and never faster than the search speed (itself within the plan's SPEED)."""
        v = min(self.g.search_speed_mm_s, geometry(self.p, "chamfer_mm") / (self.g.sweep_cycles_per_chamfer * self.dt))
        return math.degrees(v / max(reach_mm, 1e-9))

    def _sweep_about(self, pivot: np.ndarray, first: float) -> bool:
        """Turn the part about `pivot` (mm from the pattern's centre, {H}) to ψ along `first`
        (±1), then to the other side, then back (ψ the yaw rule's bound), with the light push;
        True when the tip drops. The centre stays on the circle about the pivot:
        c = pivot + R(ψ)(-pivot)."""
        sup, g, dt, yaw = self.sup, self.g, self.dt, self.yaw
        assert yaw is not None                   # only a pin pattern's search turns (it has a yaw rule)
        pattern = getattr(self.sup.io, "pin_pattern_mm")      # a pin pattern's IO (runtime/sim/mating_io.py)
        reach = max(float(np.linalg.norm(q - pivot)) for q in map(np.array, pattern))
        step = self._sweep_speed(reach) * dt
        f_search = g.search_force_ratio * self.f_d
        psi = 0.0
        sup.set_phase("yaw_correction")
        sup.count("yaw")

        def centre(a: float) -> np.ndarray:
            c, s = math.cos(math.radians(a)), math.sin(math.radians(a))
            return pivot + np.array([[c, -s], [s, c]]) @ (-pivot)

        for target in (first * yaw.max_deg, -first * yaw.max_deg, 0.0):
            while abs(target - psi) > 1e-9:
                w = sup.read()
                self._filtered(w)
                if sup.depth() > self._search_start + g.search_drop_mm or sup.depth() >= self.p.depth_mm:
                    sup.set_phase("compliant_insertion")
                    return True
                d = float(np.clip(target - psi, -step, step))
                dxy = centre(psi + d) - centre(psi)
                psi += d
                yaw.turned_deg += d
                self._here = self._here + dxy
                dz = -float(np.clip(self.gz * (f_search + w[2]), -g.back_speed_mm_s * dt, self.v * dt))
                sup.move(dxy[0], dxy[1], dz, 0.0, 0.0, d)
        return False
