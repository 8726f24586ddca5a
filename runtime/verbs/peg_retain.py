"""PEG_RETAIN: press a clip's hooks over a peg's end until they snap into its groove, then check
that it is retained with a pull.

A guarded press along the peg's axis at the mating speed. The snap is read from the force
signal (runtime/sim/contacts/snap.py: Bayer's W = n·P·(μ + tan α)/(1 − μ·tan α) peaks at the
end of the lead ramp, then the force drops as the tips pass the groove's edge):

* the snap — after the first touch's ringing (IMPACT_MM), the force falls below SNAP_FRACTION
  of its peak (more than half, and past the land's friction) by more than SNAP_MIN_DROP_N within
  the clip's travel from the peak to the groove (SnapSpec.peak_to_snap_mm: 1.25 mm for CLIP1 on
  PEG1) and SNAP_MARGIN_MM; the press goes on until the
  clip's plate seats (the force rises again to the contact force) or SEAT_MM further;
* ``no_snap`` — FORCETHR reached, or the press's distance run, with no such drop (FORCETHR below
  the snap force, a stiffer clip, a missing groove): stopped there, nothing forced;
* ``not_retained`` — the pull check (CHECK_PULL_N outward, or half the weight of a host part that
  only rests in its hole: PEG1 would come up with its clip) lifts the clip more than
  RETAIN_TRAVEL_MM: it snapped but does not hold.
The depth here is the advance since the clip met the model (the peg's end is where the previous
task left the peg, not a fixed pose of the cell model).
"""
from __future__ import annotations

from runtime.sim.contacts.snap import IMPACT_MM, SNAP_MIN_DROP_N
from runtime.verbs import common

# Beyond the geometry's peak-to-snap travel: the peak is read on a noisy, ringing force, so where
# it is found moves by a few cycles' steps. (A fixed 1.0 mm window was shorter than CLIP1's
# 1.25 mm: the snap was seen only when the noise put the peak late - tal run seed 0 missed it.)
SNAP_MARGIN_MM = 0.5
# The drop that is the snap: below a fifth of the peak. The tips riding the peg's land after the
# ramp still push with n·μ·P (about 0.3 of the peak for CLIP1), so "below half" would take the
# end of the ramp for the snap; in the groove the hooks push with next to nothing.
SNAP_FRACTION = 0.2
SEAT_MM = 1.5
CHECK_PULL_N = 10.0
RETAIN_TRAVEL_MM = 0.5


def run(ex, prim, r) -> None:
    b = common.begin(ex, "peg_retain", prim)
    s, io, spec, t_end, step = b.s, b.io, b.spec, b.t_end, b.step_mm
    push, peak, peak_at, touched, snap_at = 0.0, 0.0, 0.0, None, None
    start = io.depth_mm()
    ex._event("press", model="peg_retain", force_n=prim.force_n, bayer_w_n=round(spec.mating_force_n, 2))
    while True:
        io.move(dz_mm=-common.step_toward(step, push, prim.force_n))
        w = common.cycle(ex, s, "retain")
        push = -float(w[2])
        depth = r.depth_mm = io.depth_mm()
        if push >= prim.force_n:
            break
        if touched is None and push > 1.0:
            touched = depth
        if snap_at is None and touched is not None and depth - touched >= IMPACT_MM:
            if push > peak:
                peak, peak_at = push, depth
            if push < SNAP_FRACTION * peak and peak - push > SNAP_MIN_DROP_N and depth - peak_at < spec.peak_to_snap_mm + SNAP_MARGIN_MM:
                snap_at = depth
                ex._event("snap", model="peg_retain", depth_mm=round(depth, 3), peak_n=round(peak, 2),
                          peak_at_mm=round(peak_at, 3), force_n=round(push, 2))
        if snap_at is not None and (depth - snap_at > SEAT_MM or push >= ex.model.defaults.contact_force_n):
            break                                 # seated on the peg's end, or far enough past the snap
        if depth - start > prim.distance_mm + SEAT_MM:
            break
        common.check_deadline(ex, t_end, prim.timeout_s, "the snap")
    if snap_at is None:
        common.fail(ex, s, "no_snap", f"no snap: {'FORCETHR ' + format(prim.force_n, 'g') + ' N reached' if push >= prim.force_n else 'the press ran its distance'}"
                    f" at {depth:.2f} mm with no drop in the force (peak {peak:.1f} N; the clip needs about "
                    f"{spec.mating_force_n:.1f} N)")
    common.unload(ex, s)
    _pull_check(ex, s, r)


def check_pull_n(cell, host_side: str) -> float:
    """The pull check's force: CHECK_PULL_N, or half the weight of a host part that only rests
    in its place (a peg in a clearance hole: a harder pull lifts the peg with its clip)."""
    host = cell.objects[cell.sides[host_side].obj]
    if host.location.kind == "fixed":
        return CHECK_PULL_N
    return min(CHECK_PULL_N, 0.5 * host.mass_kg * 9.81)


def _pull_check(ex, s, r) -> None:
    io = s.io
    io.retarget()
    step = 2.0 * ex.cell.cycle_s
    start, pull = io.depth_mm(), 0.0
    check = check_pull_n(ex.model, io.host_side)
    while pull < check and start - io.depth_mm() < RETAIN_TRAVEL_MM + 1.0:
        io.move(dz_mm=common.step_toward(step, pull, CHECK_PULL_N))
        w = common.cycle(ex, s, "check")
        pull = float(w[2])
    lifted = start - io.depth_mm()
    if pull < check or lifted > RETAIN_TRAVEL_MM + 0.5:
        common.fail(ex, s, "not_retained", f"the clip came up {lifted:.2f} mm under a {pull:.1f} N pull: "
                    "the hooks do not hold in the groove")
    ex._event("retained", model="peg_retain", pull_n=round(pull, 2), lifted_mm=round(lifted, 3))
    for _ in range(int(2.0 / step)):               # undo the pull before the gripper lets go
        w = io.wrench()
        if float(w[2]) < common.UNLOAD_N:
            return
        io.move(dz_mm=-step / 2)
        common.cycle(ex, s, "relax")
