"""What a word of a program means, as Markdown for the editor's hover: from the vocabulary and the cell model."""
from __future__ import annotations

from runtime.cellmodel import CellModel, Obj, Side
from tal.vocabulary import CONSTRAINTS, MODIFIERS, RELATIONS, VERBS


def describe(word: str, cell: CellModel | None) -> str | None:
    w = word.upper()
    if w in VERBS:
        v = VERBS[w]
        takes = "a part the conveyor presents" if v.takes == "presented" else "a part already in the assembly"
        pairs = ", ".join(f"{a} → {b}" for a, b in v.kinds)
        return (f"**{w}** — {v.meaning}\n\n- relation: {' or '.join(v.relations)} ({pairs})\n"
                f"- takes {takes}\n- modifiers: {', '.join(v.modifiers)}\n- constraints: {', '.join(v.constraints)}")
    if w in RELATIONS:
        return f"**{w}** (relation) — {RELATIONS[w]}\n\nverbs: {', '.join(v for v, s in VERBS.items() if w in s.relations)}"
    if w in MODIFIERS:
        return f"**{w}** (modifier) — {MODIFIERS[w]}"
    if w in CONSTRAINTS:
        return _constraint(w, cell)
    if cell is not None and w in cell.objects:
        return _object(cell.objects[w], cell)
    if cell is not None and w in cell.sides:
        return _side(cell.sides[w])
    return None


def _constraint(name: str, cell: CellModel | None) -> str:
    c = CONSTRAINTS[name]
    unit = c.unit or ("a whole number" if c.integer else "a name")
    lines = [f"**{name}** (constraint) — {c.meaning}", "", f"- unit: {unit}"]
    default = _defaults(name, cell)
    if default:
        lines.append(f"- default: {default}")
    rng = _range(name, cell)
    if rng:
        lines.append(f"- range: {rng}")
    lines.append(f"- verbs: {', '.join(v for v, s in VERBS.items() if name in s.constraints)}")
    return "\n".join(lines)


def _defaults(name: str, cell: CellModel | None) -> str:
    if cell is None:
        return ""
    d = cell.defaults
    return {
        "FORCETHR": f"insertion {d.insertion_force_n:g} N per pin, press {d.press_force_n:g} N, contact "
                    f"{d.contact_force_n:g} N, pull {d.force_limit_n:g} N",
        "TORQTHR": f"screw {d.screw_torque_nm:g} N·m, twist {d.torque_limit_nm:g} N·m",
        "DEPTH": f"the hole's depth, at most {d.max_depth_mm:g} mm and what stands out below the fingers",
        "SPEED": f"{d.guarded_speed_mm_s:g} mm/s",
        "TIMEOUT": f"{d.timeout_s:g} s",
        "MAXREP": f"{d.max_rep}",
        "ANGLE": "the hole's twist in the cell model",
        "DWELL": f"WELD_SOLD {d.weld_time_s:g} s, CRIP_SHT {d.crimp_time_s:g} s",
        "STRATEGY": "AUTO (the command line or the executor chooses)",
    }.get(name, "")


def _range(name: str, cell: CellModel | None) -> str:
    """The constraint's bounds as the checker applies them (runtime/bounds.py, the one table)."""
    from runtime import bounds
    from tal.vocabulary import STRATEGIES
    if name == "STRATEGY":
        return ", ".join(STRATEGIES)
    for what, unit, low, high, source in bounds.rows():
        if what == name:
            return f"{low}, {high} ({source})"
    return ""


def _object(o: Obj, cell: CellModel) -> str:
    if o.shape == "cylinder":
        dims = f"cylinder ⌀{o.diameter_mm:g} mm × {o.length_mm:g} mm"
    else:
        dims = "box " + " × ".join(f"{x:g}" for x in o.size_mm) + " mm"
    loc = o.location
    where = {"presented": "presented by the conveyor", "fixed": "fixed in the cell",
             "assembled": f"assembled in {loc.assembled_in} at the start"}.get(loc.kind, loc.kind)
    sides = ", ".join(f"{s.name} ({s.kind})" for s in o.sides.values())
    return (f"**{o.name}** (object) — {dims}, {o.mass_kg * 1000:g} g, friction {o.friction:g}\n\n"
            f"- {where}\n- sides: {sides}")


def _side(s: Side) -> str:
    if s.kind in ("end", "hole"):
        what = f"{s.kind} ⌀{s.diameter_mm:.3f} mm"
        if s.kind == "hole" and s.depth_mm:
            what += f", {s.depth_mm:g} mm deep"
        if s.chamfer_mm:
            what += f", chamfer {s.chamfer_mm:g} mm"
        if s.thread_pitch_mm:
            what += f", thread pitch {s.thread_pitch_mm:g} mm"
        if s.count > 1:
            what += f", {s.count} in a pattern"
        if s.twist_deg:
            what += f", twist {s.twist_deg:g}°"
    else:
        what = "face " + " × ".join(f"{x:g}" for x in s.size_mm) + " mm"
    return f"**{s.name}** (side of {s.obj}) — {what}"
