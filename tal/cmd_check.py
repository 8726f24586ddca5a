"""`tal check PROGRAM`: parse and check against the cell model; no plan output."""
from __future__ import annotations

import sys

from tal.cmd_common import add_program_arguments, compile_args, failure_json, print_json, summary

HELP = "check a program against its cell model"


def add_arguments(parser):
    add_program_arguments(parser)
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing when the program is clean")
    parser.add_argument("--format", choices=("text", "json"), default="text",
                        help="json: one object on standard output, {ok, diagnostics: [...]}, for editors and CI")


def main(args) -> int:
    comp = compile_args(args)
    if args.format == "json":
        if not comp.ok:
            print_json(failure_json(comp))
            return 1
        assert comp.program is not None and comp.cell is not None and comp.plan is not None   # comp.ok
        print_json({"ok": True, "file": comp.file, "instructions": len(comp.program.instructions),
                    "cell": comp.cell.name, "diagnostics": comp.diagnostics_json()})
        return 0
    if not comp.ok:
        print(summary(comp), file=sys.stderr)
        return 1
    if not args.quiet:
        print(summary(comp))
    return 0
