"""Diagnostics in the style of rustc and mypy.

    prog.tal:3:18: error: unknown object PEG9
       3 | SIMP_PEG_IN_HOLE PEG9 PEG3_SIDE1 FIT BLOCKS_SIDE4
         |                  ^^^^
         = hint: did you mean PEG3?
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import NamedTuple


class Span(NamedTuple):
    """A source range. A named tuple, not a dataclass: the parser makes one per token."""
    line: int          # 1-based
    column: int        # 1-based
    end_line: int
    end_column: int    # exclusive

    @staticmethod
    def of(meta_or_token) -> "Span":
        m = meta_or_token
        return Span(m.line, m.column, m.end_line, m.end_column)

    @staticmethod
    def point(line: int, column: int) -> "Span":
        return Span(line, column, line, column + 1)


@dataclass(frozen=True)
class Diagnostic:
    message: str
    span: Span
    hint: str | None = None
    severity: str = "error"
    file: str = ""

    def header(self, file: str | None = None) -> str:
        f = file if file is not None else self.file
        return f"{f}:{self.span.line}:{self.span.column}: {self.severity}: {self.message}"

    def render(self, text: str | list[str], file: str | None = None) -> str:
        lines = text.splitlines() if isinstance(text, str) else text
        out = [self.header(file)]
        ln = self.span.line
        if 1 <= ln <= len(lines):
            src = lines[ln - 1].expandtabs(1)
            width = len(str(ln))
            start = max(1, self.span.column)
            end = self.span.end_column if self.span.end_line == ln else len(src) + 1
            end = max(end, start + 1)
            out.append(f"{' ' * 2}{ln} | {src}")
            out.append(f"{' ' * (2 + width)} | {' ' * (start - 1)}{'^' * (end - start)}")
            if self.hint:
                out.append(f"{' ' * (2 + width)} = hint: {self.hint}")
        elif self.hint:
            out.append(f"  = hint: {self.hint}")
        return "\n".join(out)


def nearest(word: str, choices, n: int = 1) -> list[str]:
    """The known names closest to a misspelt one (case-insensitive)."""
    upper = {c.upper(): c for c in choices}
    return [upper[m] for m in difflib.get_close_matches(word.upper(), list(upper), n=n, cutoff=0.6)]


def did_you_mean(word: str, choices) -> str | None:
    m = nearest(word, choices)
    return f"did you mean {m[0]}?" if m else None


def sort_key(d: Diagnostic):
    return (d.span.line, d.span.column, d.message)
