"""Completion of a TAL instruction from the words before the cursor, for the REPL and the language server.

Position-aware: a verb first, then an object the verb can take given the
assembly state, that object's sides, the verb's relations, free sides of parts
that can take the relation, then the modifier and constraint names
(FORCETHR.EQ. ...), and a strategy after STRATEGY.EQ.
"""
from __future__ import annotations

import re
from collections.abc import Sequence

from runtime.cellmodel import CellModel, Side
from tal.vocabulary import CONSTRAINTS, MODIFIERS, RELATIONS, STRATEGIES, VERBS

_OP = re.compile(r"(\.[A-Z]{2}\.|=)$")


def complete_instruction(cell: CellModel, state, before: str) -> list[tuple[str, int, str]]:
    """Completions of the word before the cursor: (text, start relative to the cursor, meta).

    `state` is the checker's assembly state before this line (tal.checker's _State).
    """
    if "#" in before:
        return []
    words = before.split()
    if before and not before[-1].isspace():
        word, done = words[-1], words[:-1]
    else:
        word, done = "", words
    up = [w.upper() for w in done]
    return [(t, -len(word), m) for t, m in _candidates(cell, state, up) if t.upper().startswith(word.upper())]


def _candidates(cell: CellModel, st, done: list[str]) -> list[tuple[str, str]]:
    n = len(done)
    spec = VERBS.get(done[0]) if done else None
    if n == 0:
        return [(v + " ", s.meaning) for v, s in VERBS.items()]
    if n == 1:
        names = list(cell.objects)
        if spec is not None:
            if spec.takes == "presented":
                fit = [o for o in names if cell.objects[o].location.kind == "presented" and o not in st.in_assembly]
            else:
                placed_by = spec.placed_by
                fit = [o for o in names if o in st.in_assembly and cell.objects[o].location.kind != "fixed"
                       and (placed_by is None or st.placed_by.get(o) == placed_by)]
            names = fit or names
        return [(o + " ", object_state(cell, st, o)) for o in names]
    if n == 2:
        o = cell.objects.get(done[1])
        if o is None:
            return []
        kinds = {k[0] for k in spec.kinds} if spec else None
        sides = [s for s in o.sides.values() if kinds is None or s.kind in kinds] or list(o.sides.values())
        return [(s.name + " ", side_meta(s)) for s in sides]
    if n == 3:
        rels = spec.relations if spec else tuple(RELATIONS)
        return [(r + " ", RELATIONS[r]) for r in rels]
    if n == 4:
        return [(s.name + " ", side_meta(s)) for s in _assembly_sides(cell, st, done, spec)]
    # constraints and the modifier
    prev = done[-1]
    op = _OP.search(prev)
    if op:
        name = prev[: op.start()] or (done[-2] if len(done) > 1 else "")
        if name == "STRATEGY":
            return [(s + " ", "force-control strategy") for s in STRATEGIES]
        return []
    given = set(re.findall(r"([A-Z_][A-Z0-9_]*)\s*(?:\.[A-Z]{2}\.|=)", " ".join(done[5:])))
    out = []
    if n == 5:
        mods: Sequence[str] = spec.modifiers if spec else tuple(MODIFIERS)
        out += [(m + " ", MODIFIERS[m]) for m in mods]
    allowed: Sequence[str] = spec.constraints if spec else tuple(CONSTRAINTS)
    out += [(c + ".EQ. ", _constraint_meta(c)) for c in allowed if c not in given]
    return out


def _assembly_sides(cell: CellModel, st, done: list[str], spec) -> list[Side]:
    """Sides of parts that can take the relation with the held side (and, where the state says, may)."""
    held = cell.sides.get(done[2])
    obj = done[1]
    rel = done[3]
    if spec is not None and held is not None:
        kinds = {a for h, a in spec.kinds if h == held.kind}
    elif rel in ("AGAINST", "COPLANAR"):
        kinds = {"face"}
    elif held is not None and rel == "FIT":
        kinds = {"hole"} if held.kind == "end" else {"end"}
    else:
        kinds = None
    pool = [s for s in cell.sides.values() if s.obj != obj and (kinds is None or s.kind in kinds)]
    if spec is not None and spec.takes == "assembled":
        mine = [s for s in pool if st.occupied.get(s.name, ("",))[0] == obj]
        return mine or pool
    free = [s for s in pool if s.obj in st.in_assembly and s.name not in st.occupied]
    return free or pool


def _constraint_meta(name: str) -> str:
    cs = CONSTRAINTS[name]
    return f"{cs.meaning} [{cs.unit}]" if cs.unit else cs.meaning


def object_state(cell: CellModel, st, name: str) -> str:
    kind = cell.objects[name].location.kind
    if kind == "fixed":
        return "fixed"
    if name in st.in_assembly:
        return f"in the assembly (line {st.in_assembly[name]})" if st.in_assembly[name] else "in the assembly"
    return "presented" if kind == "presented" else kind


def side_meta(s: Side) -> str:
    if s.kind in ("end", "hole"):
        return f"{s.kind} ⌀{s.diameter_mm:g} mm of {s.obj}"
    return f"face of {s.obj}"
