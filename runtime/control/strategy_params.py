"""A strategy's parameters, as a cell model's `[strategies.NAME]` table gives them
(and `tal tune` writes them):

    [strategies.admittance]
    push_ratio = 0.6            # a field of AdmittanceGains
    search_radius_mm = 2.5
    [strategies.thesis]
    mx_th_nm = 0.02             # a threshold: replaces the planner's eq. 3.3 value for this strategy

Two kinds of key: the strategy's own (the fields of its parameter dataclass:
AdmittanceGains, FineMotion), and the insertion thresholds the planner
computes from eq. 3.3-3.4 (THRESHOLDS), which the table replaces for that
strategy. Fz_th1 is not among them: it is the instruction's FORCETHR.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from types import SimpleNamespace
from typing import Any, Protocol

from .io import MatingIO
from .result import MatingResult, PhaseHook

THRESHOLDS = ("fz_th2_n", "fx_th_n", "fy_th_n", "mx_th_nm", "my_th_nm", "max_rep")


class Strategy(Protocol):
    """A mating strategy as the executor runs it (ThesisInsert, AdmittanceInsert, Configured)."""

    @property
    def name(self) -> str: ...

    def run(self, io: MatingIO, params: Any, hook: PhaseHook | None = None) -> MatingResult: ...


def _classes():
    from runtime.control import STRATEGIES
    return STRATEGIES


def own_fields(name: str) -> dict:
    """The strategy's own parameters and their defaults."""
    cls = _classes()[name]
    return {f.name: f.default for f in fields(cls.PARAMS)}


def known(name: str) -> dict:
    """Every key `[strategies.NAME]` may hold -> its default (None: the plan's value)."""
    return {**own_fields(name), **{k: None for k in THRESHOLDS}}


def check_table(name: str, table: dict) -> list[tuple[str, str]]:
    """Problems of one `[strategies.NAME]` table: (key, why); [] when it is good."""
    strategies = _classes()
    if name not in strategies:
        return [("", f"unknown strategy {name!r}; known: {', '.join(sorted(strategies))}")]
    ok = known(name)
    out = []
    for k, v in table.items():
        if k not in ok:
            out.append((k, f"not a parameter of the {name} strategy; known: {', '.join(sorted(ok))}"))
        elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            out.append((k, f"{v!r} is not a number"))
        elif (k == "max_rep" or isinstance(ok[k], int)) and (not isinstance(v, int) or v < 1):
            out.append((k, f"{v!r}: a whole number, at least 1"))
        elif v <= 0:
            out.append((k, f"{v!r}: a parameter must be positive"))
    return out


@dataclass(frozen=True)
class Configured:
    """A strategy with the thresholds of its `[strategies.NAME]` table: runs the
    strategy with those thresholds in place of the plan's (a module-level class:
    it pickles to worker processes)."""
    strategy: Strategy
    thresholds: tuple = ()           # ((key, value), ...)

    @property
    def name(self) -> str:
        return self.strategy.name

    def run(self, io: MatingIO, params: Any, hook: PhaseHook | None = None) -> MatingResult:
        return self.strategy.run(io, with_thresholds(params, dict(self.thresholds)), hook)


def with_thresholds(params: Any, values: dict) -> Any:
    if not values:
        return params
    if dataclasses.is_dataclass(params) and not isinstance(params, type):
        return dataclasses.replace(params, **values)
    return SimpleNamespace(**{**vars(params), **values})


def configured(name: str, table: dict | None = None) -> Strategy:
    """The strategy `name` with a `[strategies.NAME]` table's values (ValueError for a bad one)."""
    table = dict(table or {})
    bad = check_table(name, table)
    if bad:
        raise ValueError("; ".join(f"strategies.{name}.{k}: {why}" if k else why for k, why in bad))
    cls = _classes()[name]
    own = {k: v for k, v in table.items() if k not in THRESHOLDS}
    strategy = cls(dataclasses.replace(cls.PARAMS(), **own))
    th = tuple(sorted((k, v) for k, v in table.items() if k in THRESHOLDS))
    return Configured(strategy, th) if th else strategy
