"""`tal repl`: interactive assembly, one instruction at a time, on the simulator or serial devices.

At a terminal: prompt_toolkit line editing, a persistent history and
completion from the cell model. Without one (stdin is a pipe or a file) the
lines are read one by one, one result line is printed per instruction, and
the exit code is 0 when every instruction ended ASMFREE, 1 otherwise.
"""
from __future__ import annotations

import sys
from pathlib import Path

from tal import viewing
from tal.cli import UsageError
from tal.cmd_run import add_backend_arguments, make_backend, open_failure

HELP = "interactive assembly, one instruction at a time"
DEFAULT_CELL = Path("programs") / "cells" / "thesis.toml"
DEFAULT_HISTORY = "~/.tal_history"


def add_arguments(parser):
    parser.add_argument("--cell", metavar="PATH",
                        help=f"cell model (TOML); default {DEFAULT_CELL.as_posix()} when it exists")
    add_backend_arguments(parser)
    parser.add_argument("--history", metavar="FILE",
                        help=f"history file of the interactive prompt (default {DEFAULT_HISTORY})")
    parser.add_argument("--trace", metavar="FILE", help="write the trace of what runs here (JSON lines); :trace changes it")
    viewing.add_arguments(parser)


def _cell_path(args) -> Path:
    if args.cell is not None:
        p = Path(args.cell)
        if not p.is_file():
            raise UsageError(f"no such cell model file: {args.cell}")
        return p
    if DEFAULT_CELL.is_file():
        return DEFAULT_CELL
    raise UsageError(f"no cell model: pass --cell PATH ({DEFAULT_CELL.as_posix()} is not in this folder)")


def _history_file(args) -> str:
    path = Path(args.history if args.history else DEFAULT_HISTORY).expanduser()
    try:
        with open(path, "a", encoding="utf-8"):
            pass
    except OSError as exc:
        if args.history:
            raise UsageError(f"cannot write the history file {args.history}: {exc.strerror or exc}") from None
        print(f"tal repl: note: no history between sessions: cannot write {path}", file=sys.stderr)
        return ""
    return str(path)


def main(args) -> int:
    from runtime.cell import CellError
    from runtime.cellmodel import CellModelError, load_cell
    from tal.repl import Repl
    from tal.session import Session, SessionError

    viewing.check(args)
    try:
        cell = load_cell(_cell_path(args))
    except CellModelError as exc:
        print(exc, file=sys.stderr)
        return 2
    interactive = sys.stdin.isatty() and sys.stdout.isatty()
    history = _history_file(args) if interactive else ""
    try:
        session = Session(cell, lambda model: make_backend(args, model), strategy=args.strategy,
                          trace_path=args.trace)
    except OSError as exc:
        raise UsageError(f"cannot write the trace {args.trace}: {exc.strerror or exc}") from None
    except SessionError as exc:
        raise UsageError(str(exc)) from None
    except (CellError, ImportError) as exc:
        print(f"tal repl: {open_failure(args, exc)}", file=sys.stderr)
        return 1
    from runtime.trace import loop_text
    ideal = list(getattr(session.backend, "idealised", ()))
    repl = Repl(session, describe_backend=(f", seed {args.seed}" if args.backend == "sim" else "")
                + "".join(f", IDEALISED: {w}" for w in ideal) + f"; {loop_text(session.backend)}")
    if not interactive:           # stdout is one line per instruction: what the loop is goes to stderr
        print(f"tal repl: {loop_text(session.backend)}", file=sys.stderr)
        for w in ideal:
            print(f"tal repl: IDEALISED: {w}", file=sys.stderr)
    from runtime import interrupts
    # SIGTERM as Ctrl-C: after the current MOVE; at a terminal prompt_toolkit keeps its own SIGINT
    previous = interrupts.install(sigint=not interactive)
    view = viewing.follow_session(args, session)
    try:
        if interactive:
            return repl.run_interactive(history)
        return repl.run_lines(sys.stdin)
    except interrupts.Terminated:
        print("tal repl: terminated: the arm holds after its current MOVE", file=sys.stderr)
        return 143
    finally:
        interrupts.restore(previous)
        if view is not None:
            view.close()
        session.close()
