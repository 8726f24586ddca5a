"""The trace of a run: one JSON object a line, flushed as it is written.

Every record has `t` (cell time, s), `line` (the instruction's source line),
`prim` (the primitive's kind) and `event`; control-cycle records add `phase`,
`wrench` (Fx Fy Fz N, Mx My Mz N·m, as the sensor reports it), `depth_mm`,
`joints_deg`, `steps` (the SIR-1's motor steps, else null) and `flange` (x y z mm,
roll pitch yaw deg of the flange in {B}). `move` records carry their `target` and
`grant` records their `pose` in the same six numbers.
A crash or Ctrl-C loses nothing already measured.

A trace being written is locked (an exclusive flock, taken before the file is
emptied): a second run on the same file fails with TraceInUse and leaves the
first one's records alone, instead of interleaving torn records with them.
"""
from __future__ import annotations

import errno
import fcntl
import json
import math
import os
import stat
from pathlib import Path


class TraceInUse(OSError):
    """Another run is writing this trace."""

    def __init__(self, path: str):
        super().__init__(errno.EBUSY, "it is in use by another run (locked)", path)


def _clean(v):
    if isinstance(v, float):
        return round(v, 6) if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        # a cycle's record is mostly short lists of floats (wrench, joints, flange): those inline
        return [(round(x, 6) if math.isfinite(x) else None) if type(x) is float else _clean(x) for x in v]
    if hasattr(v, "tolist"):
        return _clean(v.tolist())
    return v


class Trace:
    def __init__(self, path: str | Path | None):
        self.path = str(path) if path else None
        self._f = _open_locked(self.path) if self.path else None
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


def _open_locked(path: str):
    """Open for writing, locked, and only then emptied: a locked trace is never truncated."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise TraceInUse(path) from None
    except OSError:
        os.close(fd)
        raise
    if stat.S_ISREG(os.fstat(fd).st_mode):
        os.ftruncate(fd, 0)
    return os.fdopen(fd, "w", encoding="utf-8", buffering=1)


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
