"""Parse TAL text into a Program, collecting syntax errors line by line.

The fast path parses the whole text at once. If that fails, recovery keeps
the statements before the error, diagnoses the bad line on its own and goes
on from the next line, so that all syntax errors are reported (not just the
first), the good lines still reach the checker, and each line is parsed about
once whatever the number of errors.
"""
from __future__ import annotations

import functools
import re
from importlib import resources
from pathlib import Path

from lark import Lark, Token, Transformer, UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from runtime.sourcefile import source_lines
from tal import grammar_cache
from tal.diagnostics import Diagnostic, Span, clip, nearest
from tal.syntax import Constraint, Header, Instruction, Program, Value, Word

POSITIONS = ("a verb", "an object name", "the object's side", "a relation (AGAINST, FIT or COPLANAR)",
             "the assembly side")
EXAMPLE = "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0"
RELATIONS = ("FIT", "AGAINST", "COPLANAR")
MODIFIERS = ("GUARDED", "FREE_MOVE")


def grammar_text() -> str:
    try:
        return resources.files("tal.grammar").joinpath("tal.lark").read_text(encoding="utf-8")
    except (ModuleNotFoundError, FileNotFoundError):
        # running from a source tree that is not installed
        return (Path(__file__).resolve().parent.parent / "grammar" / "tal.lark").read_text(encoding="utf-8")


_QUANTITY = re.compile(r"([-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)[ \t]*(.*)")


class _ToAst(Transformer):
    """Builds the AST while Lark parses (no parse tree in between).

    `line0` is the number of lines before the text being parsed (recovery
    parses pieces of a program). Every statement is also appended to
    `collected` as soon as it is reduced, so that when a piece fails to parse
    the statements before the error are kept without parsing them again.
    """

    def __init__(self):
        super().__init__()
        self.reset(0)

    def reset(self, line0: int) -> None:
        self.line0 = line0
        self.collected: list[Header | Instruction] = []
        self.bad: list[Diagnostic] = []

    def _span(self, tok: Token) -> Span:
        assert tok.line is not None and tok.column is not None and tok.end_line is not None \
            and tok.end_column is not None      # a parsed token has its position
        return Span(tok.line + self.line0, tok.column, tok.end_line + self.line0, tok.end_column)

    def _word(self, tok: Token) -> Word:
        return Word(str(tok).upper(), self._span(tok), tok.type != "NAME")

    def start(self, items):
        return items

    def header(self, items):
        cell, string = items
        h = Header(str(string)[1:-1], Span(cell.line + self.line0, cell.column, string.end_line + self.line0,
                                           string.end_column))
        self.collected.append(h)
        return h

    def constraint(self, items):
        name_tok, op_tok, tok = items
        name = self._word(name_tok)
        span = self._span(tok)
        if tok.type == "QUANTITY":
            m = _QUANTITY.fullmatch(str(tok))
            value = Value(str(tok), span, float(m.group(1)), m.group(2) or None, None)
        else:
            value = Value(str(tok), span, None, None, str(tok).upper())
        return Constraint(name, self._word(op_tok), value, Span(name.span.line, name.span.column, span.end_line, span.end_column))

    def instruction(self, items):
        verb, obj, side, rel, asm = (self._word(t) for t in items[:5])
        # "VERB OBJ SIDE BLOCKS_SIDE4 GUARDED" parses (the words stand one slot to the left):
        # the checker, which knows the cell's sides, says which word is missing
        rest = items[5:]
        modifier = self._word(rest[0]) if rest and isinstance(rest[0], Token) else None
        constraints = tuple(c for c in rest if isinstance(c, Constraint))
        last = constraints[-1].span if constraints else (modifier or asm).span
        ins = Instruction(verb, obj, side, rel, asm, modifier, constraints,
                          Span(verb.span.line, verb.span.column, last.end_line, last.end_column))
        self.collected.append(ins)
        return ins


def _missing_relation(word: str, keyword: bool) -> bool:
    """A word in the relation's slot that is no relation, nor a misspelt one."""
    return not keyword and not nearest(word, RELATIONS)


def _no_relation(word: str, span: Span) -> Diagnostic:
    return Diagnostic(f"expected a relation (FIT, AGAINST, COPLANAR) before {clip(word.upper())}", span,
                      f"an instruction reads: {EXAMPLE}")


_TRANSFORMER = _ToAst()


@functools.lru_cache(maxsize=1)
def lark_parser() -> Lark:
    # Every node's span is taken from its tokens, which always carry line and
    # column; copying positions into tree meta as well (propagate_positions)
    # would add 20 % to the parse and serve no one.
    text = grammar_text()
    return Lark(text, parser="lalr", propagate_positions=False, maybe_placeholders=False,
                transformer=_TRANSFORMER, cache=grammar_cache.cache_file(text))


def _build(statements) -> Program:
    return Program(tuple(s for s in statements if isinstance(s, Header)),
                   tuple(s for s in statements if isinstance(s, Instruction)))


NOT_A_PROGRAM = "this looks like a cell model (TOML), not a TAL program"


def parse(text: str) -> tuple[Program, list[Diagnostic]]:
    """Parse a whole program. Returns the program (the lines that parsed) and syntax errors."""
    parser = lark_parser()
    src = text if text.endswith("\n") else text + "\n"
    _TRANSFORMER.reset(0)
    try:
        parser.parse(src)
        return _build(_TRANSFORMER.collected), list(_TRANSFORMER.bad)
    except UnexpectedInput as exc:
        statements, diags = _recover(parser, src, exc)
    if looks_like_a_cell_model(text, diags):
        first = min(d.span.line for d in diags)
        return Program((), ()), [Diagnostic(NOT_A_PROGRAM, Span.point(first, 1),
                                            "give a cell model with --cell PATH, or name it in the program: "
                                            'CELL "cells/thesis.toml"', code="not_a_program")]
    return _build(statements), diags


def is_not_a_program(diags: list[Diagnostic]) -> bool:
    """The parse found a cell model, not a program: nothing else is worth saying about it."""
    return len(diags) == 1 and diags[0].code == "not_a_program"


# After a bad line, recovery parses a piece of this many lines, doubling it
# with each piece that parses: a file with one error is parsed about once in
# all, a file with an error on every line costs one short parse a line.
_FIRST_PIECE = 64


def _recover(parser: Lark, src: str, exc: UnexpectedInput | None) -> tuple[list, list[Diagnostic]]:
    """Every statement and syntax error of `src`, whose parse from its first line failed with `exc`."""
    lines = src.split("\n")[:-1]          # src ends with "\n"; a line is what "\n" ends
    starts = [0]
    for ln in lines:
        starts.append(starts[-1] + len(ln) + 1)
    statements, diags = [], []
    first, end, size = 0, len(lines), _FIRST_PIECE   # the piece just parsed: lines first+1 .. end
    while True:
        bad = None if exc is None else _error_line(exc)
        if exc is None or (bad is not None and first + bad <= end):
            statements.extend(_TRANSFORMER.collected)     # what the piece reduced before any error
            diags.extend(_TRANSFORMER.bad)
        if exc is None:
            first, size = end, size * 2
        else:
            # the bad line on its own; with no usable position, every line of the piece
            todo = range(first + bad, first + bad + 1) if bad and first + bad <= end else range(first + 1, end + 1)
            for n in todo:
                good, diag = _parse_line(parser, lines[n - 1], n)
                statements.extend(good)
                diags.extend([diag] if diag else [])
            first, size = todo[-1], _FIRST_PIECE
        if first >= len(lines):
            return statements, diags
        end = min(len(lines), first + size)
        _TRANSFORMER.reset(first)
        try:
            parser.parse(src[starts[first]:starts[end]])
            exc = None
        except UnexpectedInput as e:
            exc = e


def _error_line(exc: UnexpectedInput) -> int | None:
    """The line of a parse error, 1-based within the text parsed, when Lark knows it."""
    line = getattr(exc, "line", None)
    return line if isinstance(line, int) and line >= 1 else None


def _parse_line(parser: Lark, line: str, n: int) -> tuple[list, Diagnostic | None]:
    """The statements of line n parsed on its own, or its syntax error."""
    if not line.strip():
        return [], None
    _TRANSFORMER.reset(n - 1)
    try:
        parser.parse(line + "\n")
    except UnexpectedInput as exc:
        return [], _syntax_error(exc, line, n)
    return list(_TRANSFORMER.collected), next(iter(_TRANSFORMER.bad), None)


_TOML_TABLE = re.compile(r"\s*\[\[?[^\]]+\]\]?\s*(#.*)?")
_TOML_KEY = re.compile(r"\s*[A-Za-z0-9_.\"'-]+\s*=\s*\S.*")


def looks_like_a_cell_model(text: str, diags: list[Diagnostic]) -> bool:
    """A TOML file given as a program: it has a [table], and most of its lines are errors that look like TOML."""
    code = [ln for ln in source_lines(text) if ln.strip() and not ln.lstrip().startswith("#")]
    if len(code) < 3 or len(diags) < 0.8 * len(code):     # a line typed at the REPL is not a file
        return False
    tables = sum(1 for ln in code if _TOML_TABLE.fullmatch(ln))
    toml = sum(1 for ln in code if _TOML_TABLE.fullmatch(ln) or _TOML_KEY.fullmatch(ln))
    return tables >= 1 and toml >= 0.8 * len(code)


def _token_span(n: int, tok: Token) -> Span:
    """The token's columns on line n (a token from the lexer always has its position)."""
    assert tok.column is not None and tok.end_column is not None
    return Span(n, tok.column, n, tok.end_column)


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
            return Diagnostic(f"constraint {_t(prev[-2]) if len(prev) > 1 else ''} needs a number or a name after {_t(prev[-1])}",
                              Span.point(n, col), "e.g. FORCETHR.EQ. 8.0")
        return Diagnostic(f"unexpected character {ch!r}", Span.point(n, col),
                          "TAL words are letters, digits and '_'; comments start with '#'")
    assert isinstance(exc, (UnexpectedToken, UnexpectedEOF))   # UnexpectedCharacters returned above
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
    if words == 5 and tok.type in ("OP", "EQUALS") and _missing_relation(str(prev[3]), prev[3].type != "NAME"):
        # "VERB OBJ SIDE BLOCKS_SIDE4 FORCETHR.EQ. 8": a constraint name where the assembly side belongs
        return _no_relation(str(prev[3]), _token_span(n, prev[3]))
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
        return Diagnostic(f"constraint {_t(prev[-2]) if len(prev) > 1 else ''} needs a value after {_t(prev[-1])}, found {_describe(tok)}",
                          span, "e.g. FORCETHR.EQ. 8.0 or STRATEGY.EQ. ADMITTANCE")
    if tok.type == "QUANTITY" and prev and prev[-1].type == "NAME":
        return Diagnostic(f"constraint {_t(prev[-1]).upper()} needs .EQ. before its value", span, f"{_t(prev[-1]).upper()}.EQ. {_t(tok)}")
    if tok.type == "QUANTITY":
        return Diagnostic(f"a value must follow a constraint name and .EQ., found {_describe(tok)}", span,
                          "e.g. FORCETHR.EQ. 8.0")
    if prev and prev[-1].type == "NAME" and words >= 6 and prev[-2].type == "QUANTITY":
        return _not_a_unit(prev[-1], _token_span(n, prev[-1]))
    if prev and prev[-1].type == "NAME" and words >= 6 and tok.type in ("NAME", "MODIF", "OPERVERB", "RELTYPE"):
        return Diagnostic(f"'{_t(prev[-1])}' is followed by {_describe(tok)}: a constraint needs .EQ. and a value", 
                          _token_span(n, prev[-1]), "e.g. FORCETHR.EQ. 8.0; only one modifier is allowed")
    return Diagnostic(f"unexpected {_describe(tok)}", span, f"an instruction reads: {EXAMPLE}")


def _incomplete(line: str, n: int, col: int) -> Diagnostic:
    prev = _tokens_before(line, col)
    if prev and prev[0].type == "CELL":
        return Diagnostic("CELL needs the cell model's file name in double quotes", Span.point(n, col), 'CELL "cells/thesis.toml"')
    if prev and prev[-1].type in ("OP", "EQUALS"):
        return Diagnostic(f"constraint {_t(prev[-2]) if len(prev) > 1 else ''} has no value", Span.point(n, col), "e.g. FORCETHR.EQ. 8.0")
    if len(prev) == 4 and _missing_relation(str(prev[3]), prev[3].type != "NAME"):
        w = clip(str(prev[3]).upper())
        return Diagnostic(f"incomplete instruction: expected a relation (FIT, AGAINST, COPLANAR) before {w}, "
                          f"or the assembly side after it", _token_span(n, prev[3]),
                          f"an instruction reads: {EXAMPLE}")
    if len(prev) < 5:
        return Diagnostic(f"incomplete instruction: {POSITIONS[len(prev)]} is missing here", Span.point(n, col),
                          f"an instruction reads: {EXAMPLE}")
    last = prev[-1]
    span = _token_span(n, last)
    if len(prev) >= 2 and prev[-2].type == "QUANTITY":
        return _not_a_unit(last, span)
    if str(last).upper() in MODIFIERS:
        return Diagnostic(f"a second modifier {_t(last).upper()}: an instruction takes at most one", span)
    return Diagnostic(f"'{_t(last)}' needs .EQ. and a value to be a constraint", span, "e.g. FORCETHR.EQ. 8.0")


def _not_a_unit(tok: Token, span: Span) -> Diagnostic:
    return Diagnostic(f"'{_t(tok)}' is not a unit, or a constraint is missing its .EQ.", span,
                      "units: N, kN, Nm, N.mm, mm, um, cm, m, in, deg, rad, mm/s, s, ms, min, kg, g")


def _describe(tok: Token) -> str:
    kinds = {"OPERVERB": "the verb", "RELTYPE": "the relation", "MODIF": "the modifier", "QUANTITY": "the number",
             "OP": "the comparison", "EQUALS": "the sign", "NAME": "", "STRING": "the string", "CELL": "CELL"}
    kind = kinds.get(tok.type, "")
    return f"{kind} '{_t(tok)}'" if kind else f"'{_t(tok)}'"


def _t(tok: Token) -> str:
    """A token's text for a message: a 100 KB word is not repeated whole."""
    return clip(str(tok))
