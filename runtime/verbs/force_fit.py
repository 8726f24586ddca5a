"""FORCE_FIT: press the part into its interference fit until its shoulder seats.

A guarded press along the side's axis at the mating speed (the step shrinks as
the force nears FORCETHR). The controller knows the fit from the cell model
(runtime/sim/contacts/press.py: Lamé's pressure, F = μ·p·π·d·L) and the depth
from the encoders:

* ``ok`` — FORCETHR reached within DEPTH_TOL_MM of the planned depth (the
  shoulder's jump), or the planned depth reached short of the shoulder;
* ``force_limit`` — FORCETHR reached short of it: the press stops there and
  backs off, nothing is forced through (FORCETHR below the fit's force);
* ``cocked`` — the force ran far above the Lamé curve on the way (a skewed part
  galling the bore);
* ``no_seat`` — the planned depth passed with no rise: the shoulder is not where
  the program says.
"""
from __future__ import annotations

from runtime.sim.contacts.press import COCKED_SEEN
from runtime.verbs import common

DEPTH_TOL_MM = 0.3
# The encoders' depth reads the grasp's compliance as advance (about 0.3 mm at 40 N on DOWEL1): a
# seated part under FORCETHR reads up to this much past its shoulder.
OVERTRAVEL_MM = 2.0


def run(ex, prim, r) -> None:
    b = common.begin(ex, "force_fit", prim)
    s, io, spec, t_end, step = b.s, b.io, b.spec, b.t_end, b.step_mm
    push, cocked = 0.0, False
    ex._event("press", model="force_fit", force_n=prim.force_n, depth_mm=prim.distance_mm,
              lame_slope_n_mm=round(spec.slope_n_mm, 3), lame_seat_n=round(spec.force_n(spec.seat_mm), 2))
    while True:
        io.move(dz_mm=-common.step_toward(step, push, prim.force_n))
        depth = io.depth_mm()
        lame = spec.force_n(depth)
        w = common.cycle(ex, s, "press_fit", lame_n=round(lame, 3))
        push = -float(w[2])
        r.depth_mm = depth
        if depth < prim.distance_mm - DEPTH_TOL_MM and spec.engaged_mm(depth) > 0.2 \
                and push > COCKED_SEEN * lame + 2.0:
            cocked = True
        if push >= prim.force_n:
            break
        if depth >= prim.distance_mm - DEPTH_TOL_MM and prim.distance_mm < spec.seat_mm - DEPTH_TOL_MM:
            common.unload(ex, s)        # pressed to the depth asked, short of the shoulder
            return
        if depth > prim.distance_mm + OVERTRAVEL_MM:
            common.fail(ex, s, "no_seat", f"pressed to {depth:.2f} mm with {push:.1f} N: no shoulder at "
                        f"{prim.distance_mm:g} mm")
        common.check_deadline(ex, t_end, prim.timeout_s, "the press fit")
    if cocked:
        common.fail(ex, s, "cocked", f"the press force ran far above the fit's (Lamé {lame:.1f} N at "
                    f"{depth:.2f} mm): the part is skewed in the bore; stopped at {push:.1f} N")
    if depth < prim.distance_mm - DEPTH_TOL_MM:
        common.fail(ex, s, "force_limit", f"FORCETHR {prim.force_n:g} N reached at {depth:.2f} mm, short of the "
                    f"shoulder at {prim.distance_mm:g} mm (the fit needs {lame:.1f} N there, "
                    f"{spec.force_n(spec.seat_mm):.1f} N to seat): stopped, nothing forced through")
    ex._event("seated", model="force_fit", depth_mm=round(depth, 3), force_n=round(push, 2))
    common.unload(ex, s)
