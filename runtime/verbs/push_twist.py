"""PUSH_TWIST: push a bayonet's lugs down its L-slots against the spring, twist to the stop, let the
spring lock them in the detent, and check the lock with a pull.

The controller knows the socket from the cell model (runtime/sim/contacts/bayonet.py: the slot
depth, the twist, the spring) and sees depth, turn, force and torque:

* seat (the PRESS): push at the mating speed until FORCETHR; the lugs must then be at the slot
  depth (within DEPTH_TOL_MM; a FORCETHR short of it is held for SETTLE_S first, never exceeded)
  — else ``short_push`` (the lugs on the socket's rim, or FORCETHR below the spring's force there);
* twist (the TWIST): keep the push until the lugs are under the horizontal leg's roof, then hold
  half of it, and turn in the locking sense until the torque reaches TORQTHR at the end wall; near
  the expected wall slowly and torque-bounded (_turn_step) — ``early_stop`` when it does before
  ANGLE − ANGLE_TOL_DEG (a wall met early, or ANGLE beyond the slot's twist), ``no_stop`` when
  ANGLE + ANGLE_TOL_DEG passes without it;
* lock: let off the twist, back off the push until the spring has lifted the lugs into the
  detent notch (the rise must be the leg's clearance + most of the detent), then check: a pull
  outward must reach CHECK_PULL_N and a small turn back CHECK_TORQUE_NM against the notch's
  walls — else ``not_locked``.
"""
from __future__ import annotations

import math

from runtime.verbs import common

DEPTH_TOL_MM = 0.3
ANGLE_TOL_DEG = 3.0
TWIST_DPS = 30.0            # the wrist roll's twist speed (the SIR-1's roll: 90°/s at most)
FINAL_DPS = 6.0             # ... and its final speed near a wall, as a screwdriver's downshift before its torque
CHECK_PULL_N = 5.0          # the lock check's pull (small against the cap's 40 g and the detent)
LOCK_TRAVEL_MM = 1.5        # the spring lifts the lugs leg clearance + detent (1.5 mm); a free cap comes up more
CHECK_TORQUE_NM = 0.1      # ... and its turn back
CHECK_TURN_DEG = 6.0        # a lug in the notch meets its side wall within this (the wrist roll's backlash and compliance included)
RELAXED_NM = 0.05           # the twist's torque let off to this before the push is
FEED_MM_PER_N = 0.005       # the axial admittance while twisting (the arm meets 15-50 N/mm)
SETTLE_S = 1.0              # FORCETHR short of the slot depth: the push goes on this long while the force is
                            # below FORCETHR (never above): a noisy reading on the spring's ramp reaches it early
                            # when the noise is near the margin (the UR5e's 0.7 N after the host's average,
                            # against push_twist.tal's FORCETHR 10 N over the spring's 9 N at the floor)
LEAD_MARGIN = 1.2           # near a wall the wrist's command leads its encoders by at most this x TORQTHR's worth
SLOW_MARGIN_DEG = 2.0       # ... from this much before the tolerance window of the nearer of ANGLE and the slot's stop


def seat(ex, prim, r) -> None:
    b = common.begin(ex, "push_twist", prim)
    s, io, spec, t_end, step = b.s, b.io, b.spec, b.t_end, b.step_mm
    push, settle_end = 0.0, None
    while True:
        io.move(dz_mm=-common.step_toward(step, push, prim.force_n) if push < prim.force_n else 0.0)
        w = common.cycle(ex, s, "push", spring_n=round(_spring(spec, io.depth_mm()), 3))
        push = -float(w[2])
        depth = r.depth_mm = io.depth_mm()
        seated = depth >= spec.slot_depth_mm - DEPTH_TOL_MM
        if depth > spec.slot_depth_mm + 2.0 or (push >= prim.force_n and seated):
            break
        if push >= prim.force_n and settle_end is None:   # short of the slot depth: see SETTLE_S
            settle_end = ex.cell.time_s() + SETTLE_S
        if settle_end is not None and ex.cell.time_s() >= settle_end:
            break
        common.check_deadline(ex, t_end, prim.timeout_s, "the push")
    if depth < spec.slot_depth_mm - DEPTH_TOL_MM or push < prim.force_n:
        common.fail(ex, s, "short_push", f"the push stopped at {depth:.2f} mm with {push:.1f} N, not at the slot "
                    f"depth {spec.slot_depth_mm:g} mm (the spring alone needs {spec.spring_force_at_depth_n:.1f} N "
                    f"there): the lugs are not in the slots' legs")
    s.notes["push_n"] = push


def twist(ex, prim, r) -> None:
    b = common.begin(ex, "push_twist", prim)
    s, io, spec, t_end = b.s, b.io, b.spec, b.t_end
    a0 = io.turn_deg()
    turned, torque = 0.0, 0.0
    under_roof = _under_roof_deg(spec)
    dturn, final = TWIST_DPS * ex.cell.cycle_s, FINAL_DPS * ex.cell.cycle_s
    # A wall is expected at ANGLE or at the slot's end, whichever is nearer: from a little before
    # it the turn is torque-bounded (_turn_step), so that one cycle's step cannot drive the lugs
    # into the wall far beyond TORQTHR (at 18.6 Hz the step is 1.6°, ~2.8 N·m over the roll servo).
    slow_from = min(prim.angle_deg, spec.twist_deg) - ANGLE_TOL_DEG - SLOW_MARGIN_DEG
    w = io.wrench()
    while True:
        push = -float(w[2])
        # the seat's push until the lugs are under the horizontal leg's roof (the spring, stronger than
        # half the push, would lift them back up the entry leg: a wall at ~2°), then half of it
        hold = prim.push_force_n if turned < under_roof else 0.5 * prim.push_force_n
        step = dturn if turned < slow_from else _turn_step(ex, io, final, LEAD_MARGIN * prim.torque_limit_nm)
        io.move(dz_mm=-FEED_MM_PER_N * (hold - push), dturn_deg=step)
        w = common.cycle(ex, s, "twist")
        torque = float(w[5])                              # the lugs' resistance to the locking turn
        turned = io.turn_deg() - a0
        if torque >= prim.torque_limit_nm or turned > prim.angle_deg + ANGLE_TOL_DEG + 2.0:
            break
        common.check_deadline(ex, t_end, prim.timeout_s, "the twist")
    r.depth_mm = io.depth_mm()
    if torque < prim.torque_limit_nm or turned < prim.angle_deg - ANGLE_TOL_DEG:
        _untwist(ex, s, turned, prim.torque_limit_nm)    # back to the entry legs: the part can come straight out
    if torque < prim.torque_limit_nm:
        common.fail(ex, s, "no_stop", f"turned {turned:.1f}° without meeting the stop (ANGLE {prim.angle_deg:g}°, "
                    f"the slot's twist {spec.twist_deg:g}°)")
    if turned < prim.angle_deg - ANGLE_TOL_DEG:
        common.fail(ex, s, "early_stop", f"the twist met a wall at {turned:.1f}° ({torque:.3f} N·m), before ANGLE "
                    f"{prim.angle_deg:g}° (the slot's twist is {spec.twist_deg:g}°)")
    ex._event("twisted", model="push_twist", angle_deg=round(turned, 2), torque_nm=round(torque, 4))
    _lock(ex, s, r)


def _under_roof_deg(spec) -> float:
    """The turn after which the lugs' leading edges are past the entry leg's edge, under the
    horizontal leg's roof (the cell model's slot), with ANGLE_TOL_DEG for the part's turn in the grasp."""
    return spec.entry_half_deg - math.degrees(spec.lug_width_mm / 2 / spec.r_lug_mm) + ANGLE_TOL_DEG


def _turn_step(ex, io, step: float, torque_nm: float) -> float:
    """This cycle's turn (signed as `step`, at most |step|) such that the command leads the encoders by
    no more than the roll servo needs to make `torque_nm`: against a wall the wrist then puts at most
    that torque through the part, whatever the cycle's length (the encoders sit before the roll's
    backlash and the grasp; the servo's torque is its stiffness times that lead)."""
    k = math.radians(ex.cell.robot.body.servo_stiffness_nm_rad.values[-1])     # N·m/rad -> N·m/°
    room = torque_nm / k - math.copysign(1.0, step) * io.lead_deg()
    return math.copysign(max(0.0, min(abs(step), room)), step)


def _untwist(ex, s, turned: float, torque_nm: float) -> None:
    """Turn back (less the wrist's lag) until the lugs meet the entry leg's wall, never forcing it
    beyond `torque_nm` (torque-bounded, _turn_step).
    It pushes as the seat did (the spring beaten): at the end wall the spring would otherwise lift
    the lugs into the detent notch, whose side wall stops the turn back, met at the twist's speed
    (0.70 N·m against TORQTHR 0.5 in one cycle when it turned back with the push let off)."""
    io = s.io
    io.retarget()
    back = TWIST_DPS * ex.cell.cycle_s
    a0 = io.turn_deg()
    hold = s.notes.get("push_n", 0.0)
    t_end = common.deadline(ex, 2.0 * turned / TWIST_DPS + 2.0)
    w = io.wrench()
    while a0 - io.turn_deg() < turned - ANGLE_TOL_DEG and ex.cell.time_s() < t_end:
        io.move(dz_mm=-FEED_MM_PER_N * (hold - -float(w[2])), dturn_deg=_turn_step(ex, io, -back, torque_nm))
        w = common.cycle(ex, s, "untwist")
        if -float(w[5]) > CHECK_TORQUE_NM:
            return


def _lock(ex, s, r) -> None:
    """Relax the twist, back off the push so that the spring lifts the lugs into the notch, then check:
    a pull outward and a small turn back must both meet the notch's walls."""
    io, spec = s.io, s.io.spec
    io.retarget()
    back = TWIST_DPS * ex.cell.cycle_s / 3
    w = io.wrench()
    for _ in range(int(5.0 / back)):              # the lugs off the end wall
        if float(w[5]) < RELAXED_NM:
            break
        io.move(dturn_deg=-back)
        w = common.cycle(ex, s, "release")
    step = 2.0 * ex.cell.cycle_s
    start = io.depth_mm()
    while -float(w[2]) > common.UNLOAD_N and start - io.depth_mm() < LOCK_TRAVEL_MM + 1.0:
        io.move(dz_mm=step)                        # the spring lifts the cap while the arm gives way
        w = common.cycle(ex, s, "release")
    lifted = start - io.depth_mm()
    pull, a0, reverse = 0.0, io.turn_deg(), 0.0
    while pull < CHECK_PULL_N and start - io.depth_mm() < LOCK_TRAVEL_MM + 1.0:
        io.move(dz_mm=common.step_toward(step, pull, CHECK_PULL_N))
        w = common.cycle(ex, s, "check")
        pull = float(w[2])                          # outward: the cap pulls the block up
    while pull >= CHECK_PULL_N and -float(w[5]) < CHECK_TORQUE_NM and a0 - io.turn_deg() < CHECK_TURN_DEG:
        io.move(dturn_deg=_turn_step(ex, io, -back, LEAD_MARGIN * CHECK_TORQUE_NM))   # against the notch's side wall
        w = common.cycle(ex, s, "check")
    reverse = -float(w[5])
    r.depth_mm = io.depth_mm()
    # the lugs up in the notch: the cap's end above the horizontal leg by most of the detent's rise
    in_notch = io.depth_mm() <= spec.slot_depth_mm - spec.leg_clearance_mm - spec.detent_mm / 2
    if pull < CHECK_PULL_N or reverse < CHECK_TORQUE_NM or not in_notch:
        common.fail(ex, s, "not_locked", f"the cap rose {lifted:.2f} mm to {io.depth_mm():.2f} mm when let go (in "
                    f"the detent: {spec.slot_depth_mm - spec.leg_clearance_mm - spec.detent_mm:g} mm), held {pull:.1f} N of pull and "
                    f"{reverse:.3f} N·m of turn back: the lugs are not in the detent")
    ex._event("locked", model="push_twist", lifted_mm=round(lifted, 3), pull_n=round(pull, 2),
              turn_back_nm=round(reverse, 4))
    _relax(ex, s)


def _relax(ex, s) -> None:
    """After the check, undo its turn and pull (the gripper lets go of an unloaded part)."""
    io = s.io
    io.retarget()
    step = 1.0 * ex.cell.cycle_s
    for _ in range(int(3.0 / step)):
        w = io.wrench()
        if float(w[2]) < common.UNLOAD_N and abs(float(w[5])) < RELAXED_NM:
            return
        io.move(dz_mm=-step if float(w[2]) >= common.UNLOAD_N else 0.0,
                dturn_deg=step if -float(w[5]) >= RELAXED_NM else 0.0)
        common.cycle(ex, s, "relax")


def _spring(spec, depth: float) -> float:
    return 0.0 if depth < spec.spring_start_mm else spec.spring_preload_n + spec.spring_rate_n_mm * (depth - spec.spring_start_mm)
