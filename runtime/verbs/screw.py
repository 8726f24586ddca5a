"""SCREW: run a bolt down its thread in wrist-roll strokes, to TORQTHR with the head seated.

Each SCREW primitive is one stroke of the wrist roll (the planner splits the run-down within
the roll's range: turn, release, turn back, regrasp). In a stroke the roll turns in the
tightening sense (about the axis into the hole) at RUNDOWN_DPS, and at FINAL_DPS once the
depth is within a pitch of the seat or the torque past a tenth of TORQTHR (a nutrunner's
two stages); near TORQTHR each cycle's turn is cut so that the torque's rise over it (the
clamp slope, measured and at least the joint's) cannot carry it more than OVERSHOOT past
TORQTHR, and every turn so that |M| at the sensor stays within the cell's torque_limit. The arm feeds along the axis by the pitch per turn, corrected so that it pushes
with the primitive's push force (an admittance on the axial reading). The controller sees
torque, angle and depth (runtime/sim/contacts/thread.py is the thread). The depth is counted from
where the thread caught (screw_depth.py: the encoders' depth of the tip's rest on the first flank,
fitted from the run-down's start), so the grasp's axial error (±0.5 mm) is not in it; until the
thread has caught it is the encoders' with the nominal grasp. The admittance gains are per cycle,
cut where the reading lags several cycles (common.gain_scale), and every torque level the verb acts
on stands above the reading's noise (snug_nm). It ends:

* ``ok`` — TORQTHR reached within DEPTH_TOL_MM of the seat (Epson's ScrewTighten checks the
  depth at the torque likewise); the strokes the plan has left do nothing;
* ``cross_thread`` — TORQTHR reached short of the window after a rise over turns (galled
  flanks, a jam), where a seat's takes the joint's clamp angle (thread.verdict);
* ``seated_high`` / ``seated_deep`` — TORQTHR reached with a seat's rise short of the window
  or past it: the head seated elsewhere than DEPTH;
* ``bottomed`` — reached at the hole's floor, short of the seat;
* ``torque_limit`` — a further turn would pass the cell's torque_limit (|M| at the sensor, the
  lower of the cell model's limit and the sensor's range) before TORQTHR: over-torque, stopped short;
* ``no_engagement`` — 1.25 turns without the advance a thread gives (the pitches differ);
* ``stripped`` — the torque collapsed after it had risen, and stays low while turning;
* ``grasp_slip`` — the torque flat at a plateau short of TORQTHR while the wrist turns on and
  the bolt does not advance (what the grasp carries, 2·μ·F_grip·r, is reached);
* ``no_torque`` — the last stroke ended without the torque.
The torque is never driven beyond TORQTHR (the checker keeps TORQTHR within the cell's
torque_limit and the sensor's range, and every cycle checks both).
"""
from __future__ import annotations

import math

import numpy as np

from runtime.host_filter import HOST_AVERAGE_S, reading_sigma
from runtime.sim.contacts.mount import grip_torque_nm
from runtime.sim.contacts.thread import SNUG, STRIP_DEG, verdict
from runtime.verbs import common, screw_depth

RUNDOWN_DPS = 180.0
FINAL_DPS = 60.0             # the clamp builds ~0.03 N·m/° past seating: ~1 % of TORQTHR a cycle
DEPTH_TOL_MM = 0.5
FEED_MM_PER_N = 0.01         # the axial admittance per cycle (the arm meets 15-50 N/mm), times common.gain_scale
# Across the axis the arm yields to the thread too (an admittance on the lateral reading, as a
# nutrunner's floating spindle): the bolt is held off the wrist's roll axis by the grasp error and the
# thread holds it on the hole's, so a stiff wrist turning about its own axis would drag it sideways
# (2·e·sin(θ/2) against the grasp's ~16 N/mm: 19.9 N, 2 N·m at the FS6-120A 100 mm off its axis, after
# 67° with e = 1.5 mm). The pads and arm give ~16 N/mm at the tip: 0.01 mm/N a cycle converges in a few
# (both per cycle times common.gain_scale: on a reading that lags several cycles they ring).
LATERAL_MM_PER_N = 0.01
LATERAL_MAX_MM = 0.05        # per cycle
SLIP_DEG = 20.0              # the torque flat this long with the bolt standing still: it slips
SLIP_FLAT = 0.30             # "flat": the trend over SLIP_DEG within 30 % of the torque (past seating a rigid
                             # grasp adds ~0.03 N·m/°, 0.6 N·m in 20°; a slipping one chatters ±30 % about its grip)
SLIP_ADVANCE_MM = 0.05
RIGID_SLOPE_SHARE = 0.4      # of the joint's clamp slope, what a seat's torque rises by at least: the M10's
                             # 0.031 N·m/° gave 0.014 N·m/° measured past seating on the UR5e (its stop and helix
                             # give too), 0.016 on the SIR-1 (test_fastening_run's paced case)
NO_ENGAGEMENT_TURNS = 1.25   # a thread catches within its first turn
OVERSHOOT = 0.01             # of TORQTHR: what the last cycle's turn may carry the torque past it
SLOPE_DEG = 10.0             # the torque's measured slope: over the last this many degrees
MIN_TURN_DEG = 0.05          # a cycle's turn cut below this cannot advance: the limit is reached
NOISE_SIGMAS = 3.0           # a torque level the verb acts on stands this far above the reading's noise (the
                             # UR5e's 0.04 N·m σ: a snug at 0.08 N·m, 2σ, came from noise before the thread caught)
SNUG_RESET_DEG = 10.0        # below the snug level this long, the rise starts again (a noise crossing is
                             # shorter: the host's 50 ms mean at 180°/s is 9°)
LIMIT_HEADROOM = 0.03        # of the cell's torque_limit kept free: the reading's resolution and noise and the
                             # push's wobble (5 N, 68 mm off the FS6-120A's axis) move |M| too, unpredicted


def run(ex, prim, r) -> None:
    s = common.session(ex, "screw")
    io = s.io
    n = s.notes
    if s.done:
        ex._event("stroke", stroke=prim.stroke, strokes=prim.strokes, skipped="the bolt is tightened")
        return
    if not n:
        n.update(start=io.depth_mm(), turned=0.0, peak=0.0, low_since=None, slip_since=None, held=ex._held,
                 snug=None)
    else:
        io.regrasped(n["depth"])          # the bolt stood still in its thread while the wrist turned back
        if ex._held is not None:
            if n["depth"] - n["start"] > 0.5 * prim.pitch_mm:
                # regrasped in the assembly (the thread has it: it advanced): a recovery lets it go there
                ex._held = (ex._held[0], ex._held[1], False)
            elif n["held"] is not None:
                # it never advanced: still the part as first grasped, which a recovery carries back
                ex._held = n["held"]
    grip = grip_torque_nm(ex.model, io.part)
    target = prim.depth_mm or prim.turns * prim.pitch_mm
    limits = getattr(ex.cell, "limits", None)
    limit = (1.0 - LIMIT_HEADROOM) * (limits.torque_nm if limits is not None else math.inf)   # on |M| at the sensor
    seat_slope = io.spec.seat_slope_nm_deg
    gain = common.gain_scale(ex)
    n["floor"] = snug_nm(ex, prim.torque_nm)
    n["noise"] = _noise_nm(ex)
    n["slip_deg"] = slip_window_deg(ex, seat_slope, prim.torque_nm)
    ex._event("stroke", stroke=prim.stroke, strokes=prim.strokes, turns=prim.turns,
              depth_mm=round(io.depth_mm(), 3))
    io.retarget()
    t_end = common.deadline(ex, prim.timeout_s)
    stroke = prim.turns * 360.0
    turned = 0.0
    w = io.wrench()
    while turned < stroke - 1e-9:
        depth = screw_depth.judged(n, io.depth_mm())
        torque = -float(w[5])                 # the thread's resistance to the tightening turn
        slow = torque > n["floor"] or depth > target - prim.pitch_mm
        da = min((FINAL_DPS if slow else RUNDOWN_DPS) * ex.cell.cycle_s, stroke - turned)
        # the turn's torque rise (|M| at the sensor rises by at most as much) within the cell's limit,
        # and near TORQTHR within OVERSHOOT of it
        slope = _slope(n.get("hist", ()), seat_slope)
        moment = io.sensor_moment_nm()
        if (limit - moment) / slope < MIN_TURN_DEG:
            _fail(ex, s, "torque_limit", f"|M| {moment:.3f} N·m at the sensor with {torque:.3f} N·m about the "
                  f"bolt at {depth:.2f} mm: a further turn would pass the cell's torque_limit {limit / (1.0 - LIMIT_HEADROOM):g} N·m "
                  f"before TORQTHR {prim.torque_nm:g} N·m")
        da = min(da, (limit - moment) / slope)
        if slow:
            da = min(da, max(MIN_TURN_DEG, (prim.torque_nm * (1.0 + OVERSHOOT) - torque) / slope))
        push = -float(w[2])
        io.move(dz_mm=-(prim.pitch_mm * da / 360.0) - gain * FEED_MM_PER_N * (prim.push_force_n - push),
                dturn_deg=-da, dxy_mm=_yield(w, gain))
        turned += da
        n["turned"] += da
        w = common.cycle(ex, s, "screw", stroke=prim.stroke, turned_deg=round(n["turned"], 2))
        torque, depth = -float(w[5]), io.depth_mm()
        n["depth"] = depth                    # the encoders' (a regrasp carries it on)
        screw_depth.track(n, prim.pitch_mm, n["turned"], depth)
        r.depth_mm = screw_depth.judged(n, depth)
        _outcome(ex, s, prim, torque, depth, target, grip)
        if s.done:
            common.unload(ex, s)
            return
        common.check_deadline(ex, t_end, prim.timeout_s, f"stroke {prim.stroke} of the run-down")
    if prim.stroke >= prim.strokes:
        common.fail(ex, s, "no_torque", f"{n['turned'] / 360:.2f} turns to {io.depth_mm():.2f} mm without "
                    f"TORQTHR {prim.torque_nm:g} N·m (peak {n['peak']:.3f} N·m)")
    common.unload(ex, s)
    # the depth the next stroke carries on from: relaxed, as it regrasps (taken under the push, each
    # regrasp added the grasp's deflection under it: 0.33 mm over the UR5e's 12 strokes at 15 N)
    n["depth"] = io.depth_mm()


def snug_nm(ex, torque_nm: float) -> float:
    """The torque where the rise to TORQTHR starts: SNUG of it, or NOISE_SIGMAS of the reading's noise
    (the host's, reading_sigma) where that is higher; the slip and strip rules act above it too."""
    return max(SNUG * torque_nm, _noise_nm(ex))


def slip_window_deg(ex, seat_slope: float, torque_nm: float) -> float:
    """How far the wrist turns with the torque flat before the verb calls it a slip: SLIP_DEG, longer
    where the reading's noise could flatten a seat's rise. Past seating a rigid grasp's torque rises by
    the clamp slope over the window (taken at RIGID_SLOPE_SHARE of the joint's); "flat" is within
    SLIP_FLAT of the torque (up to TORQTHR); the fitted rise's noise is σ·√(12/N) with N the
    independent readings in the window (one per host mean, at FINAL_DPS). The window is the first
    where the margin is NOISE_SIGMAS of it (the UR5e's 0.04 N·m: 30°; 20° flattened a seat at 0.55 N·m)."""
    sigma = reading_sigma(ex.model.sensor)
    if sigma is None:
        return SLIP_DEG
    per_reading_deg = FINAL_DPS * HOST_AVERAGE_S
    w = SLIP_DEG
    while w < 180.0 and RIGID_SLOPE_SHARE * seat_slope * w - SLIP_FLAT * torque_nm < \
            NOISE_SIGMAS * sigma[1] * math.sqrt(12.0 / max(3.0, w / per_reading_deg)):
        w += 5.0
    return w


def _noise_nm(ex) -> float:
    """NOISE_SIGMAS of the torque's noise as the host reads it (0 where the cell model gives none)."""
    sigma = reading_sigma(ex.model.sensor)
    return NOISE_SIGMAS * sigma[1] if sigma is not None else 0.0


def _slope(hist, seat_slope: float) -> float:
    """The torque's rise per degree: over the last SLOPE_DEG turned, at least the joint's clamp
    slope past seating (the steepest a sound thread gives; a jam's is lower)."""
    near = [h for h in hist if hist[-1][0] - h[0] <= SLOPE_DEG] if hist else []
    if len(near) >= 2 and near[-1][0] > near[0][0]:
        return max(seat_slope, (near[-1][1] - near[0][1]) / (near[-1][0] - near[0][0]))
    return seat_slope


def _yield(w, gain: float) -> tuple[float, float]:
    """The lateral step that relieves the reading's force across the axis (the host feels the part
    pushed the way the hand is off: move against it); `gain` is common.gain_scale."""
    cap = gain * LATERAL_MAX_MM
    fx, fy = (max(-cap, min(cap, -gain * LATERAL_MM_PER_N * float(f))) for f in w[:2])
    return fx, fy


def _outcome(ex, s, prim, torque: float, depth: float, target: float, grip: float) -> None:
    """This cycle's verdict from torque, angle and depth (the controller's view)."""
    n, spec = s.notes, s.io.spec
    turned = n["turned"]
    n["peak"] = max(n["peak"], torque)
    snug = n["floor"]
    if torque >= snug:
        n["below_since"] = None
        n["snug"] = turned if n["snug"] is None else n["snug"]
    else:                  # a dip shorter than SNUG_RESET_DEG (noise) does not restart the rise
        n["below_since"] = turned if n.get("below_since") is None else n["below_since"]
        if turned - n["below_since"] > SNUG_RESET_DEG:
            n["snug"] = None
    seat_rise = spec.seat_rise_deg(prim.torque_nm, snug)
    if torque >= prim.torque_nm:
        floor = spec.hole_depth_mm if spec.thread_length_mm > spec.hole_depth_mm else None
        rise = turned - n["snug"]
        at = screw_depth.judged(n, depth)
        kind = verdict(at, target, DEPTH_TOL_MM, floor, rise, seat_rise)
        if kind == "ok":
            s.done = True
            ex._event("tightened", model="screw", depth_mm=round(at, 3), encoders_mm=round(depth, 3),
                      mouth_mm=None if n.get("mouth") is None else round(n["mouth"], 3),
                      torque_nm=round(torque, 4), turns=round(turned / 360.0, 3), rise_deg=round(rise, 2),
                      state=s.io.state())
            return
        frm = ("by the encoders (the thread's catch not seen)" if n.get("mouth") is None else
               f"from where the thread caught ({n['mouth']:.2f} mm by the encoders)")
        why = {"bottomed": "at the hole's floor: the thread is longer than the hole",
               "cross_thread": f"the torque built over {rise:.0f}° from snug (a seat's takes ~"
                               f"{seat_rise:.0f}°): the thread jammed",
               }.get(kind, f"with a seat's rise ({rise:.0f}° from snug): the head seated "
                           f"{'short of' if kind == 'seated_high' else 'past'} DEPTH (a bolt or a hole of "
                           f"another length, something under the head or in the hole)")
        _fail(ex, s, kind, f"TORQTHR {prim.torque_nm:g} N·m reached at {at:.2f} mm {frm}, outside the depth "
              f"window {target:g} ± {DEPTH_TOL_MM:g} mm ({turned / 360:.2f} turns), {why}")
    # slip: the torque flat at a plateau short of TORQTHR while the wrist turns on and the bolt does
    # not advance (seated or jammed, a rigid grasp would build the torque up)
    hist = n.setdefault("hist", [])
    hist.append((turned, torque, depth))
    window = n["slip_deg"]
    while hist and turned - hist[0][0] > window:
        hist.pop(0)
    if turned - hist[0][0] >= window * 0.95 and torque >= snug and len(hist) >= 3:
        # flat: no rise over the window (a slipping grasp chatters, stick-slip, about what it carries;
        # a rigid one past seating rises ~0.03 N·m/°)
        ang, ts = np.array([h[0] for h in hist]), np.array([h[1] for h in hist])
        rise = float(np.polyfit(ang, ts, 1)[0]) * window
        flat = abs(rise) < SLIP_FLAT * float(ts.mean())
        if float(ts.mean()) >= snug and flat and abs(depth - hist[0][2]) < SLIP_ADVANCE_MM:
            _fail(ex, s, "grasp_slip", f"the torque held at {ts.mean():.3f} N·m while the wrist turned {window:.0f}° "
                  f"without the bolt advancing: the part slips in the fingers short of TORQTHR "
                  f"{prim.torque_nm:g} N·m (the cell model's grasp carries {grip:.3f} N·m)")
    if n["peak"] > snug + n["noise"] and torque < 0.2 * n["peak"]:     # a peak of a real rise, not noise
        n["low_since"] = turned if n["low_since"] is None else n["low_since"]
        if turned - n["low_since"] > STRIP_DEG:
            _fail(ex, s, "stripped", f"the torque fell from {n['peak']:.3f} to {torque:.3f} N·m and stays low "
                  f"at {depth:.2f} mm: the thread has let go")
    else:
        n["low_since"] = None
    if turned >= NO_ENGAGEMENT_TURNS * 360.0 and depth - n["start"] < 0.25 * prim.pitch_mm * turned / 360.0:
        _fail(ex, s, "no_engagement", f"{turned / 360:.2f} turns advanced the bolt {depth - n['start']:.2f} mm "
              f"(the {prim.pitch_mm:g} mm pitch: {prim.pitch_mm * turned / 360:.2f} mm): the thread does not catch")


def _fail(ex, s, kind: str, detail: str):
    """Stop turning and relieve the push. The bolt stays in its model: one that never caught rests on
    the mouth and leaves the model when it is lifted off (a recovery carries it back)."""
    try:
        common.unload(ex, s, "relieve")
    except Exception:          # noqa: BLE001 -- a safety stop on the way; the failure is reported
        pass
    common.fail(ex, s, kind, detail, relieve=False)
