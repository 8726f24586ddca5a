"""What `tal check`, `tal compile`, `tal run` and `tal bench` share: reading a program, output paths, JSON."""
from __future__ import annotations

import json
import os
import sys

from runtime.sourcefile import SourceFileError, read_source, read_source_stream
from tal.cli import UsageError
from tal.compiler import Compilation, compile_text


def add_program_arguments(parser):
    parser.add_argument("program", help="the TAL program (.tal), or - for standard input")
    parser.add_argument("--cell", metavar="PATH", help="cell model (TOML); overrides the program's CELL header")


def read_program(args) -> tuple[str, str]:
    try:
        if args.program == "-":
            return read_source_stream(sys.stdin), "<stdin>"
        return read_source(args.program, "program"), args.program
    except FileNotFoundError:
        raise UsageError(f"no such program file: {args.program}") from None
    except SourceFileError as exc:
        raise UsageError(str(exc)) from None


def wants_json(args) -> bool:
    """The command was asked for JSON on standard output (`--json`, `--format json`)."""
    return bool(getattr(args, "json", False)) or getattr(args, "format", None) == "json"


def compile_args(args) -> Compilation:
    """Compile the program named on the command line; print its problems to stderr (not in JSON mode)."""
    if args.cell is not None and not os.path.exists(args.cell):
        raise UsageError(f"no such cell model file: {args.cell}")
    text, file = read_program(args)
    comp = compile_text(text, file, args.cell)
    if (comp.diagnostics or comp.cell_error) and not wants_json(args):
        report = comp.report()
        if report:
            print(report, file=sys.stderr)
    return comp


def summary(comp: Compilation) -> str:
    n = len(comp.errors) + (len(comp.cell_error.problems) if comp.cell_error else 0)
    ins = len(comp.program.instructions) if comp.program else 0
    if n:
        return f"{comp.file}: {n} error{'s' if n != 1 else ''}"
    assert comp.cell is not None     # no error: the cell model was read
    return f"{comp.file}: ok, {ins} instruction{'s' if ins != 1 else ''}, cell {comp.cell.name}"


def failure_json(comp: Compilation) -> dict:
    """What `--json` prints when a program does not compile."""
    return {"ok": False, "file": comp.file, "diagnostics": comp.diagnostics_json()}


def message_json(message: str, file: str | None = None, line: int | None = None, hint: str | None = None) -> dict:
    """One diagnostic without a source column (a usage error, a refusal of the backend, a device failure)."""
    return {"file": file, "line": line, "col": None, "end_line": line, "end_col": None,
            "severity": "error", "message": message, "hint": hint}


def print_json(data: dict) -> None:
    print(json.dumps(data), flush=True)


def json_failure(args, message: str, file: str | None = None, line: int | None = None) -> None:
    """In JSON mode, the failure as {"ok": false, "diagnostics": [...]} on standard output (the text went to stderr)."""
    if wants_json(args):
        print_json({"ok": False, "diagnostics": [message_json(message, file, line)]})


def refuse_input_as_output(outputs: dict[str, str | None], inputs) -> None:
    """A usage error when an output path (flag -> path) names one of the inputs: writing it would destroy it.

    Compared as files (os.path.samefile: same device and inode), so a second
    name, a link or a relative path of an input is caught too.
    """
    for flag, out in outputs.items():
        if not out or not os.path.exists(out):
            continue
        for given in inputs:
            if given and given != "-" and os.path.exists(given) and os.path.samefile(out, given):
                raise UsageError(f"{flag} {out} is the input {given}: refusing to overwrite it")


def program_inputs(comp: Compilation, args) -> list[str]:
    """The files a compiled program was read from: the program and its cell model."""
    return [args.program, comp.cell_path or args.cell]
