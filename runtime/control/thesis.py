"""The thesis's corrected insertion algorithm (§5.3.3, Fig 5.5/5.6, Appendix G).

Reading of the thesis, step by step (its numbering, corrected version):

1. Guarded motion along the insertion direction until Fz reaches Fz_th1 or the
   target depth.  2. At the target depth: stop.  3. Fz >= Fz_th1 means a
   two-point contact.  4. Repeat a correction round - first the lateral forces
   Fx, Fy (one fine-motion step each, both axes at once), then the moments
   Mx, My (one rotation step each) - until the lateral forces are small or the
   repetition count reaches max_rep (Appendix G: j >= 3).  5. If Fz fell below
   Fz_th2, resume step 1.  6. If nothing needed correcting, or max_rep was
   reached, and Fz is still above Fz_th2: wedging recovery - rotate back and
   forth by one step and pull back one Z step, repeated while Fz stays above
   Fz_th2 (Appendix G: while Fz <= -4 and j <= 6).  7. Go to step 1.

Where this differs from the listing, and why:

* Signs.  The listing reads the sensor in its own frame, which R_S^B =
  diag(-1, -1, 1) turns by 180° about z against the robot axes, so it moves
  +X when Fx >= th.  Here the wrench is in {H} (see io.py) and every
  correction moves the peg along the force *on the peg*, i.e. along -wrench:
  the same physical rule.
* Compensating translation.  The listing pairs each wrist step (joint 4 or 5,
  0.18°) with one X or Y step.  A 0.18° turn about a wrist about 95 mm above
  the tip moves the tip by 0.3 mm - one X step - so the pair is a rotation of
  the peg about its tip, which "overcomes the force that arises from the
  angular correction".  Our move() already rotates about the tip, so the
  compensation is built in and the strategy sends the rotation alone.
* The shake.  The listing's 'R' and 'r' moves are joint 5 +1 and joint 4 -1,
  which would drift the tilt by one step per pass; the text says "rotated by
  a small angle back and forth", so here it is +step then -step.  The axis
  is joint 4's pitch (the listing's 'r'), the one turn of the peg's axis the
  5-DOF SIR-1 really makes: at the thesis cell's holes the arm's vertical
  plane holds {H} x, so joint 4 turns the peg about {H} y (dry).  A roll of
  joint 5 turns the peg about its own axis and does not shake it at all, and
  a turn about {H} x is out of the arm's reach (0.000° of true rotation was
  measured for a +0.18° command about x).
* The angular correction of Mx.  The listing corrects both moments with
  wrist steps, each paired with a compensating translation; about {H} x the
  arm has no joint.  When the cell says so (the mating IO's `turns_about`
  and `grip_lever_mm`, the part pivoting in the pads), the x step is made by
  the compensating translation alone: the hand shifts -L·0.18° along y
  (0.1 mm for PEG3's L = 32.5 mm) and the part, held at its tip by the bore,
  turns the 0.18° about x in the fingers.  Without them the command is made
  only as far as the arm can (SimMatingIO.unreachable_deg keeps the rest).
* "Nothing needed correcting" is the text's "lateral forces are small"; the
  listing tests only the angular pass's flag (m), a slip.
* Step sizes are Table 5.1's (0.3 mm X, 1.0 mm Y, 0.5 mm Z, 0.18°); the
  listing's Z entries are twice the table's.  Each fine-motion step runs at the
  plan's speed over as many control cycles as it needs (the SIR-1 took one
  serial command per step); the guarded descent moves speed·cycle per cycle,
  capped at the Z step, and reads the sensor every cycle.
* Lost hole.  The listing has no check; the text aborts "if the peg leaves
  the hole": here, when a pull-back takes the tip above the hole entrance.
* TIMEOUT.  The listing loops forever on a hopeless wedge; here the plan's
  timeout ends it with failure "timeout" (MATFAIL).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .supervisor import Abort, SupervisedStrategy, Supervisor
from .yaw import YawRule


@dataclass(frozen=True)
class FineMotion:
    """Table 5.1: the smallest step of each Cartesian direction."""
    x_mm: float = 0.3
    y_mm: float = 1.0
    z_mm: float = 0.5
    rot_deg: float = 0.18


def _pivot_lever(io) -> float:
    """The lever (mm) of the part's pivot in the fingers when the arm cannot
    turn it about {H} x, else 0."""
    lever = getattr(io, "grip_lever_mm", None)
    return float(lever) if lever and "x" not in getattr(io, "turns_about", ("x", "y")) else 0.0


def _beyond(value: float, threshold: float) -> int:
    """+1 / -1 when value is at or beyond +threshold / -threshold, else 0."""
    if value >= threshold:
        return 1
    if value <= -threshold:
        return -1
    return 0


class ThesisInsert(SupervisedStrategy):
    name = "thesis"
    PARAMS = FineMotion                # what a [strategies.thesis] table may set (strategy_params.py)

    def __init__(self, steps: FineMotion = FineMotion()):
        self.steps = steps

    def _insert(self, sup: Supervisor, p) -> str:
        st = self.steps
        v = p.speed_mm_s
        # A rotation step takes as long as an X step (both are 1-3 motor steps).
        w_rot = v * st.rot_deg / st.x_mm
        dz_cycle = min(st.z_mm, v * sup.dt)
        yaw = YawRule.of(sup.io, p)             # a pin pattern: the third pass of step 4 (yaw.py)
        touched = False
        while True:
            # Step 1: guarded motion into the hole.
            sup.set_phase("guarded_descent" if touched else "approach")
            while True:
                w = sup.read()
                push = -w[2]
                left = p.depth_mm - sup.depth()
                if left <= 1e-6:
                    return f"depth {sup.depth():.2f} mm reached"
                if push >= p.fz_th1_n:
                    break
                if push >= p.fz_th2_n and not touched:
                    touched = True
                    sup.set_phase("guarded_descent")
                sup.move(dz=-min(dz_cycle, left))
            touched = True

            # Steps 4-6: correction rounds, counted by j.
            j = 0
            while True:
                corrected = False
                sx, sy = _beyond(-w[0], p.fx_th_n), _beyond(-w[1], p.fy_th_n)
                if sx or sy:
                    sup.set_phase("lateral_correction")
                    sup.count("lateral")
                    w = sup.ramp(dx=sx * st.x_mm, dy=sy * st.y_mm,
                                 speed_mm_s=v, rot_speed_deg_s=w_rot)
                    corrected = True
                srx, sry = _beyond(-w[3], p.mx_th_nm), _beyond(-w[4], p.my_th_nm)
                if srx or sry:
                    sup.set_phase("angular_correction")
                    sup.count("angular")
                    drx, dy = srx * st.rot_deg, 0.0
                    lever = _pivot_lever(sup.io)
                    if drx and lever:       # x: the compensating translation alone (module notes)
                        drx, dy = 0.0, -lever * math.radians(drx)
                    w = sup.ramp(dy=dy, drx=drx, dry=sry * st.rot_deg,
                                 speed_mm_s=v, rot_speed_deg_s=w_rot)
                    corrected = True
                drz = yaw.step(w) if yaw is not None else 0.0
                if drz:
                    sup.set_phase("yaw_correction")
                    sup.count("yaw")
                    w = sup.ramp(drz=drz, speed_mm_s=v, rot_speed_deg_s=w_rot)
                    corrected = True
                j += 1
                if -w[2] <= p.fz_th2_n:
                    break                       # step 5: resume the descent
                if j >= p.max_rep or not corrected:
                    self._recover_wedge(sup, p, j, w_rot)
                    break                       # step 7
            # back to step 1

    def _recover_wedge(self, sup: Supervisor, p, j: int, w_rot: float) -> None:
        """Pull back and shake while Fz stays above Fz_th2, as the listing:
        the count j carries on from the correction rounds up to 2·max_rep."""
        st = self.steps
        v = p.speed_mm_s
        sup.set_phase("wedge_recovery")
        sup.count("wedge_recovery")
        w = sup.read()
        while -w[2] > p.fz_th2_n and j <= 2 * p.max_rep:
            sup.ramp(dry=st.rot_deg, speed_mm_s=v, rot_speed_deg_s=w_rot)    # joint-4 pitch ('r')
            sup.ramp(dry=-st.rot_deg, speed_mm_s=v, rot_speed_deg_s=w_rot)
            w = sup.ramp(dz=st.z_mm, speed_mm_s=v, rot_speed_deg_s=w_rot)
            if sup.depth() < 0.0:
                raise Abort("lost_hole", "wedge recovery pulled the peg out of "
                            "the hole: operator assistance needed")
            j += 1
