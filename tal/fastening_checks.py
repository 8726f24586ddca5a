"""Check-time physics of the fastening verbs, from the cell model's contact keys.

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

VERBS = ("FORCE_FIT", "PEG_RETAIN", "SCREW", "PUSH_TWIST")


def fastening_diagnostics(cell: CellModel, verb: str, obj: str, held: Side, asm: Side, params: dict, span: Span,
                          cs: dict[str, Span]) -> list[Diagnostic]:
    """The checker's diagnostics of one fastening instruction (`cs`: its constraints' spans)."""
    if verb not in VERBS:
        return []
    out: list[Diagnostic] = []
    task = _Named(verb, obj, params)
    limit = min(cell.defaults.force_limit_n, cell.sensor.force_range_n)
    force = float(params.get("FORCETHR", cell.defaults.press_force_n))
    if task.verb == "FORCE_FIT" and asm.kind == "hole" and asm.param("youngs_modulus"):
        from runtime.sim.contacts.press import press_from_cell
        ps = press_from_cell(cell.objects[task.obj], held, asm)
        depth = float(task.params.get("DEPTH", ps.seat_mm))
        need = ps.force_n(min(depth, ps.seat_mm))
        what = (f"pressing {task.obj} {min(depth, ps.seat_mm):g} mm into {asm.name} needs {need:.1f} N "
                f"(Lamé: p = {ps.pressure_mpa:.2f} MPa, F = μ·p·π·d·L)")
        if need >= limit:
            out.append(Diagnostic(f"{what}, beyond what the cell can press ({limit:g} N: the force_limit or the sensor's "
                                  "range)", span, "a smaller interference, a softer or thinner bush, or a shorter fit"))
        elif need >= force:
            out.append(Diagnostic(f"{what}, above FORCETHR {force:g} N: the press will stop short (MATFAIL force_limit)",
                                  cs.get("FORCETHR", span), f"FORCETHR.EQ. {math.ceil(need * 1.3)} N seats it",
                                  severity="warning"))
    if task.verb == "PEG_RETAIN" and held.param("hooks") and asm.param("groove_from_end"):
        from runtime.sim.contacts.snap import snap_from_cell
        ss = snap_from_cell(cell.objects[task.obj], held, asm)
        what = f"{task.obj}'s hooks need about {ss.mating_force_n:.1f} N to snap on (Bayer: W = n·P·(μ + tan α)/(1 − μ·tan α))"
        if ss.strain > ss.permissible_strain:
            out.append(Diagnostic(f"{task.obj}'s hooks would strain {ss.strain * 100:.1f} % snapping over {asm.name}, beyond "
                                  f"the {ss.permissible_strain * 100:.0f} % their material takes", span))
        if ss.mating_force_n >= limit:
            out.append(Diagnostic(f"{what}, beyond what the cell can press ({limit:g} N)", span))
        elif ss.mating_force_n >= force:
            out.append(Diagnostic(f"{what}, above FORCETHR {force:g} N: it will not snap (MATFAIL no_snap)",
                                  cs.get("FORCETHR", span), f"FORCETHR.EQ. {math.ceil(ss.mating_force_n * 1.5)} N",
                                  severity="warning"))
    if task.verb in ("SCREW", "PUSH_TWIST") and cell.grip_force_n > 0:
        from runtime.sim.contacts.mount import grip_torque_nm, jaw_friction
        carried = grip_torque_nm(cell, task.obj)
        torque = float(task.params.get("TORQTHR", cell.defaults.screw_torque_nm if task.verb == "SCREW"
                                       else cell.defaults.torque_limit_nm))
        if torque > carried:
            out.append(Diagnostic(f"the grasp cannot carry TORQTHR {torque:g} N·m: {task.obj} slips in the fingers beyond "
                                  f"2·μ·F_grip·r = {carried:.3f} N·m (μ {jaw_friction(cell, task.obj):g} of the pads, grip_force "
                                  f"{cell.grip_force_n:g} N)", cs.get("TORQTHR", span),
                                  "a lower TORQTHR, or a stronger gripper ([gripper] grip_force in the cell model)"))
    return out


class _Named:
    def __init__(self, verb: str, obj: str, params: dict):
        self.verb, self.obj, self.params = verb, obj, params
