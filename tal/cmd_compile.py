"""`tal compile PROGRAM`: the robot-level plan, as text (the golden form) or JSON."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from runtime.plan import to_json, to_text
from tal.cli import UsageError
from tal.cmd_common import (add_program_arguments, compile_args, failure_json, print_json, program_inputs,
                            refuse_input_as_output, summary)

HELP = "compile a program into a robot-level plan"


def add_arguments(parser):
    add_program_arguments(parser)
    parser.add_argument("-o", "--output", metavar="FILE", help="write the plan here instead of standard output")
    parser.add_argument("--format", choices=("text", "json"), default="text",
                        help="json: the plan as JSON; when the program has errors, {ok: false, diagnostics: [...]}")


def main(args) -> int:
    comp = compile_args(args)
    if not comp.ok:
        if args.format == "json":
            print_json(failure_json(comp))
        print(summary(comp), file=sys.stderr)
        return 1
    assert comp.program is not None and comp.cell is not None and comp.plan is not None   # comp.ok
    refuse_input_as_output({"-o": args.output}, program_inputs(comp, args))
    out = to_text(comp.plan) if args.format == "text" else json.dumps(to_json(comp.plan), indent=1) + "\n"
    if args.output:
        try:
            Path(args.output).write_text(out, encoding="utf-8")
        except OSError as exc:
            raise UsageError(f"cannot write {args.output}: {exc.strerror}") from None
    else:
        sys.stdout.write(out)
    return 0
