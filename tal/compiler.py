"""From program text to a plan: parse, find the cell model, check, plan, check reach.

Everything that can be checked is checked here, before any backend sees the
plan: nothing moves a robot until the whole program is clean.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from runtime.cellmodel import CellModel, CellModelError, load_cell
from runtime.plan import Plan
from runtime.sourcefile import read_source, source_lines
from tal.checker import Checker, Task
from tal.diagnostics import Diagnostic, Span, render_all, sort_key
from tal.parser import is_not_a_program, parse
from tal.path_checks import path_diagnostics
from tal.plan_checks import plan_diagnostics
from tal.planner import plan_tasks
from tal.syntax import Program


@dataclass
class Compilation:
    file: str
    text: str
    program: Program | None = None
    cell: CellModel | None = None
    cell_path: str = ""
    tasks: list[Task] = field(default_factory=list)
    plan: Plan | None = None
    diagnostics: list[Diagnostic] = field(default_factory=list)
    cell_error: CellModelError | None = None

    @property
    def ok(self) -> bool:
        return not self.errors and self.cell_error is None

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]

    def report(self) -> str:
        """Every problem, rendered; the cell model's first."""
        parts = []
        if self.cell_error is not None:
            parts.append(str(self.cell_error))
        parts.extend(render_all(self.diagnostics, self.text, self.file))
        return "\n".join(parts)

    def diagnostics_json(self) -> list[dict]:
        """Every problem, in source order, as `--json` and `--format json` print them; the cell model's first."""
        out = []
        if self.cell_error is not None:
            e = self.cell_error
            key = f" [{e.key}]" if getattr(e, "key", "") else ""
            out.append({"file": e.path, "line": e.line, "col": None, "end_line": e.line, "end_col": None,
                        "severity": "error", "message": f"cell model{key}: {e.message}", "hint": None})
        out.extend(d.to_json(self.file) for d in sorted(self.diagnostics, key=sort_key))
        return out


def resolve_cell(program: Program, file: str, cell_override: str | None) -> tuple[str | None, list[Diagnostic]]:
    diags = []
    headers = program.headers
    for h in headers[1:]:
        diags.append(Diagnostic("a second CELL header: a program names one cell model", h.span,
                                f"the first is on line {headers[0].span.line}"))
    if headers and program.instructions and program.instructions[0].line < headers[0].span.line:
        diags.append(Diagnostic("CELL must come before the first instruction", headers[0].span))
    if cell_override:
        return cell_override, diags
    if not headers:
        diags.append(Diagnostic("no cell model: the program has no CELL header", Span.point(1, 1),
                                'start the program with CELL "cells/thesis.toml", or pass --cell PATH'))
        return None, diags
    base = Path(file).parent if file and file != "<stdin>" else Path(".")
    return str(base / headers[0].path), diags


def compile_text(text: str, file: str, cell_override: str | None = None, cell: CellModel | None = None,
                 check_reach: bool = True) -> Compilation:
    comp = Compilation(file, text)
    program, diags = parse(text)
    comp.program = program
    comp.diagnostics.extend(diags)
    if is_not_a_program(diags):
        return comp
    if cell is None:
        cell_path, cdiags = resolve_cell(program, file, cell_override)
        comp.diagnostics.extend(cdiags)
        if cell_path is None:
            return comp
        comp.cell_path = cell_path
        try:
            cell = load_cell(cell_path)
        except CellModelError as exc:
            if exc.file:
                span = program.headers[0].span if program.headers and not cell_override else Span.point(1, 1)
                hint = "CELL paths are relative to the program's folder" if exc.file == "missing" else None
                comp.diagnostics.append(Diagnostic(f"cell model {cell_path}: {exc.message}", span, hint))
            else:
                comp.cell_error = exc
            return comp
    else:
        comp.cell_path = cell.path
    comp.cell = cell
    checker = Checker(cell, source_lines(text))
    comp.tasks = checker.check(program)
    comp.diagnostics.extend(checker.diags)
    # the clean tasks are planned also when other lines have errors, so that every error is listed at once
    settled: dict = {}
    plan, pdiags = plan_tasks(cell, comp.tasks, comp.cell_path, settled)
    comp.diagnostics.extend(pdiags)
    comp.diagnostics.extend(plan_diagnostics(cell, plan, comp.tasks))
    comp.diagnostics.extend(path_diagnostics(cell, plan, comp.tasks, settled))      # the hand's swept free paths
    if check_reach:
        from tal.reach import reach_diagnostics
        comp.diagnostics.extend(reach_diagnostics(cell, plan, {t.line: t.span for t in comp.tasks}))
    comp.plan = None if comp.errors else plan
    return comp


def compile_file(path: str, cell_override: str | None = None) -> Compilation:
    return compile_text(read_source(path), path, cell_override)
