"""The `tal` command line: one sub-command per module `tal.cmd_<name>`.

Each command module defines `HELP` (one line), `add_arguments(parser)` and
`main(args) -> int`. Modules are imported only when their command runs, so
`tal check` never pays for (or depends on) MuJoCo.

Exit codes everywhere: 0 success, 1 the program/task failed or has errors,
2 usage error (bad flag, missing file).
"""
from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType

# name -> one-line help; the module is tal.cmd_<name>
COMMANDS = {
    "check": "check a program against its cell model",
    "compile": "compile a program into a robot-level plan",
    "kin": "SIR-1 forward / inverse kinematics",
    "emulate": "serve emulated SIR-1 and FS6-120A devices",
    "run": "run a program on the simulator or on serial devices",
    "bench": "Monte Carlo benchmark of insertion strategies",
    "tune": "tune a strategy's parameters on bench trials",
    "repl": "interactive assembly, one instruction at a time",
    "plot": "plot the forces of a run trace",
    "lsp": "the language server for editors (LSP over stdio)",
    "gspn": "the Petri net of the station for a program: structure and performance",
    "report": "an interactive HTML report of a run trace",
}


class UsageError(Exception):
    """A problem with how tal was called (exit code 2); `data` adds keys to its --json failure object."""

    def __init__(self, message: str, **data):
        super().__init__(message)
        self.data = data


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse exits 2 as well; keep its message short
        self.print_usage(sys.stderr)
        print(f"tal: error: {message}", file=sys.stderr)
        raise _BadArguments(message)


class _BadArguments(SystemExit):
    """argparse refused the command line (exit code 2); the message is kept for --json."""

    def __init__(self, message: str):
        super().__init__(2)
        self.message = message


def _load(name: str) -> ModuleType | None:
    try:
        return importlib.import_module(f"tal.cmd_{name}")
    except ModuleNotFoundError as exc:
        if exc.name == f"tal.cmd_{name}":
            return None
        raise


def build_parser(argv: list[str]) -> tuple[argparse.ArgumentParser, ModuleType | None]:
    parser = _Parser(prog="tal", description="TAL, a task-level assembly language")
    parser.add_argument("--version", action="version", version="tal 0.1.0")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    wanted = next((a for a in argv if not a.startswith("-")), None)
    module = None
    for name, help_text in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == wanted:
            module = _load(name)
            if module is not None:
                module.add_arguments(p)
    return parser, module


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser, module = build_parser(argv)
    try:
        args = parser.parse_args(argv)
    except _BadArguments as exc:
        if "--json" in argv or "--format=json" in argv or any(a == "--format" and b == "json"
                                                               for a, b in zip(argv, argv[1:])):
            _usage_json(exc.message)
        raise
    if args.command is None:
        parser.print_help()
        return 2
    if module is None:
        print(f"tal: the '{args.command}' command is not available in this build yet", file=sys.stderr)
        return 2
    try:
        return int(module.main(args) or 0)
    except UsageError as exc:
        print(f"tal {args.command}: error: {exc}", file=sys.stderr)
        if getattr(args, "json", False) or getattr(args, "format", None) == "json":
            _usage_json(str(exc), exc.data)
        return 2
    except KeyboardInterrupt:
        print(f"tal {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


def _usage_json(message: str, data: dict | None = None) -> None:
    """--json promises JSON on standard output, also for a usage error."""
    from tal.cmd_common import message_json, print_json
    print_json({"ok": False, "diagnostics": [message_json(message)], "error": "usage", "message": message,
                **(data or {})})


if __name__ == "__main__":
    # run the module's importable twin, so that tal.cli.UsageError is one class
    from tal.cli import main as _main
    raise SystemExit(_main())
