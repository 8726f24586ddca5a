"""Incremental checking of a program as it is edited: the same diagnostics as `tal check`, re-checked from the change.

A program is one instruction a line, so each line is parsed on its own with
`tal.parser.parse` (cached by its text, then moved to its line), and checked
with `tal.checker.Checker.instruction`, the assembly state carried from line
to line. Every CHECKPOINT lines the state (the checker's and the planner's
world) is kept; an edit re-checks from the checkpoint before it, and stops as
soon as, past the edit, a checkpoint finds the same state as before: the rest
of the program cannot have changed its verdict.

`tal check` plans the tasks and checks the arm's reach only when the program
has no error; so does this (the planning is done line by line as well, and its
diagnostics are shown only when nothing else is an error).
"""
from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Generator, Iterator, Sequence

import numpy as np

from runtime import plan as P
from runtime.cellmodel import CellModel
from tal.checker import Checker, Task, initial_state
from tal.compiler import resolve_cell
from tal.diagnostics import Diagnostic, Span, sort_key
from tal.parser import parse
from tal.path_checks import path_diagnostics
from tal.planner import Planner, PlanningError, planning_diagnostic
from tal.reach import poses_of, reach_diagnostics
from tal.syntax import Constraint, Header, Instruction, Program, Word

if TYPE_CHECKING:
    from tal.checker import _State as CheckerState

CHECKPOINT = 32


# ---------------------------------------------------------------- parsing, a line at a time

def _span(s: Span, d: int) -> Span:
    return Span(s.line + d, s.column, s.end_line + d, s.end_column)


def _word(w: Word, d: int) -> Word:
    return Word(w.text, _span(w.span, d), w.keyword)


def _clone(original, /, **changes):
    """A frozen dataclass with some fields changed; without its __init__, which is the cost of moving 10,000 lines."""
    new = object.__new__(type(original))
    new.__dict__.update(original.__dict__)
    new.__dict__.update(changes)
    return new


def _constraint(c: Constraint, d: int) -> Constraint:
    return _clone(c, name=_word(c.name, d), op=_word(c.op, d), value=_clone(c.value, span=_span(c.value.span, d)),
                  span=_span(c.span, d))


def _moved(stmt, d: int):
    """A statement parsed on line 1, moved down d lines."""
    if d == 0:
        return stmt
    if isinstance(stmt, Instruction):
        return _clone(stmt, verb=_word(stmt.verb, d), obj=_word(stmt.obj, d), side=_word(stmt.side, d),
                      relation=_word(stmt.relation, d), asm_side=_word(stmt.asm_side, d),
                      modifier=_word(stmt.modifier, d) if stmt.modifier else None,
                      constraints=tuple(_constraint(c, d) for c in stmt.constraints), span=_span(stmt.span, d))
    if isinstance(stmt, (Header, Diagnostic)):
        return _clone(stmt, span=_span(stmt.span, d))
    raise TypeError(stmt)


class ParsedLine:
    """One line's parse, moved to its line only when asked (a line inserted at the top moves 10,000 of them)."""
    __slots__ = ("line", "text", "_base", "_moved")

    def __init__(self, line: int, text: str, base: tuple):
        self.line, self.text, self._base = line, text, base     # base: parsed as line 1
        self._moved: tuple | None = None

    def _get(self) -> tuple:
        if self._moved is None:
            header, ins, diags = self._base
            d = self.line - 1
            self._moved = (header and _moved(header, d), ins and _moved(ins, d), tuple(_moved(x, d) for x in diags))
        return self._moved

    @property
    def header(self) -> Header | None:
        return self._get()[0] if self._base[0] is not None else None

    @property
    def instruction(self) -> Instruction | None:
        return self._get()[1] if self._base[1] is not None else None

    @property
    def syntax(self) -> tuple[Diagnostic, ...]:
        return self._get()[2] if self._base[2] else ()


class LineParser:
    """Parses lines one by one, each text once (the same text on another line is moved, not parsed again)."""

    def __init__(self, limit: int = 50000):
        self._by_text: dict[str, tuple] = {}
        self.limit = limit

    def parse_line(self, line: int, text: str) -> ParsedLine:
        hit = self._by_text.get(text)
        if hit is None:
            if len(self._by_text) > self.limit:
                self._by_text.clear()
            program, diags = parse(text)
            hit = self._by_text[text] = (program.headers[0] if program.headers else None,
                                         program.instructions[0] if program.instructions else None, tuple(diags))
        return ParsedLine(line, text, hit)

    def parse_lines(self, lines: list[str], old: list[ParsedLine] | None = None) -> list[ParsedLine]:
        """All lines; a line that is where it was with the same text keeps its old parse."""
        out: list[ParsedLine] = []
        for _ in self.parse_into(out, lines, old):
            pass
        return out

    def parse_into(self, out: list[ParsedLine], lines: list[str], old: list[ParsedLine] | None = None,
                   chunk: int = 500) -> Iterator[int]:
        """parse_lines, appending to `out` and yielding every `chunk` lines (to let an event loop in)."""
        old = old or []
        for i, text in enumerate(lines):
            prev = old[i] if i < len(old) else None
            out.append(prev if prev is not None and prev.text == text else self.parse_line(i + 1, text))
            if i % chunk == chunk - 1:
                yield i


def header_diagnostics(parsed: list[ParsedLine], file: str) -> tuple[str | None, list[Diagnostic]]:
    """The cell model's path as the CELL header names it (relative to the program), and the header's own errors."""
    headers = tuple(p.header for p in parsed if p.header is not None)
    first = next((p.instruction for p in parsed if p.instruction is not None), None)
    return resolve_cell(Program(headers, (first,) if first else ()), file, None)


# ---------------------------------------------------------------- checking, with the state carried

@dataclass
class LineResult:
    check: list[Diagnostic] = field(default_factory=list)
    plan: list[Diagnostic] = field(default_factory=list)   # planning and reach: shown only on an error-free program


@dataclass
class Snapshot:
    """The state before a line: the checker's assembly state and where the planner believes each part is."""
    state: CheckerState
    poses: dict[str, np.ndarray]
    placed: set[str]

    def renumbered(self, first: int, delta: int) -> "Snapshot":
        """The same state with line numbers from `first` on moved by delta (lines were inserted or deleted above).

        Every number the checker's state holds is a line number (see tal.checker._State)."""
        if delta == 0:
            return self

        def mv(v):
            if isinstance(v, bool):
                return v
            if isinstance(v, int):
                return v + delta if v >= first else v
            if isinstance(v, tuple):
                return tuple(mv(x) for x in v)
            return v

        state = copy.copy(self.state)
        for f in dataclasses.fields(state):
            val = getattr(state, f.name)
            if isinstance(val, dict):
                setattr(state, f.name, {k: mv(v) for k, v in val.items()})
            elif isinstance(val, (set, list, tuple)):
                setattr(state, f.name, type(val)(mv(x) for x in val))
        return Snapshot(state, self.poses, self.placed)

    def same(self, other: "Snapshot") -> bool:
        return (self.state == other.state and self.placed == other.placed and self.poses.keys() == other.poses.keys()
                and all(np.array_equal(v, other.poses[k]) for k, v in self.poses.items()))


class Analysis:
    """The diagnostics of one program against one cell model, kept up to date edit by edit."""

    def __init__(self, cell: CellModel):
        self.cell = cell
        self.planner = Planner(cell)            # its memo of expansions outlives each run
        self._reach: dict[tuple, list[tuple[str, str | None, str]]] = {}
        self.parsed: list[ParsedLine] = []
        self.results: list[LineResult | None] = []      # None: not known (a superseded run stopped before it)
        self.snaps: dict[int, Snapshot] = {0: Snapshot(initial_state(cell), copy.deepcopy(self.planner.world.poses),
                                                       set(self.planner.placed))}
        self.last_rechecked = 0                 # lines the last run checked (a figure for the benchmark)
        self.valid = 0                          # the results and states before this line are the program's
        self.seam = 0                           # a run may end early only at an old state from here on

    # ---- one run ------------------------------------------------------
    def run(self, parsed: list[ParsedLine], chunk: int = 25) -> Generator[int, None, None]:
        """Re-check the program `parsed`; yields every `chunk` lines (a caller may stop there: nothing is kept).

        Lines above the edit keep their results. Below it, where the old program's lines come again (moved by
        `delta` lines if lines were inserted or deleted), a checkpoint whose state equals the old one there
        (its line numbers moved too) ends the run: the old results stand, and the few that carry diagnostics
        (whose words may name a line) are checked again from their checkpoint.
        """
        old, old_results, old_snaps = self.parsed, self.results, self.snaps
        n_old, n_new = len(old), len(parsed)
        a = 0
        while a < min(n_old, n_new) and old[a].text == parsed[a].text:
            a += 1
        s = 0
        while s < min(n_old, n_new) - a and old[n_old - 1 - s].text == parsed[n_new - 1 - s].text:
            s += 1
        a = min(a, self.valid)      # past a superseded run's last line, the old states only serve to compare with
        old_seam = self.seam
        delta, tail = n_new - n_old, n_new - s          # new lines [tail, n_new) are old lines [tail - delta, n_old)
        moved_from = tail - delta + 1                   # old 1-based line numbers from here on moved by delta
        start = max(k for k in old_snaps if k <= a)
        results = old_results[:start]
        snaps = {k: v for k, v in old_snaps.items() if k <= start}
        checker = Checker(self.cell, [p.text for p in parsed])
        self._restore(checker, snaps[start])
        i = start
        try:
            while i < n_new:
                if i != start and (i % CHECKPOINT == 0 or (i >= tail and (i - delta) in old_snaps)):
                    snap = snaps[i] = self._take(checker)
                    j = i - delta
                    if (i >= tail and j >= old_seam and j in old_snaps
                            and snap.same(old_snaps[j].renumbered(moved_from, delta))):
                        if self._reuse(checker, parsed, results, snaps, old_results[j:], old_snaps, j, delta,
                                       moved_from):
                            break
                results.append(self._line(checker, parsed[i]))
                i += 1
                if (i - start) % chunk == 0:
                    yield i
        except GeneratorExit:
            # Superseded: keep what was checked, and the old results from the first old state past the edit on
            # (the seam). What lies between is unknown (None); the old states past the seam can end a later run
            # (its state found equal there), but no run may start from them: they are not this program's.
            bound = max(i, tail, old_seam + delta)
            seam = min((k + delta for k in old_snaps if k + delta >= bound and k + delta > i), default=n_new)
            rest = [None if r is None or (delta and (r.check or r.plan)) else r for r in old_results[seam - delta:]]
            self.results = results[:i] + [None] * (seam - i) + rest
            self.snaps = {k: v for k, v in snaps.items() if k <= i}
            self.snaps.update({k + delta: v.renumbered(moved_from, delta) for k, v in old_snaps.items()
                               if k + delta >= seam})
            self.parsed, self.valid, self.seam = parsed, i, seam
            return
        self.last_rechecked = i - start
        self.parsed, self.results, self.snaps, self.valid, self.seam = parsed, results, snaps, n_new, 0

    def _reuse(self, checker, parsed, results, snaps, rest, old_snaps, j, delta, moved_from) -> bool:
        """Take the old results `rest` (from old line index j) as the new ones; False if too many must be redone."""
        # a result is None where a superseded run left it unknown
        redo = [k for k, r in enumerate(rest) if r is None or (delta and (r.check or r.plan))]
        if len(redo) > 2 * CHECKPOINT:
            return False
        base = len(results)
        results.extend(rest)
        for k, snap in old_snaps.items():
            if k > j:
                snaps[k + delta] = snap.renumbered(moved_from, delta) if delta else snap
        at = None
        for k in redo:                              # in order: replay from the checkpoint before each
            idx = base + k
            c = max(c for c in snaps if c <= idx)
            if at is None or c > at:                # else go on from the last one redone
                at = c
                self._restore(checker, snaps[at])
            while at <= idx:
                res = self._line(checker, parsed[at])
                if at == idx:
                    results[idx] = res
                at += 1
        return True

    def run_all(self, parsed: list[ParsedLine]) -> None:
        for _ in self.run(parsed):
            pass

    def _take(self, checker: Checker) -> Snapshot:
        return Snapshot(copy.deepcopy(checker.state), dict(self.planner.world.poses), set(self.planner.placed))

    def _restore(self, checker: Checker, snap: Snapshot):
        checker.state = copy.deepcopy(snap.state)
        self.planner.world.poses = dict(snap.poses)      # the planner replaces poses, never changes one in place
        self.planner.placed = set(snap.placed)

    def _line(self, checker: Checker, p: ParsedLine) -> LineResult:
        if p.instruction is None:
            return LineResult()
        checker.diags = []
        task = checker.program_instruction(p.instruction)
        res = LineResult(checker.diags)
        if task is not None:
            standing = {n: self.planner.world.poses[n] for n in self.planner.placed}
            try:
                step = self.planner.plan(task)
            except PlanningError as exc:
                res.plan.append(planning_diagnostic(exc, task))
            else:
                res.plan.extend(self._reach_of(task, step))
                plan = P.Plan(self.cell.name, self.cell.path, (step,))
                res.plan.extend(path_diagnostics(self.cell, plan, [task],
                                                 {task.line: self.planner.world.poses[task.obj]}, standing))
        return res

    def _reach_of(self, task: Task, step: P.Step) -> list[Diagnostic]:
        plan = P.Plan(self.cell.name, self.cell.path, (step,))
        key = tuple((why, pose) for _, why, pose in poses_of(plan))
        hit = self._reach.get(key)
        if hit is None:
            hit = self._reach[key] = [(d.message, d.hint, d.severity)
                                      for d in reach_diagnostics(self.cell, plan, {task.line: task.span})]
        return [Diagnostic(m, task.span or Span.point(task.line, 1), h, sev) for m, h, sev in hit]

    # ---- what it found --------------------------------------------------
    def diagnostics(self, before: Sequence[Diagnostic] = ()) -> list[Diagnostic]:
        """Everything `tal check` reports for this program, given the parse and header diagnostics `before`."""
        out = list(before)
        done = [r for r in self.results if r is not None]     # all of them after a run that finished
        for r in done:
            out.extend(r.check)
        if not any(d.severity == "error" for d in out):
            for r in done:
                out.extend(r.plan)
        return sorted(out, key=sort_key)

    def state_before(self, line: int, lines: list[str], parser: LineParser):
        """The checker's assembly state before 1-based `line` of `lines` (which may be newer than the last run).

        The last run's checkpoints hold for the lines it shares with `lines`, at the top or, shifted, at the
        bottom (the state's line numbers are then the old ones: good enough to complete with, not to judge);
        only the lines between the checkpoint and `line` are parsed and checked again.
        """
        old = self.parsed
        n = min(line - 1, len(lines))
        a = 0
        while a < min(len(old), n) and old[a].text == lines[a]:
            a += 1
        snap_at = start = max(k for k in self.snaps if k <= a)
        if n - start > CHECKPOINT:
            delta = len(lines) - len(old)
            s = 0
            while s < min(len(old), len(lines)) - a and old[-1 - s].text == lines[-1 - s]:
                s += 1
            below = [k for k in self.snaps if len(old) - s <= k <= n - delta]
            if below:
                snap_at = max(below)
                start = snap_at + delta
        checker = Checker(self.cell, lines)
        checker.state = copy.deepcopy(self.snaps[snap_at].state)
        for i in range(start, n):
            ins = parser.parse_line(i + 1, lines[i]).instruction
            if ins is not None:
                checker.diags = []
                checker.program_instruction(ins)
        return checker.state
