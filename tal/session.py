"""An interactive assembly session: one instruction at a time, on a live cell.

The session holds what `tal run` builds once for a whole program, but keeps
it between instructions: the cell model, a Checker whose assembly state
persists, a Planner whose world persists, one backend with its Executor, and
the instructions accepted so far (those that ended ASMFREE).

An instruction moves the session on only when its task ends ASMFREE. Before
each one the checker's state and the planner's world are copied; on any
failure (a diagnostic, a plan that cannot be made, a pose out of reach, a
primitive the backend cannot do, OBJFAIL / MATFAIL, Ctrl-C) they are put
back, so the next instruction is judged as if the failed one had not been
typed. After OBJFAIL / MATFAIL the executor also puts the cell back
(Executor.recover): force relieved, the part returned to where it was
presented or let go in its place, the arm backed off. A part that had to be
let go elsewhere is kept in `left` and shown by `objects()`. After Ctrl-C
nothing moves: the arm holds where it stopped.

Line numbers are the session's: the n-th instruction typed is line n, in
diagnostics, in result lines and in the assembly state ("since line 3").
"""
from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

from runtime import plan as P
from runtime.cell import CellBackend, CellError
from runtime.cellmodel import CellModel
from runtime.executor import ASMFREE, MATFAIL, Executor, StepResult
from runtime.sourcefile import SourceFileError, read_source, source_lines
from runtime.interrupts import Terminated
from runtime.recovery import RecoveryReport
from runtime.trace import Trace, header
from tal.checker import Checker, Task
from tal.diagnostics import Diagnostic, Span, sort_key
from tal.parser import parse
from tal.planner import Planner, PlanningError, planning_diagnostic
from tal.plan_checks import plan_diagnostics
from tal.reach import reach_diagnostics
from tal.vocabulary import VERBS

FILE_LABEL = "<repl>"


@dataclass
class Outcome:
    """What became of one instruction."""
    line: int
    source: str
    text: str = ""                          # the line as typed
    diagnostics: list[Diagnostic] = field(default_factory=list)
    result: StepResult | None = None        # None: it never ran
    step: P.Step | None = None
    restored: bool = False                  # the session's state was put back to before it
    interrupted: bool = False
    recovery: RecoveryReport | None = None  # what was done to the cell after a failure
    label: tuple[str, list[str], int] | None = None   # (file, its lines, its line) when it came from :load
    verb_span: Span | None = None           # where a diagnostic about the whole instruction points

    @property
    def ok(self) -> bool:
        return not self.diagnostics and self.result is not None and self.result.robstate == ASMFREE

    def render_diagnostics(self, session_lines: list[str]) -> str:
        """Every diagnostic with its caret, on the session's line or on the loaded file's."""
        out = []
        for d in sorted(self.diagnostics, key=sort_key):
            if self.label is None:
                out.append(d.render(session_lines, FILE_LABEL))
            else:
                file, lines, line = self.label
                s = d.span
                moved = replace(d, span=Span(line, s.column, line, s.end_column))
                out.append(moved.render(lines, file))
        return "\n".join(out)


@dataclass
class Accepted:
    line: int
    source: str
    task: Task


@dataclass
class LoadReport:
    file: str
    outcomes: list[Outcome] = field(default_factory=list)
    syntax: list[str] = field(default_factory=list)     # rendered syntax errors: nothing ran
    note: str = ""

    @property
    def ok(self) -> bool:
        return not self.syntax and all(o.ok for o in self.outcomes)


class SessionError(Exception):
    """A meta-command that cannot be done (a file that cannot be read or written)."""


class Session:
    def __init__(self, cell: CellModel, make_backend: Callable[[CellModel], CellBackend], strategy: str | None = None,
                 trace_path: str | None = None):
        self.cell = cell
        self.make_backend = make_backend
        self.strategy = strategy
        self.read: list[str] = []           # program files :load read: never written over
        if trace_path:
            self._refuse_an_input(trace_path, "--trace")
        self.trace = Trace(trace_path)
        self._backend: CellBackend | None = None
        self._fresh()

    @property
    def backend(self) -> CellBackend:
        if self._backend is None:
            raise SessionError("the session is closed: it has no backend")
        return self._backend

    # ------------------------------------------------------------ life cycle
    def _fresh(self):
        """A new backend, checker and planner: the cell as its model describes it."""
        if self._backend is not None:
            self._backend.close()
            self._backend = None
        self._backend = self.make_backend(self.cell)
        self.trace.write(**header(self._backend))         # what the loop is, for what follows
        self.executor = Executor(self.cell, self.backend, self.trace, strategy=self.strategy)
        self.lines: list[str] = []          # every instruction typed; the checker reads sources here
        self.checker = Checker(self.cell, self.lines)
        self.planner = Planner(self.cell)
        self.accepted: list[Accepted] = []
        self.left: dict[str, str] = {}      # parts a recovery let go outside the assembly record

    def reset(self):
        self._fresh()

    def close(self):
        if self._backend is not None:
            self._backend.close()
            self._backend = None
        self.trace.close()

    def set_trace(self, path: str | None):
        """Write the trace of what runs from now on to path (None: stop tracing)."""
        if path:
            self._refuse_an_input(path, ":trace")
        new = Trace(path) if path else Trace(None)    # OSError goes to the caller
        self.trace.close()
        self.trace = new
        self.executor.trace = new
        new.write(**header(self.backend))

    def _refuse_an_input(self, path: str, what: str, also=()) -> None:
        """SessionError when path is a file the session reads (the cell model, a program it
        loaded) or another of its outputs: writing it would destroy it. Compared as files (same
        device and inode), so another name or a link is caught too."""
        for given in [self.cell.path, *self.read, *also]:
            if given and _is_file(path, given):
                raise SessionError(f"{what} {path} is {_what_is(given, self)}: refusing to overwrite it")

    # ------------------------------------------------------------ instructions
    def _snapshot(self):
        return copy.deepcopy(self.checker.state), copy.deepcopy(self.planner.world)

    def _restore(self, snap):
        self.checker.state, self.planner.world = copy.deepcopy(snap[0]), copy.deepcopy(snap[1])

    def _prepare(self, text: str, line: int) -> tuple[Outcome, Task | None]:
        """Parse, check, plan and check the reach of one line as session line `line`."""
        out = Outcome(line, " ".join(text.split("#", 1)[0].split()), text)
        program, diags = parse("\n" * (line - 1) + text)
        if diags:
            out.diagnostics = diags
            return out, None
        if not program.instructions:
            return out, None
        if len(program.instructions) > 1:       # cannot happen on one line; keep the promise anyway
            out.diagnostics = [Diagnostic("one instruction at a time", program.instructions[1].span)]
            return out, None
        self.checker.diags = []
        out.verb_span = program.instructions[0].verb.span
        task = self.checker.instruction(program.instructions[0])
        errors = [d for d in self.checker.diags if d.severity == "error"]
        if errors or task is None:
            out.diagnostics = errors or [Diagnostic("the instruction could not be checked", Span.point(line, 1))]
            return out, None
        out.source = task.source
        if "MAXTRY" in task.params:     # the REPL runs a line once: the operator is its task scheduler
            out.diagnostics = [Diagnostic("MAXTRY is for the task scheduler of tal run: the REPL tries a line once",
                                          task.constraint_spans.get("MAXTRY", task.span),
                                          "leave MAXTRY out, and give the line again after a failure")]
            return out, None
        try:
            step = self.planner.plan(task)
        except PlanningError as exc:
            out.diagnostics = [planning_diagnostic(exc, task)]
            return out, None
        out.step = step
        one = P.Plan(self.cell.name, self.cell.path, (step,))
        reach = reach_diagnostics(self.cell, one, {task.line: task.span})
        reach += [d for d in plan_diagnostics(self.cell, one, [task]) if d.severity == "error"]
        if reach:
            out.diagnostics = reach
            return out, None
        return out, task

    def is_instruction(self, text: str) -> bool:
        return bool(text.split("#", 1)[0].strip())

    def headers(self, text: str) -> list:
        """CELL headers on the line (a session has its cell already)."""
        program, _ = parse(text)
        return list(program.headers)

    def plan(self, text: str) -> Outcome:
        """Check and plan on a copy of the state; nothing moves and nothing is kept."""
        line = len(self.lines) + 1
        snap = self._snapshot()
        self.lines.append(text)
        try:
            out, task = self._prepare(text, line)
            if task is not None:
                assert out.step is not None and out.verb_span is not None    # _prepare set them with the task
                blocked = self.executor.preflight(P.Plan(self.cell.name, self.cell.path, (out.step,)))
                out.diagnostics = [Diagnostic(why, out.verb_span) for _, why in blocked]
        finally:
            self.lines.pop()
            self._restore(snap)
        return out

    def submit(self, text: str, label: tuple[str, list[str], int] | None = None) -> Outcome:
        """Check, plan and execute one instruction; the state moves on only when it ends ASMFREE."""
        line = len(self.lines) + 1
        snap = self._snapshot()
        self.lines.append(text)
        out = Outcome(line, text.strip(), text, label=label)
        t0 = self.backend.time_s()
        try:
            out, task = self._prepare(text, line)
            out.label = label
            if task is None:
                if out.diagnostics:
                    self._restore(snap)
                    out.restored = True
                else:
                    self.lines.pop()            # a blank line or a comment: not an instruction
                return out
            assert out.step is not None and out.verb_span is not None        # _prepare set them with the task
            blocked = self.executor.preflight(P.Plan(self.cell.name, self.cell.path, (out.step,)))
            if blocked:
                out.diagnostics = [Diagnostic(why, out.verb_span,
                                              f"nothing moved; the {self.backend.name} backend cannot do this")
                                   for _, why in blocked]
                self._restore(snap)
                out.restored = True
                return out
            out.result = self.executor.run_step(out.step)
        except KeyboardInterrupt as stop:
            # the executor has already held the arm where it was; the task did not finish
            if isinstance(stop, Terminated):
                self._restore(snap)
                raise                   # SIGTERM ends the session (tal repl exits 143)
            out.interrupted = True
            out.result = StepResult(line, out.source, robstate=MATFAIL, failure="interrupted",
                                    detail="stopped by the operator")
            out.result.time_s = self.backend.time_s() - t0
            self._restore(snap)
            out.restored = True
            return out
        except Exception as exc:    # a bug below us: keep the session alive, and say what it was
            out.result = StepResult(line, out.source, robstate=MATFAIL, failure="internal",
                                    detail=f"{type(exc).__name__}: {exc} (a bug in tal or its runtime; please report it)")
            self._restore(snap)
            out.restored = True
            self._recover(out)
            return out
        if out.result.robstate == ASMFREE:
            self.accepted.append(Accepted(line, out.source, task))
        else:
            self._restore(snap)
            out.restored = True
            self._recover(out)
        return out

    def _recover(self, out: Outcome) -> None:
        """Put the cell in a safe state after a failed task, and keep the record in agreement."""
        try:
            out.recovery = self.executor.recover(out.result)
        except KeyboardInterrupt:
            raise
        except Exception as exc:    # noqa: BLE001 - the failure is already reported; say this too
            out.recovery = RecoveryReport(line=out.line)
            out.recovery.fail(f"{type(exc).__name__}: {exc}")
        for obj, where in out.recovery.left.items():
            self.left[obj] = f"{where}, after line {out.line} failed"
        for obj in out.recovery.returned + out.recovery.released:
            self.left.pop(obj, None)

    def load(self, path: str, on_outcome: Callable[[Outcome], None] | None = None) -> LoadReport:
        """Run a program file's instructions in order; stop at the first that fails."""
        p = Path(path)
        try:
            text = read_source(p)
        except FileNotFoundError:
            raise SessionError(f"no such program file: {path}") from None
        except SourceFileError as exc:
            raise SessionError(str(exc)) from None
        rep = LoadReport(path)
        self.read.append(str(p))
        program, diags = parse(text)
        lines = source_lines(text)
        if diags:
            rep.syntax = [d.render(lines, path) for d in sorted(diags, key=sort_key)]
            return rep
        if program.headers:
            named = (p.parent / program.headers[0].path)
            if not _same_file(named, self.cell.path):
                rep.note = (f"{path} names the cell {program.headers[0].path}; the session's cell "
                            f"{self.cell.path} is used (as with tal run --cell)")
        for ins in program.instructions:
            src = lines[ins.line - 1]
            o = self.submit(src, label=(path, lines, ins.line))
            rep.outcomes.append(o)
            if on_outcome:
                on_outcome(o)
            if not o.ok:
                break
        return rep

    def save(self, path: str) -> int:
        """Write the accepted instructions as a program with its CELL header; returns how many."""
        p = Path(path)
        self._refuse_an_input(path, ":save", also=[self.trace.path] if self.trace.path else [])
        cell = Path(self.cell.path).resolve()
        # relative to the program's folder, as CELL paths are, when the two share a folder
        # (programs/x.tal and programs/cells/); else absolute, so the file works where it was saved
        folder = p.resolve().parent
        try:
            common = Path(os.path.commonpath([cell, folder]))
            rel = str(cell) if common == Path(common.anchor) else os.path.relpath(cell, folder)
        except ValueError:      # another drive
            rel = str(cell)
        body = ["# saved by tal repl: the instructions of the session that ended ASMFREE",
                f'CELL "{Path(rel).as_posix()}"', ""]
        body += [a.source for a in self.accepted]
        try:
            p.write_text("\n".join(body) + "\n", encoding="utf-8")
        except OSError as exc:
            raise SessionError(f"cannot write {path}: {exc.strerror or exc}") from None
        return len(self.accepted)

    # ------------------------------------------------------------ the cell
    def where(self) -> dict:
        """Hand pose, joints, motor steps and the current wrench (what the cell reports now)."""
        snap = self.backend.snapshot()
        try:
            wrench: list[float] | None = [float(v) for v in self.backend.wrench()]
            wrench_error = ""
        except CellError as exc:
            wrench, wrench_error = None, str(exc)
        held = None
        sim = getattr(self.backend, "sim", None)
        if sim is not None and hasattr(sim, "held"):
            held = sim.held()
        return {"flange": snap.get("flange"), "joints_deg": snap.get("joints_deg"), "steps": snap.get("steps"),
                "wrench": wrench, "wrench_error": wrench_error, "held": held}

    def home(self) -> tuple[float, ...]:
        """Move to the cell's robot's home (the SIR-1's soft home: zero steps, joints 0, -90, 90,
        90, 0 deg) by free motion; returns the flange pose there (x, y, z, roll, pitch, yaw)."""
        robot = self.cell.robot
        pose = robot.forward(robot.home_joints_deg)
        limit = self.executor.limits.force_n      # checked finite when the executor was made
        try:
            self.backend.move_flange(pose, self.cell.defaults.speed_mm_s, limit)
        except KeyboardInterrupt:
            # as the executor does: hold where the arm is now, then let the prompt come back
            try:
                self.backend.servo_flange(self.backend.flange())
            except Exception:   # the cell is already in trouble; the interrupt is what matters
                pass
            raise
        return P.pose_of(pose)

    # ------------------------------------------------------------ the assembly
    def objects(self) -> list[dict]:
        """Every object and its sides, with their state in the session's assembly."""
        st = self.checker.state
        rows = []
        mated: dict[str, tuple[str | None, str]] = {}   # object -> (its side, the assembly side) of the task that put it there
        for a in self.accepted:
            if VERBS[a.task.verb].removes:
                mated.pop(a.task.obj, None)
            else:
                mated[a.task.obj] = (a.task.obj_side, a.task.asm_side)
        for name, o in self.cell.objects.items():
            kind = o.location.kind
            if kind == "fixed":
                state = "fixed"
            elif name in st.in_assembly:
                since = st.in_assembly[name]
                state = f"in the assembly since line {since}" if since else "in the assembly from the start"
            elif name in st.removed:
                state = f"removed at line {st.removed[name]}"
            else:
                state = "presented" if kind == "presented" else kind
            if name in self.left:
                state = f"{state}; but {self.left[name]}"
            if name in st.in_assembly and kind == "assembled" and name not in mated:
                # the cell model seats a part by its first end (runtime.cellmodel)
                end = next((n for n, s in o.sides.items() if s.kind == "end"), None)
                mated[name] = (end, o.location.assembled_in)
            sides = []
            for sname, s in o.sides.items():
                taken = st.occupied.get(sname)
                if taken:
                    by, at = taken
                    sstate = f"holds {by} " + (f"since line {at}" if at else "from the start")
                elif name in mated and mated[name][0] == sname:
                    sstate = f"in {mated[name][1]}"
                else:
                    sstate = "free"
                sides.append({"name": sname, "kind": s.kind, "state": sstate})
            rows.append({"name": name, "shape": o.shape, "state": state, "sides": sides})
        return rows


def _is_file(a, b) -> bool:
    """a and b name one existing file (os.path.samefile: device and inode)."""
    try:
        return os.path.exists(a) and os.path.exists(b) and os.path.samefile(a, b)
    except OSError:
        return False


def _what_is(given: str, session: "Session") -> str:
    if given == session.cell.path:
        return f"the cell model {given}"
    if given in session.read:
        return f"the program {given} read by :load"
    return f"the trace {given}"


def _same_file(a, b) -> bool:
    try:
        return Path(a).resolve() == Path(b).resolve()
    except OSError:
        return False
