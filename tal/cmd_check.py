"""`tal check PROGRAM`: parse and check against the cell model; no plan output."""
from __future__ import annotations

import sys

from tal.cmd_common import add_program_arguments, compile_args, summary

HELP = "check a program against its cell model"


def add_arguments(parser):
    add_program_arguments(parser)
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing when the program is clean")


def main(args) -> int:
    comp = compile_args(args)
    if not comp.ok:
        print(summary(comp), file=sys.stderr)
        return 1
    if not args.quiet:
        print(summary(comp))
    return 0
