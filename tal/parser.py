"""Parse TAL text into a Program, collecting syntax errors line by line.

The fast path parses the whole text at once. If that fails, every line is
parsed on its own so that all syntax errors are reported (not just the first)
and the good lines still reach the checker.
"""
from __future__ import annotations

import functools
import re
from importlib import resources
from pathlib import Path

from lark import Lark, Token, Transformer, UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from tal.diagnostics import Diagnostic, Span
from tal.syntax import Constraint, Header, Instruction, Program, Value, Word

POSITIONS = ("a verb", "an object name", "the object's side", "a relation (AGAINST, FIT or COPLANAR)",
             "the assembly side")
EXAMPLE = "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0"


def grammar_text() -> str:
    try:
        return resources.files("tal.grammar").joinpath("tal.lark").read_text(encoding="utf-8")
    except (ModuleNotFoundError, FileNotFoundError):
        # running from a source tree that is not installed
        return (Path(__file__).resolve().parent.parent / "grammar" / "tal.lark").read_text(encoding="utf-8")




_QUANTITY = re.compile(r"([-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)[ \t]*(.*)")


def _word(tok: Token) -> Word:
    return Word(str(tok).upper(), Span.of(tok), tok.type != "NAME")


class _ToAst(Transformer):
    def start(self, items):
        return items

    def header(self, items):
        cell, string = items
        return Header(str(string)[1:-1], Span(cell.line, cell.column, string.end_line, string.end_column))

    def constraint(self, items):
        name_tok, op_tok, tok = items
        name = _word(name_tok)
        span = Span.of(tok)
        if tok.type == "QUANTITY":
            m = _QUANTITY.fullmatch(str(tok))
            value = Value(str(tok), span, float(m.group(1)), m.group(2) or None, None)
        else:
            value = Value(str(tok), span, None, None, str(tok).upper())
        return Constraint(name, _word(op_tok), value, Span(name.span.line, name.span.column, span.end_line, span.end_column))

    def instruction(self, items):
        verb, obj, side, rel, asm = (_word(t) for t in items[:5])
        rest = items[5:]
        modifier = _word(rest[0]) if rest and isinstance(rest[0], Token) else None
        constraints = tuple(c for c in rest if isinstance(c, Constraint))
        last = constraints[-1].span if constraints else (modifier or asm).span
        return Instruction(verb, obj, side, rel, asm, modifier, constraints,
                           Span(verb.span.line, verb.span.column, last.end_line, last.end_column))


@functools.lru_cache(maxsize=1)
def lark_parser() -> Lark:
    # The AST is built while parsing (no parse tree in between), and every node's
    # span is taken from its tokens, which always carry line and column; copying
    # positions into tree meta as well (propagate_positions) would add 20 % to
    # the parse and serve no one.
    return Lark(grammar_text(), parser="lalr", propagate_positions=False, maybe_placeholders=False,
                transformer=_ToAst(), cache=_cache_file())


def _cache_file() -> str | bool:
    """Lark's compiled-grammar cache, in the user's cache folder when there is one to write."""
    import os
    import tempfile
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    for folder in (os.path.join(base, "tal"), os.path.join(tempfile.gettempdir(), f"tal-{os.getuid()}")):
        try:
            os.makedirs(folder, exist_ok=True)
            if os.access(folder, os.W_OK):
                return os.path.join(folder, "grammar-lalr.cache")
        except OSError:
            continue
    return False


def _build(statements) -> Program:
    return Program(tuple(s for s in statements if isinstance(s, Header)),
                   tuple(s for s in statements if isinstance(s, Instruction)))


def parse(text: str) -> tuple[Program, list[Diagnostic]]:
    """Parse a whole program. Returns the program (the lines that parsed) and syntax errors."""
    parser = lark_parser()
    src = text if text.endswith("\n") else text + "\n"
    try:
        return _build(parser.parse(src)), []
    except UnexpectedInput:
        pass
    statements, diags = [], []
    for n, line in enumerate(src.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            tree = parser.parse("\n" * (n - 1) + line + "\n")
        except UnexpectedInput as exc:
            diags.append(_syntax_error(exc, line, n))
            continue
        statements.extend(tree)
    return _build(statements), diags


def _tokens_before(line: str, column: int) -> list[Token]:
    try:
        return [t for t in lark_parser().lex(line[: column - 1]) if t.type not in ("_NL", "WS", "COMMENT")]
    except UnexpectedInput:
        return []


def _syntax_error(exc: UnexpectedInput, line: str, n: int) -> Diagnostic:
    if isinstance(exc, UnexpectedEOF) or getattr(exc, "line", -1) in (-1, None):
        col = len(line.rstrip()) + 1
    else:
        col = exc.column
    if isinstance(exc, UnexpectedToken) and exc.token.type in ("_NL", "$END"):
        col = len(line.split("#", 1)[0].rstrip()) + 1
        return _incomplete(line, n, col)
    if isinstance(exc, UnexpectedCharacters):
        ch = line[col - 1] if col - 1 < len(line) else ""
        prev = _tokens_before(line, col)
        if prev and prev[-1].type == "OP":
            return Diagnostic(f"constraint {prev[-2] if len(prev) > 1 else ''} needs a number or a name after {prev[-1]}",
                              Span.point(n, col), "e.g. FORCETHR.EQ. 8.0")
        return Diagnostic(f"unexpected character {ch!r}", Span.point(n, col),
                          "TAL words are letters, digits and '_'; comments start with '#'")
    tok = exc.token
    span = Span(n, col, n, col + max(1, len(str(tok))))
    prev = _tokens_before(line, col)
    words = len(prev)
    if prev and prev[0].type == "CELL":
        return Diagnostic("CELL takes the cell model's file name in double quotes", span, 'CELL "cells/thesis.toml"')
    if tok.type == "STRING":
        return Diagnostic("a quoted string can only follow CELL", span, 'CELL "cells/thesis.toml"')
    if tok.type == "CELL":
        return Diagnostic("CELL must stand alone on the first line of the program", span)
    if words < 5:
        what = POSITIONS[words]
        found = _describe(tok)
        hint = f"an instruction reads: {EXAMPLE}"
        if tok.type in ("OP", "EQUALS"):
            hint = "constraints come after the five words verb, object, side, relation, assembly side"
        return Diagnostic(f"expected {what}, found {found}", span, hint)
    if prev and prev[-1].type == "QUANTITY" and tok.type == "NAME" and words >= 6:
        nxt = line[span.end_column - 1:].lstrip()
        if not nxt.startswith(".") and not nxt.startswith("="):
            return _not_a_unit(tok, span)
    if prev and prev[-1].type in ("OP", "EQUALS"):
        return Diagnostic(f"constraint {prev[-2] if len(prev) > 1 else ''} needs a value after {prev[-1]}, found {_describe(tok)}",
                          span, "e.g. FORCETHR.EQ. 8.0 or STRATEGY.EQ. ADMITTANCE")
    if tok.type == "QUANTITY" and prev and prev[-1].type == "NAME":
        return Diagnostic(f"constraint {str(prev[-1]).upper()} needs .EQ. before its value", span, f"{str(prev[-1]).upper()}.EQ. {tok}")
    if tok.type == "QUANTITY":
        return Diagnostic(f"a value must follow a constraint name and .EQ., found {_describe(tok)}", span,
                          "e.g. FORCETHR.EQ. 8.0")
    if prev and prev[-1].type == "NAME" and words >= 6 and prev[-2].type == "QUANTITY":
        return _not_a_unit(prev[-1], Span(n, prev[-1].column, n, prev[-1].end_column))
    if prev and prev[-1].type == "NAME" and words >= 6 and tok.type in ("NAME", "MODIF", "OPERVERB", "RELTYPE"):
        return Diagnostic(f"'{prev[-1]}' is followed by {_describe(tok)}: a constraint needs .EQ. and a value", 
                          Span(n, prev[-1].column, n, prev[-1].end_column), "e.g. FORCETHR.EQ. 8.0; only one modifier is allowed")
    return Diagnostic(f"unexpected {_describe(tok)}", span, f"an instruction reads: {EXAMPLE}")


def _incomplete(line: str, n: int, col: int) -> Diagnostic:
    prev = _tokens_before(line, col)
    if prev and prev[0].type == "CELL":
        return Diagnostic("CELL needs the cell model's file name in double quotes", Span.point(n, col), 'CELL "cells/thesis.toml"')
    if prev and prev[-1].type in ("OP", "EQUALS"):
        return Diagnostic(f"constraint {prev[-2] if len(prev) > 1 else ''} has no value", Span.point(n, col), "e.g. FORCETHR.EQ. 8.0")
    if len(prev) < 5:
        return Diagnostic(f"incomplete instruction: {POSITIONS[len(prev)]} is missing here", Span.point(n, col),
                          f"an instruction reads: {EXAMPLE}")
    last = prev[-1]
    span = Span(n, last.column, n, last.end_column)
    if len(prev) >= 2 and prev[-2].type == "QUANTITY":
        return _not_a_unit(last, span)
    if str(last).upper() in MODIFIERS:
        return Diagnostic(f"a second modifier {str(last).upper()}: an instruction takes at most one", span)
    return Diagnostic(f"'{last}' needs .EQ. and a value to be a constraint", span, "e.g. FORCETHR.EQ. 8.0")


MODIFIERS = ("GUARDED", "FREE_MOVE")


def _not_a_unit(tok: Token, span: Span) -> Diagnostic:
    return Diagnostic(f"'{tok}' is not a unit, or a constraint is missing its .EQ.", span,
                      "units: N, kN, Nm, N.mm, mm, um, cm, m, in, deg, rad, mm/s, s, ms, min, kg, g")


def _describe(tok: Token) -> str:
    kinds = {"OPERVERB": "the verb", "RELTYPE": "the relation", "MODIF": "the modifier", "QUANTITY": "the number",
             "OP": "the comparison", "EQUALS": "'='", "NAME": "", "STRING": "the string", "CELL": "CELL"}
    kind = kinds.get(tok.type, "")
    return f"{kind} '{tok}'".strip() if kind else f"'{tok}'"
