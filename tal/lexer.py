"""A Pygments lexer for TAL: highlighting in the REPL as you type (prompt_toolkit) and in HTML.

Registered under the `pygments.lexers` entry point, with the alias `tal-assembly`: Pygments itself ships
a lexer called `tal` (for Uxntal, also on *.tal files) and looks at its own lexers first, so
`pygmentize -l tal-assembly prog.tal` is the way to ask for this one.
The words come from tal.vocabulary, so a new verb or constraint is highlighted without touching this file.
"""
from __future__ import annotations

from pygments.lexer import RegexLexer, bygroups, words
from pygments.token import Comment, Keyword, Name, Number, Operator, String, Text, Whitespace

from tal.vocabulary import CONSTRAINTS, MODIFIERS, RELATIONS, STRATEGIES, VERBS

_UNIT = r"(?:N\.mm|N·m|N\.m|Nmm|Nm|kN|N|mm/s|cm/s|m/s|mm|um|cm|m|in|deg|rad|ms|min|s|kg|g)\b"
_NUMBER = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"


class TalLexer(RegexLexer):
    name = "TAL (task-level assembly)"
    aliases = ["tal-assembly"]
    filenames: list[str] = []      # *.tal is Uxntal's in Pygments; ask for this lexer by name
    mimetypes = ["text/x-tal"]
    flags = 0

    tokens = {
        "root": [
            (r"[ \t]+", Whitespace),
            (r"\n", Whitespace),
            (r"#.*$", Comment.Single),
            (r'(?i)(CELL)(\s+)("[^"\n]*")', bygroups(Keyword.Namespace, Whitespace, String.Double)),
            (words(tuple(VERBS), prefix=r"(?i)\b", suffix=r"\b"), Keyword),
            (words(tuple(RELATIONS), prefix=r"(?i)\b", suffix=r"\b"), Operator.Word),
            (words(tuple(MODIFIERS), prefix=r"(?i)\b", suffix=r"\b"), Keyword.Pseudo),
            (words(tuple(CONSTRAINTS), prefix=r"(?i)\b", suffix=r"\b"), Name.Attribute),
            (r"(?i)\.[A-Z]{2}\.|=", Operator),
            (rf"({_NUMBER})([ \t]*)({_UNIT})?", bygroups(Number.Float, Whitespace, Keyword.Type)),
            (words(tuple(STRATEGIES), prefix=r"(?i)\b", suffix=r"\b"), Name.Constant),
            (r"[A-Za-z_][A-Za-z0-9_]*", Name.Variable),
            (r".", Text),
        ],
    }
