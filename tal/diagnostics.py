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

from runtime.sourcefile import source_lines

MAX_SHOWN = 50        # diagnostics printed; the rest are counted
SOURCE_WIDTH = 200    # characters of a long source line shown around the caret
MESSAGE_WIDTH = 300   # characters of a message or hint


def clip(text: str, width: int = 40) -> str:
    """Text for a message, cut in the middle when longer than width."""
    return text if len(text) <= width else f"{text[: width // 2]}…{text[-(width // 2 - 1):]}"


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
    code: str = ""          # what kind of diagnostic it is, for code that must tell (e.g. "not_a_program")

    def header(self, file: str | None = None) -> str:
        f = file if file is not None else self.file
        return f"{f}:{self.span.line}:{self.span.column}: {self.severity}: {clip(self.message, MESSAGE_WIDTH)}"

    def render(self, text: str | list[str], file: str | None = None) -> str:
        lines = source_lines(text) if isinstance(text, str) else text
        out = [self.header(file)]
        hint = clip(self.hint, MESSAGE_WIDTH) if self.hint else None
        ln = self.span.line
        if 1 <= ln <= len(lines):
            src = lines[ln - 1].expandtabs(1)
            width = len(str(ln))
            start = max(1, self.span.column)
            end = self.span.end_column if self.span.end_line == ln else len(src) + 1
            end = max(end, start + 1)
            src, start, end = _window(src, start, end)
            out.append(f"{' ' * 2}{ln} | {src}")
            out.append(f"{' ' * (2 + width)} | {' ' * (start - 1)}{'^' * (end - start)}")
            if hint:
                out.append(f"{' ' * (2 + width)} = hint: {hint}")
        elif hint:
            out.append(f"  = hint: {hint}")
        return "\n".join(out)

    def to_json(self, file: str | None = None) -> dict:
        """The machine-readable form (`--json`, `--format json`): 1-based lines and columns, end exclusive."""
        return {"file": file if file is not None else self.file, "line": self.span.line, "col": self.span.column,
                "end_line": self.span.end_line, "end_col": self.span.end_column, "severity": self.severity,
                "message": self.message, "hint": self.hint}


def _window(src: str, start: int, end: int) -> tuple[str, int, int]:
    """A long source line cut to SOURCE_WIDTH characters around the caret (columns 1-based, end exclusive)."""
    if len(src) <= SOURCE_WIDTH:
        return src, start, end
    end = min(end, start + SOURCE_WIDTH // 2)           # a caret run is at most half the window
    lo = max(0, min(start - 1 - SOURCE_WIDTH // 4, len(src) - SOURCE_WIDTH))
    hi = lo + SOURCE_WIDTH
    head = "…" if lo > 0 else ""
    tail = "…" if hi < len(src) else ""
    return head + src[lo:hi] + tail, start - lo + len(head), end - lo + len(head)


def render_all(diags: list["Diagnostic"], text: str | list[str], file: str | None = None,
               limit: int = MAX_SHOWN) -> list[str]:
    """The first `limit` diagnostics rendered (in source order), then a line counting the rest."""
    lines = source_lines(text) if isinstance(text, str) else text
    ordered = sorted(diags, key=sort_key)
    out = [d.render(lines, file) for d in ordered[:limit]]
    if len(ordered) > limit:
        rest = ordered[limit:]
        errors = sum(d.severity == "error" for d in rest)
        out.append(f"... and {len(rest)} more ({errors} error{'s' if errors != 1 else ''}); "
                   f"the JSON output lists them all")
    return out


def nearest(word: str, choices, n: int = 1) -> list[str]:
    """The known names closest to a misspelt one (case-insensitive)."""
    upper = {c.upper(): c for c in choices}
    return [upper[m] for m in difflib.get_close_matches(word.upper(), list(upper), n=n, cutoff=0.6)]


class DidYouMean(str):
    """The hint "did you mean X?", carrying X itself (`.word`) for the editor's quick fix."""
    word: str

    def __new__(cls, word: str):
        text = super().__new__(cls, f"did you mean {word}?")
        text.word = word
        return text

    def __reduce__(self):
        return (DidYouMean, (self.word,))


def did_you_mean(word: str, choices) -> DidYouMean | None:
    m = nearest(word, choices)
    return DidYouMean(m[0]) if m else None


def sort_key(d: Diagnostic):
    return (d.span.line, d.span.column, d.message)
