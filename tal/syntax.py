"""The abstract syntax of TAL: frozen dataclasses, each with its source span."""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from tal.diagnostics import Span


class Word(NamedTuple):
    """One word of an instruction (a named tuple: the parser makes one per token)."""
    text: str          # upper case
    span: Span
    keyword: bool      # lexed as a known keyword (verb, relation, modifier)


@dataclass(frozen=True)
class Value:
    text: str                  # as written
    span: Span
    number: float | None       # for a quantity
    unit: str | None           # as written, None if no unit
    name: str | None           # for a symbolic value, e.g. STRATEGY.EQ. ADMITTANCE


@dataclass(frozen=True)
class Constraint:
    name: Word
    op: Word
    value: Value
    span: Span


@dataclass(frozen=True)
class Instruction:
    verb: Word
    obj: Word
    side: Word
    relation: Word
    asm_side: Word
    modifier: Word | None
    constraints: tuple[Constraint, ...]
    span: Span

    @property
    def line(self) -> int:
        return self.span.line


@dataclass(frozen=True)
class Header:
    path: str
    span: Span


@dataclass(frozen=True)
class Program:
    headers: tuple[Header, ...]
    instructions: tuple[Instruction, ...]
