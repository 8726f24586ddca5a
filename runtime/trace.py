"""The trace of a run: one JSON object a line, flushed as it is written.

Every record has `t` (cell time, s), `line` (the instruction's source line),
`prim` (the primitive's kind) and `event`; control-cycle records add `phase`,
`wrench` (Fx Fy Fz N, Mx My Mz N·m, as the sensor reports it), `depth_mm`,
`joints_deg`, `steps` and `hand` (x y z mm, roll pitch deg of the wrist).
A crash or Ctrl-C loses nothing already measured.
"""
from __future__ import annotations

import json
import math
from pathlib import Path


def _clean(v):
    if isinstance(v, float):
        return round(v, 6) if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if hasattr(v, "tolist"):
        return _clean(v.tolist())
    return v


class Trace:
    def __init__(self, path: str | Path | None):
        self.path = str(path) if path else None
        self._f = open(path, "w", encoding="utf-8", buffering=1) if path else None
        self.records = 0

    def write(self, **record) -> None:
        if self._f is None:
            return
        self._f.write(json.dumps(_clean(record), separators=(",", ":")) + "\n")
        self._f.flush()
        self.records += 1

    def close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_trace(path: str | Path) -> list[dict]:
    """Every record of a trace file (a torn last line, from a crash, is skipped)."""
    out = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return out
