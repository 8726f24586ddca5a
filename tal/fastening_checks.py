"""Check-time physics of the fastening verbs, from the cell model's contact keys: each verb's
record in tal/vocabulary.py names the functions here that it needs (VerbSpec.checks).

* FORCE_FIT: the press force to the planned depth from Lamé's thick-walled cylinders,
  F = μ·p·π·d·L (runtime/sim/contacts/press.py). An error when it reaches the cell's
  force_limit or the sensor's range (the cell cannot press it); a warning when it reaches
  FORCETHR (the press stops short: MATFAIL force_limit at run time).
* PEG_RETAIN: Bayer's mating force W of the clip's hooks (runtime/sim/contacts/snap.py): an
  error at the force limit, a warning at FORCETHR (no snap); an error when the hooks'
  strain passes the material's permissible strain (they would break).
* SCREW and PUSH_TWIST: the grasp turns the part by friction, 2·μ·F_grip·r with the cell
  model's [gripper] grip_force: an error when it cannot carry TORQTHR (the part would slip).
"""
from __future__ import annotations

import math

from runtime.cellmodel import CellModel, Side
from tal.diagnostics import Diagnostic, Span


def _force_limit(cell: CellModel) -> float:
    return min(cell.defaults.force_limit_n, cell.sensor.force_range_n)


def _force(cell: CellModel, params: dict) -> float:
    return float(params.get("FORCETHR", cell.defaults.press_force_n))


def press_force(cell: CellModel, spec, obj: str, held: Side, asm: Side, params: dict, span: Span,
                cs: dict[str, Span]) -> list[Diagnostic]:
    """A press fit: Lamé's force to the planned depth against the cell's limit and FORCETHR."""
    if asm.kind != "hole" or not asm.param("youngs_modulus"):
        return []
    from runtime.sim.contacts.press import press_from_cell
    limit, force = _force_limit(cell), _force(cell, params)
    ps = press_from_cell(cell.objects[obj], held, asm)
    depth = float(params.get("DEPTH", ps.seat_mm))
    need = ps.force_n(min(depth, ps.seat_mm))
    what = (f"pressing {obj} {min(depth, ps.seat_mm):g} mm into {asm.name} needs {need:.1f} N "
            f"(Lamé: p = {ps.pressure_mpa:.2f} MPa, F = μ·p·π·d·L)")
    if need >= limit:
        return [Diagnostic(f"{what}, beyond what the cell can press ({limit:g} N: the force_limit or the sensor's "
                           "range)", span, "a smaller interference, a softer or thinner bush, or a shorter fit")]
    if need >= force:
        return [Diagnostic(f"{what}, above FORCETHR {force:g} N: the press will stop short (MATFAIL force_limit)",
                           cs.get("FORCETHR", span), f"FORCETHR.EQ. {math.ceil(need * 1.3)} N seats it",
                           severity="warning")]
    return []


def snap_force(cell: CellModel, spec, obj: str, held: Side, asm: Side, params: dict, span: Span,
               cs: dict[str, Span]) -> list[Diagnostic]:
    """A snap-on retainer: Bayer's mating force and its hooks' strain."""
    if not (held.param("hooks") and asm.param("groove_from_end")):
        return []
    from runtime.sim.contacts.snap import snap_from_cell
    limit, force = _force_limit(cell), _force(cell, params)
    out: list[Diagnostic] = []
    ss = snap_from_cell(cell.objects[obj], held, asm)
    what = f"{obj}'s hooks need about {ss.mating_force_n:.1f} N to snap on (Bayer: W = n·P·(μ + tan α)/(1 − μ·tan α))"
    if ss.strain > ss.permissible_strain:
        out.append(Diagnostic(f"{obj}'s hooks would strain {ss.strain * 100:.1f} % snapping over {asm.name}, beyond "
                              f"the {ss.permissible_strain * 100:.0f} % their material takes", span))
    if ss.mating_force_n >= limit:
        out.append(Diagnostic(f"{what}, beyond what the cell can press ({limit:g} N)", span))
    elif ss.mating_force_n >= force:
        out.append(Diagnostic(f"{what}, above FORCETHR {force:g} N: it will not snap (MATFAIL no_snap)",
                              cs.get("FORCETHR", span), f"FORCETHR.EQ. {math.ceil(ss.mating_force_n * 1.5)} N",
                              severity="warning"))
    return out


def grip_torque(cell: CellModel, spec, obj: str, held: Side, asm: Side, params: dict, span: Span,
                cs: dict[str, Span]) -> list[Diagnostic]:
    """A verb that turns the part by its grasp: the friction torque 2·μ·F_grip·r must carry TORQTHR
    (by default a threaded verb's tightening torque, else the cell's torque limit)."""
    if cell.grip_force_n <= 0:
        return []
    from runtime.sim.contacts.mount import grip_torque_nm, jaw_friction
    carried = grip_torque_nm(cell, obj)
    torque = float(params.get("TORQTHR", cell.defaults.screw_torque_nm if spec.threaded
                              else cell.defaults.torque_limit_nm))
    if torque <= carried:
        return []
    return [Diagnostic(f"the grasp cannot carry TORQTHR {torque:g} N·m: {obj} slips in the fingers beyond "
                       f"2·μ·F_grip·r = {carried:.3f} N·m (μ {jaw_friction(cell, obj):g} of the pads, grip_force "
                       f"{cell.grip_force_n:g} N)", cs.get("TORQTHR", span),
                       "a lower TORQTHR, or a stronger gripper ([gripper] grip_force in the cell model)")]
