"""The checker: syntax + cell model -> resolved tasks, or every error there is.

It walks the program in order and keeps the state of the assembly (which
parts are in it, which sides are taken), so that an assembly side must belong
to a part that is already assembled, a presented part is used once, and a
removal names a part that is really there.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import math

from runtime import bounds
from runtime.cellmodel import CellModel, Side
from runtime.units import UnitError, to_internal
from tal.diagnostics import Diagnostic, Span, did_you_mean
from tal.syntax import Constraint, Instruction, Program, Word
from tal.vocabulary import CONSTRAINTS, MODIFIERS, RELATIONS, STRATEGIES, VERBS


_EXAMPLE = "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0"


@dataclass(frozen=True)
class Task:
    """One checked instruction: names resolved, constraints in TAL's units."""
    verb: str
    obj: str
    obj_side: str
    relation: str
    asm_side: str
    modifier: str
    params: dict            # constraint name -> value (float, int or str), only those given
    line: int
    source: str
    span: Span | None = None        # the whole instruction
    asm_span: Span | None = None    # its assembly side
    constraint_spans: dict = field(default_factory=dict, compare=False)   # constraint name -> its span
    sensed: bool = False            # the sensor carries the assembly side's part (it feels this task's forces)
    # earlier lines this task needs done: what placed its assembly side's part (or, for a removal, its
    # part), and what freed its assembly side; the task scheduler skips a task whose line failed
    depends_on: tuple[int, ...] = ()


@dataclass
class _State:
    in_assembly: dict[str, int] = field(default_factory=dict)   # object -> line it joined (0: from the start)
    used: dict[str, int] = field(default_factory=dict)          # presented object -> line it was used
    occupied: dict[str, tuple[str, int]] = field(default_factory=dict)  # side -> (object, line)
    placed_by: dict[str, str] = field(default_factory=dict)     # object -> verb that placed it
    removed: dict[str, int] = field(default_factory=dict)
    sensed: set[str] = field(default_factory=set)   # parts whose contact forces the sensor feels
    rejected: dict[str, int] = field(default_factory=dict)  # part -> line of the rejected instruction that would have placed it
    freed: dict[str, int] = field(default_factory=dict)     # side -> line of the removal that emptied it


def initial_state(cell: CellModel) -> _State:
    st = _State()
    for name, o in cell.objects.items():
        if o.location.kind in ("fixed", "assembled"):
            st.in_assembly[name] = 0
        if o.location.kind == "assembled":
            st.occupied[o.location.assembled_in] = (name, 0)
            st.placed_by[name] = "cell model"
        if cell.on_sensor(name):
            st.sensed.add(name)
    for name, o in cell.objects.items():
        if o.location.kind == "assembled" and cell.sides[o.location.assembled_in].obj in st.sensed:
            st.sensed.add(name)
    return st


class Checker:
    def __init__(self, cell: CellModel, lines: list[str]):
        self.cell = cell
        self.lines = lines
        self.state = initial_state(cell)
        self.diags: list[Diagnostic] = []

    def error(self, message: str, span: Span, hint: str | None = None):
        self.diags.append(Diagnostic(message, span, hint))

    # ------------------------------------------------------------------
    def check(self, program: Program) -> list[Task]:
        """Every instruction in order. A rejected one changes no state; the lines that only fail
        because of it (its part is not there) are not reported again."""
        return [t for ins in program.instructions if (t := self.program_instruction(ins)) is not None]

    def program_instruction(self, ins: Instruction) -> Task | None:
        """One instruction of a whole program (tal check, the language server): as instruction(),
        and a rejected one that would have placed its part is remembered, so that the lines that
        fail only because of it are not reported again. (The REPL judges each line on the real
        state, with instruction().)"""
        t = self.instruction(ins)
        if t is None and ins.verb.text in VERBS and VERBS[ins.verb.text].takes == "presented" \
                and ins.obj.text in self.cell.objects:
            self.state.rejected.setdefault(ins.obj.text, ins.line)
        return t

    def instruction(self, ins: Instruction) -> Task | None:
        before = len(self.diags)
        cell = self.cell
        verb = ins.verb.text
        spec = VERBS.get(verb)
        if self._misplaced(ins):
            return None
        if spec is None:
            self.error(f"unknown verb {verb}", ins.verb.span, did_you_mean(verb, VERBS) or
                       "verbs: " + ", ".join(VERBS))

        obj = cell.objects.get(ins.obj.text)
        if obj is None:
            hint: str | None = did_you_mean(ins.obj.text, cell.objects)
            if hint is None and ins.obj.text in cell.sides:
                hint = f"{ins.obj.text} is a side of {cell.sides[ins.obj.text].obj}; the object comes first"
            self.error(f"unknown object {ins.obj.text}", ins.obj.span, hint or "objects: " + ", ".join(cell.objects))

        side = self._side(ins.side, obj.name if obj else None, "object side")
        relation = ins.relation.text
        if relation not in RELATIONS:
            self.error(f"unknown relation {relation}", ins.relation.span,
                       did_you_mean(relation, RELATIONS) or "relations: AGAINST, FIT, COPLANAR")
        elif spec and relation not in spec.relations:
            self.error(f"{verb} does not take the relation {relation}", ins.relation.span,
                       f"{verb} takes {' or '.join(spec.relations)}")
        asm = self._side(ins.asm_side, None, "assembly side")

        if side and obj and side.obj == obj.name and asm and asm.obj == obj.name:
            self.error(f"{asm.name} is a side of {obj.name} itself: a part cannot be assembled to itself", ins.asm_side.span)
            asm = None

        modifier = "GUARDED"
        if ins.modifier is not None:
            m = ins.modifier.text
            if m not in MODIFIERS:
                self.error(f"unknown modifier {m}", ins.modifier.span, did_you_mean(m, MODIFIERS) or "modifiers: GUARDED, FREE_MOVE")
            elif spec and m not in spec.modifiers:
                why = "a mating under force needs force guarding" if m == "FREE_MOVE" else ""
                self.error(f"{verb} cannot be done {m}" + (f": {why}" if why else ""), ins.modifier.span,
                           f"{verb} takes {' or '.join(spec.modifiers)}")
            else:
                modifier = m

        params = self._constraints(ins, spec, verb, modifier)
        if params.get("FORCETHR", 0) >= cell.defaults.force_limit_n:
            # the executor stops every motion at the cell's force_limit: a FORCETHR at or above it
            # (an insertion threshold, a press force, a pull limit) could never be honoured
            what = ("the insertion would be stopped before its threshold"
                    if spec is not None and spec.inserts
                    else "every motion is stopped at that limit, so this force could never be reached")
            self.error(f"FORCETHR of {params['FORCETHR']:g} N is not below the cell's safety force limit "
                       f"({cell.defaults.force_limit_n:g} N): {what}",
                       _cspan(ins, "FORCETHR"), "lower FORCETHR, or raise [defaults] force_limit in the cell model")

        if spec and obj and side and asm and side.obj == obj.name and relation in spec.relations:
            self._kinds(ins, spec, verb, side, asm, relation)
            self._geometry(ins, spec, obj, side, asm, params)
            if not any(d.severity == "error" for d in self.diags[before:]):
                spans = {c.name.text: c.span for c in ins.constraints}
                for check in spec.check_functions():     # the verb's own check-time physics
                    self.diags.extend(check(cell, spec, obj.name, side, asm, params, ins.span, spans))
        ok = not any(d.severity == "error" for d in self.diags[before:]) and bool(spec and obj and side and asm)
        sensed = asm is not None and self._felt(asm.obj)
        deps = self._depends_on(obj.name, asm) if ok and obj and asm else ()     # the assembly before this task
        if spec and obj:
            # a rejected instruction is judged against the assembly but changes nothing in it
            ok = self._state(ins, spec, verb, obj.name, asm, modifier, commit=ok) and ok
        if not ok or not (spec and obj and side and asm):       # (ok implies them all)
            return None
        return Task(verb, obj.name, side.name, relation, asm.name, modifier, params, ins.line,
                    _source(self.lines, ins), ins.span, ins.asm_side.span,
                    {c.name.text: c.span for c in ins.constraints}, sensed, deps)

    def _depends_on(self, obj: str, asm: Side) -> tuple[int, ...]:
        st = self.state
        lines = {st.in_assembly.get(asm.obj, 0), st.in_assembly.get(obj, 0), st.freed.get(asm.name, 0)}
        return tuple(sorted(n for n in lines if n))

    # ------------------------------------------------------------------
    def _category(self, word: Word) -> str | None:
        t = word.text
        for name, table in (("verb", VERBS), ("relation", RELATIONS), ("modifier", MODIFIERS),
                            ("constraint", CONSTRAINTS), ("side", self.cell.sides), ("object", self.cell.objects)):
            if t in table:
                return name
        return None

    def _misplaced(self, ins: Instruction) -> bool:
        """A known word one slot early means the word before it is missing: say which, once, and judge no further."""
        slots = ((ins.verb, "verb", "a verb", ("object", "side")),
                 (ins.obj, "object", "an object", ("side", "relation")),
                 (ins.side, "side", "the object's side", ("relation", "modifier")),
                 (ins.relation, "relation", "a relation (FIT, AGAINST, COPLANAR)", ("side", "modifier", "constraint")),
                 (ins.asm_side, "side", "the assembly side", ("modifier", "constraint")))
        for word, want, what, later in slots:
            kind = self._category(word)
            if kind == want or kind not in later:
                continue
            hint = f"an instruction reads: verb object side relation side [modifier] [constraints], e.g. {_EXAMPLE}"
            if word is ins.obj and kind == "side":
                hint = f"{word.text} is a side of {self.cell.sides[word.text].obj}: name the object before it"
            self.error(f"expected {what} before {word.text}", word.span, hint)
            return True
        return False

    # ------------------------------------------------------------------
    def _side(self, word, owner: str | None, what: str) -> Side | None:
        cell = self.cell
        s = cell.sides.get(word.text)
        if s is None:
            if word.text in cell.objects:
                names = ", ".join(cell.objects[word.text].sides)
                self.error(f"{word.text} is an object, not a side", word.span, f"sides of {word.text}: {names}")
                return None
            pool = cell.objects[owner].sides if owner else cell.sides
            hint = did_you_mean(word.text, pool) or did_you_mean(word.text, cell.sides)
            self.error(f"unknown {what} {word.text}", word.span, hint)
            return None
        if owner and s.obj != owner:
            self.error(f"{s.name} is a side of {s.obj}, not of {owner}", word.span,
                       f"sides of {owner}: {', '.join(self.cell.objects[owner].sides)}")
            return None
        return s

    def _constraints(self, ins: Instruction, spec, verb: str, modifier: str) -> dict:
        params: dict = {}
        seen: dict[str, Constraint] = {}
        for c in ins.constraints:
            name = c.name.text
            cs = CONSTRAINTS.get(name)
            if cs is None:
                self.error(f"unknown constraint {name}", c.name.span,
                           did_you_mean(name, CONSTRAINTS) or "constraints: " + ", ".join(CONSTRAINTS))
                continue
            if name in seen:
                first = seen[name].name.span
                self.error(f"{name} is given twice (first at column {first.column})", c.span, "give each constraint once")
                continue
            seen[name] = c
            if c.op.text not in (".EQ.", "="):
                self.error(f"{name} takes .EQ., not {c.op.text}", c.op.span, f"{name}.EQ. value")
                continue
            if spec and name not in spec.constraints:
                self.error(f"{name} does not apply to {verb}", c.name.span,
                           f"{verb} takes {', '.join(spec.constraints)}")
                continue
            if spec and modifier == "FREE_MOVE" and name in spec.free_ignores:
                self.error(f"{name} does not apply to {verb} FREE_MOVE: a free move is not force-guarded, "
                           f"so {name} would have nothing to act on", c.name.span,
                           f"write GUARDED to use {name}, or leave {name} out")
                continue
            v = self._value(c, name, cs)
            if v is not None:
                params[name] = v
        # bounds last: some depend on other constraints (DWELL <= TIMEOUT)
        env = self._bound_env(params)
        for name in list(params):
            b = bounds.CONSTRAINTS.get(name)
            why = bounds.violation(b, params[name], env) if b else None
            if b is not None and why is not None:
                val = seen[name].value
                unit = f" {b.unit}" if b.unit else ""
                shown = f"{params[name]:g}{unit}"
                phrase = f"must not be zero: {b.nonzero_why}" if why.kind == "zero" and b.nonzero_why else why.phrase
                self.error(f"{name} of {shown} {phrase}" if why.names_limit else f"{name} {phrase} (got {val.text})",
                           val.span, f"bound: {b.source}")
                del params[name]
        return params

    def _bound_env(self, params: dict) -> dict[str, float]:
        s, d = self.cell.sensor, self.cell.defaults
        return {"sensor.force_range": s.force_range_n, "sensor.torque_range": s.torque_range_nm,
                "sensor.force_resolution": s.force_resolution_n, "sensor.torque_resolution": s.torque_resolution_nm,
                "defaults.torque_limit": d.torque_limit_nm, "defaults.force_limit": d.force_limit_n,
                "defaults.timeout": d.timeout_s, "TIMEOUT": params.get("TIMEOUT", d.timeout_s),
                **bounds.robot_env(self.cell.robot)}

    def _value(self, c: Constraint, name: str, cs):
        val = c.value
        if cs.quantity == "name":
            if val.name is None:
                self.error(f"{name} takes a name, not a number", val.span, f"one of {', '.join(STRATEGIES)}")
                return None
            if val.name not in STRATEGIES:
                self.error(f"unknown strategy {val.name}", val.span, did_you_mean(val.name, STRATEGIES) or
                           f"strategies: {', '.join(STRATEGIES)}")
                return None
            from runtime.control import cannot_run    # not at import: the checker loads without numpy's control code
            why = cannot_run(val.name, self.cell.robot) if val.name != "AUTO" else None
            if why:
                self.error(f"STRATEGY {val.name} cannot run on this cell: {why}", val.span,
                           "write STRATEGY.EQ. ADMITTANCE or THESIS (they pivot the part in the fingers for "
                           "the turn the arm cannot make), or leave STRATEGY out")
                return None
            return val.name
        if val.number is None:
            self.error(f"{name} takes a number, not the name {val.name}", val.span,
                       f"e.g. {name}.EQ. 1.0 {cs.unit}".rstrip())
            return None
        if not math.isfinite(val.number):
            self.error(f"{name} must be a finite number (got {val.text}, which is {val.number})", val.span,
                       "a number this large or small is not a quantity of the cell")
            return None
        if cs.quantity == "count":
            if val.unit:
                self.error(f"{name} is a count and takes no unit", val.span)
                return None
            if val.number != int(val.number):
                self.error(f"{name} must be a whole number (got {val.text})", val.span)
                return None
            return int(val.number)
        try:
            x = to_internal(val.number, val.unit, cs.quantity)
        except UnitError as exc:
            self.error(f"{name}: {exc}", val.span)
            return None
        if not math.isfinite(x):
            self.error(f"{name} must be a finite number (got {val.text}, which is {x} in {cs.unit})", val.span)
            return None
        return x

    def _kinds(self, ins, spec, verb, side: Side, asm: Side, relation: str):
        pair = (side.kind, asm.kind)
        if pair in spec.kinds:
            return
        if relation == "FIT":
            self.error(f"FIT needs a peg-like side (end) and a hole, but {side.name} is {_a(side.kind)} and {asm.name} is {_a(asm.kind)}",
                       Span(ins.side.span.line, ins.side.span.column, ins.asm_side.span.end_line, ins.asm_side.span.end_column),
                       f"{verb} fits {' or '.join(f'{a} into {b}' for a, b in spec.kinds)}")
        else:
            bad = ins.side if side.kind != "face" else ins.asm_side
            s = side if side.kind != "face" else asm
            self.error(f"{relation} needs two faces, but {s.name} is {_a(s.kind)}", bad.span,
                       "use FIT for a peg and a hole")

    def _geometry(self, ins, spec, obj, side: Side, asm: Side, params: dict):
        cell, verb = self.cell, spec.name
        span = Span(ins.side.span.line, ins.side.span.column, ins.asm_side.span.end_line, ins.asm_side.span.end_column)
        if side.kind in ("end", "hole") and asm.kind in ("end", "hole") and side.kind != asm.kind:
            peg, hole = (side, asm) if side.kind == "end" else (asm, side)
            # only a press fit, or a retainer made to spring over its peg, may be larger than its hole
            interference = spec.fit == "interference" or (spec.fit == "retainer" and cell.objects[side.obj].interference_ok)
            if peg.diameter_mm >= hole.diameter_mm and not interference:
                self.error(f"{peg.name} (d = {peg.diameter_mm:.3f} mm) cannot fit {hole.name} (D = {hole.diameter_mm:.3f} mm)",
                           span, "the peg must be smaller than the hole; a press fit is FORCE_FIT")
            if spec.fit == "interference" and peg.diameter_mm < hole.diameter_mm:
                self.error(f"{verb} needs an interference, but {peg.name} (d = {peg.diameter_mm:.3f} mm) is smaller than "
                           f"{hole.name} (D = {hole.diameter_mm:.3f} mm)", span, "a clearance fit is SIMP_PEG_IN_HOLE")
            if peg.count != hole.count or (peg.count > 1 and sorted(peg.pattern_mm) != sorted(hole.pattern_mm)):
                self.error(f"{peg.name} has {peg.count} pin(s) but {hole.name} has {hole.count} hole(s) in another pattern"
                           if peg.count != hole.count else f"the pins of {peg.name} do not line up with the holes of {hole.name}",
                           span)
            elif peg.count < spec.min_pins:
                self.error(f"{verb} needs several pins, but {peg.name} has one", ins.side.span,
                           "a single peg is SIMP_PEG_IN_HOLE")
            if spec.threaded:
                if not (peg.thread_pitch_mm and hole.thread_pitch_mm):
                    self.error(f"{verb} needs two threads, but {(peg if not peg.thread_pitch_mm else hole).name} has no thread_pitch",
                               span)
                elif abs(peg.thread_pitch_mm - hole.thread_pitch_mm) > 1e-6:
                    self.error(f"thread pitches differ: {peg.name} {peg.thread_pitch_mm:g} mm, {hole.name} {hole.thread_pitch_mm:g} mm", span)
            if spec.twists and not hole.twist_deg and "ANGLE" not in params:
                self.error(f"{verb} needs a twist: {hole.name} has none in the cell model and no ANGLE is given",
                           span, "add ANGLE.EQ. 30 deg")
            depth = params.get("DEPTH")
            if depth is not None and hole.kind == "hole" and depth > hole.depth_mm:
                self.error(f"DEPTH of {depth:g} mm is deeper than {hole.name} ({hole.depth_mm:g} mm)", _cspan(ins, "DEPTH"))
            if depth is not None and side.kind == "end":
                stand = standout_mm(cell, side)
                if depth > stand:
                    self.error(f"DEPTH of {depth:g} mm would push the gripper into {asm.obj}: only {stand:g} mm of "
                               f"{obj.name} stands out below the fingers", _cspan(ins, "DEPTH"))

    def _state(self, ins, spec, verb: str, obj: str, asm: Side | None, modifier: str, commit: bool) -> bool:
        """Judge the instruction against the assembly; change the assembly only when `commit` (it is clean).

        Returns False when the instruction cannot be done here (an error, or a host that only a
        rejected instruction would have placed, which is not reported again)."""
        st, line = self.state, ins.line
        if spec.takes == "presented":
            loc = self.cell.objects[obj].location.kind
            if loc != "presented":
                self.error(f"{obj} is {'fixed in the cell' if loc == 'fixed' else 'already in the assembly'}; {verb} needs a part the conveyor presents",
                           ins.obj.span)
                return False
            if obj in st.used:
                self.error(f"{obj} was already used on line {st.used[obj]}: each part is assembled once", ins.obj.span)
                return False
        elif obj in st.rejected and obj not in st.in_assembly:
            # only a rejected line would have placed it: judge the rest, report nothing about the part itself
            if asm is not None and asm.obj in st.in_assembly and modifier == "GUARDED" and not self._felt(asm.obj):
                self._unsensed(ins, spec, verb, asm)
            return False
        else:
            if obj not in st.in_assembly:
                where = f" (removed on line {st.removed[obj]})" if obj in st.removed else ""
                self.error(f"{obj} is not in the assembly{where}: {verb} removes a part that is there", ins.obj.span)
                return False
            needed = spec.placed_by
            placer = st.placed_by.get(obj)
            if needed and placer != needed:
                self.error(f"{verb} removes a part placed by {needed}, but {obj} was placed by {placer or 'the cell model'}", ins.obj.span)
                return False
            if self.cell.objects[obj].location.kind == "fixed":
                self.error(f"{obj} is fixed in the cell and cannot be removed", ins.obj.span)
                return False
        if asm is None:
            return False
        host = asm.obj
        if host not in st.in_assembly:
            if host in st.rejected and host not in st.removed:
                return False          # the instruction that would have placed it has the error
            if host in st.removed:
                msg = f"{asm.name} belongs to {host}, which was removed on line {st.removed[host]}"
            elif host in st.used or self.cell.objects[host].location.kind == "presented":
                msg = f"{asm.name} belongs to {host}, which is not part of the assembly yet"
            else:
                msg = f"{asm.name} belongs to {host}, which is not part of the assembly"
            self.error(msg, ins.asm_side.span, f"assemble {host} first")
            return False
        ok = True
        if modifier == "GUARDED" and not self._felt(host):
            self._unsensed(ins, spec, verb, asm)
            ok = False
        taken = st.occupied.get(asm.name)
        if spec.takes == "presented":
            if taken:
                by, at = taken
                self.error(f"{asm.name} is already taken by {by}" + (f" (line {at})" if at else " (in the cell model)"),
                           ins.asm_side.span)
                return False
            if not (ok and commit):
                return ok
            st.used[obj] = line
            st.in_assembly[obj] = line
            st.placed_by[obj] = verb
            st.rejected.pop(obj, None)
            if host in st.sensed:
                st.sensed.add(obj)
            if asm.kind != "end":   # a retainer over a peg end leaves the end usable
                st.occupied[asm.name] = (obj, line)
        else:
            if not taken or taken[0] != obj:
                where = f"{asm.name} holds {taken[0]}" if taken else f"nothing is in {asm.name}"
                self.error(f"{obj} is not at {asm.name}: {where}", ins.asm_side.span)
                return False
            if not (ok and commit):
                return ok
            del st.occupied[asm.name]
            st.freed[asm.name] = line
            del st.in_assembly[obj]
            st.sensed.discard(obj)
            st.removed[obj] = line
            st.used.pop(obj, None)      # it is back on the conveyor and may be presented again
        return ok

    def _felt(self, host: str) -> bool:
        """Whether a contact of the held part with `host` is felt: always with the sensor
        at the flange (it carries the gripper), else when the fixture's sensor carries host."""
        return self.cell.sensor.on_flange or host in self.state.sensed

    def _unsensed(self, ins, spec, verb: str, asm: Side):
        host = asm.obj
        where = ins.modifier.span if ins.modifier is not None else ins.asm_side.span
        written = "" if ins.modifier is not None else " (GUARDED is the default)"
        self.error(f"{asm.name} is on {host}, which the force sensor does not carry: a GUARDED contact there "
                   f"cannot be felt{written}", where, self._unsensed_hint(spec, verb, host))

    def _unsensed_hint(self, spec, verb: str, host: str) -> str:
        """What would make the contact felt, true for this verb and this part."""
        ways = []
        if "FREE_MOVE" in spec.modifiers:
            ways.append(f"write FREE_MOVE ({verb} allows it)")
        loc = self.cell.objects[host].location
        if loc.kind == "fixed" and loc.frame == "S":
            ways.append(f"stand {host} on the sensor: it is fixed in {{S}} but below the sensor's mounting face, "
                        f"and only parts on the sensor are felt")
        elif loc.kind == "fixed":
            ways.append(f"mount {host} on the sensor in the cell model (fixed_in = \"S\")")
        else:
            ways.append(f"assemble {host} onto a part that the sensor carries")
        return ", or ".join(ways)


def standout_mm(cell: CellModel, side: Side) -> float:
    """How far a held part's side stands out beyond the gripper's fingertips."""
    o = cell.objects[side.obj]
    g = o.grasp.matrix()
    s = side.pose.matrix()
    # distance along the approach axis (z of {G}) from the fingertips to the side
    return round(float((g[:3, :3].T @ (s[:3, 3] - g[:3, 3]))[2]), 3)


def _a(kind: str) -> str:
    return {"end": "an end", "hole": "a hole", "face": "a face"}[kind]


def _cspan(ins: Instruction, name: str) -> Span:
    for c in ins.constraints:
        if c.name.text == name:
            return c.span
    return ins.span


def _source(lines: list[str], ins: Instruction) -> str:
    text = lines[ins.line - 1] if ins.line - 1 < len(lines) else ""
    return " ".join(text.split("#", 1)[0].split())
