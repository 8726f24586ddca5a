"""A run's trace (runtime/trace.py) read into instructions, for the report.

The file is read by tal plot's reader (tal/trace_reader.py): its schema, its caps
on decompressed size and line length (a gzip bomb is cut short, said in a warning),
each bad record skipped and counted, never a traceback. A file with no trace record
at all is a ReportError. Here the records are grouped into instructions: a `task`
record starts one, else a change of line.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tal.trace_reader import TraceError, read_trace


class ReportError(Exception):
    """The file is not a trace, or holds nothing to report."""


def _num(v) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _nan(v) -> float:
    x = _num(v)
    return math.nan if x is None else x


@dataclass
class Instruction:
    """What one executed instruction left in the trace."""
    line: int
    source: str = ""
    t_start: float | None = None          # cell time of its `task` record (or first record)
    t_end: float | None = None            # cell time of its `result` record (or last record)
    result: dict | None = None            # the `result` record
    insert: dict | None = None            # the `insert` record: strategy, depth, the plan's thresholds
    events: list = field(default_factory=list)   # grant, move, grasp, release, dwell, mated
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))            # cycle times (cell s)
    wrench: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))  # Fx Fy Fz N, Mx My Mz N·m
    depth: np.ndarray = field(default_factory=lambda: np.zeros(0))        # mm, NaN where none
    phases: list = field(default_factory=list)
    prims: list = field(default_factory=list)

    @property
    def is_insertion(self) -> bool:
        return self.insert is not None or "INSERT" in self.prims

    @property
    def has_depth(self) -> bool:
        return bool(np.isfinite(self.depth).any())

    @property
    def ok(self) -> bool | None:
        if self.result is None:
            return None
        return bool(self.result.get("ok", self.result.get("robstate") == "ASMFREE"))

    @property
    def strategy(self) -> str:
        for rec in (self.insert, self.result):
            if rec and isinstance(rec.get("strategy"), str) and rec["strategy"]:
                return rec["strategy"]
        return ""

    def thresholds(self) -> dict:
        """The plan's thresholds of the insertion (numbers only; {} for a trace without them)."""
        th = (self.insert or {}).get("thresholds")
        if not isinstance(th, dict):
            return {}
        return {k: float(v) for k, v in th.items() if _num(v) is not None}

    def spans(self) -> list[tuple[str, float, float]]:
        """(phase, t_start, t_end) of each run of one phase, in cell time (as tal plot shades them)."""
        from tal.plots import phase_spans
        return phase_spans(self.t, self.phases)


@dataclass
class Run:
    """A whole trace: its instructions in the order they ran, and what could not be read."""
    path: str
    instructions: list
    records: int                 # trace records read
    skipped: int                 # lines that were not trace records, or records that made no sense
    render: dict | None = None   # the `render` record of `tal run --render`
    warnings: list = field(default_factory=list)   # the reader's: records skipped, a file cut short

    def summary(self) -> str:
        done = [i for i in self.instructions if i.result is not None]
        ok = sum(1 for i in done if i.ok)
        t = sum(_num(i.result.get("time_s")) or 0.0 for i in done)
        head = f"{ok}/{len(done)} tasks ASMFREE in {t:.2f} s of cell time"
        cut = [i for i in self.instructions if i.result is None]
        if cut:
            head += f"; {len(cut)} without a result (the run stopped during line {cut[-1].line})"
        return head


def read_records(path: str | Path) -> tuple[list[dict], int, list[str]]:
    """The good trace records of a file, how many were skipped and the warnings to print:
    the one reader tal plot uses (tal/trace_reader.py), with its schema and its caps on
    decompressed size and line length. OSError when it cannot be read; ReportError when
    no line of it is a trace record."""
    try:
        read = read_trace(path)
    except TraceError as exc:
        raise ReportError(str(exc)) from None
    return read.records, read.bad, read.warnings(str(path))


def _line(v) -> int | None:
    x = _num(v)
    return int(x) if x is not None and x == int(x) else None


def read_run(path: str | Path) -> Run:
    records, skipped, warnings = read_records(path)
    out: list[Instruction] = []
    cur: Instruction | None = None
    cols: dict = {}
    render = None

    def close():
        if cur is None:
            return
        if cols["t"]:
            cur.t = np.array(cols["t"], float)
            cur.wrench = np.array(cols["w"], float).reshape(-1, 6)
            cur.depth = np.array(cols["d"], float)
            cur.phases, cur.prims = cols["phase"], cols["prim"]
        out.append(cur)

    def start(line: int, rec: dict) -> Instruction:
        nonlocal cur, cols
        close()
        cur = Instruction(line=line, source=str(rec.get("source") or ""), t_start=float(rec["t"]))
        cols = {"t": [], "w": [], "d": [], "phase": [], "prim": []}
        return cur

    for rec in records:
        ev, t = rec["event"], float(rec["t"])
        if ev == "render":
            render = rec
            continue
        ln = _line(rec.get("line"))
        if ln is None:
            skipped += 1
            continue
        if ev == "task" or cur is None or (ln != cur.line and ev != "result"):
            cur = start(ln, rec)
        cur.t_end = t
        if ev == "cycle":
            w = rec.get("wrench")
            if not isinstance(w, list) or len(w) < 6 or any(_num(x) is None and x is not None for x in w[:6]):
                skipped += 1
                continue
            cols["t"].append(t)
            cols["w"].append([_nan(x) for x in w[:6]])
            cols["d"].append(_nan(rec.get("depth_mm")))
            cols["phase"].append(str(rec.get("phase") or rec.get("prim") or "?"))
            cols["prim"].append(str(rec.get("prim") or ""))
        elif ev == "insert":
            cur.insert = rec
        elif ev == "result":
            if ln == cur.line:
                cur.result = rec
                cur.source = cur.source or str(rec.get("source") or "")
            else:
                skipped += 1
        elif ev != "task":
            cur.events.append(rec)
    close()
    return Run(str(path), out, len(records), skipped, render, warnings)
