"""Reading a run's trace for `tal plot`, whatever the file holds.

A trace is JSON lines (runtime/trace.py), plain or gzip-compressed (told by its
first two bytes, not its name). Anything may be in the file: a torn last line, a
record from another tool, NaN, strings where numbers belong, 100k nested
brackets, a damaged gzip body, a gzip bomb. Each record is checked by one small
schema function (`record_problem`) against the fields the plots use; a bad record
is skipped and counted, and the reader stops after MAX_TRACE_BYTES of decompressed
text, so time and memory stay bounded for any input.

A schema library (jsonschema) was not used: its `number` accepts NaN and 1e308
and it has no notion of "a finite value within the sensor's plausible range",
which is most of what has to be checked here; the check is a dozen lines.
"""
from __future__ import annotations

import gzip
import json
import math
import zlib
from dataclasses import dataclass, field
from pathlib import Path

MAX_TRACE_BYTES = 32 * 1024 * 1024      # decompressed; the demo (80 s of cell time) is 0.9 MB
MAX_RECORD_BYTES = 64 * 1024            # a cycle record is ~300 bytes
MAX_LINE = 10**7                        # a source line number
MAX_TIME_S = 1e9                        # cell time (about 30 years)
MAX_VALUE = 1e6                         # N, N·m, mm: far beyond any sensor or stroke of the cell


class TraceError(Exception):
    """The file is not a trace, or holds nothing to plot."""


@dataclass
class TraceRead:
    """The good records of a trace, and what was left out of it."""
    records: list = field(default_factory=list)
    bad: int = 0                         # records skipped
    first_bad: tuple[int, str] | None = None   # (line number in the file, why)
    truncated: str = ""                  # why reading stopped early ("" = read to the end)

    def skip(self, lineno: int, why: str) -> None:
        self.bad += 1
        if self.first_bad is None:
            self.first_bad = (lineno, why)

    def warnings(self, name: str) -> list[str]:
        out = []
        if self.first_bad is not None:      # set with the first skip
            ln, why = self.first_bad
            out.append(f"{name}: skipped {self.bad} bad record{'s' if self.bad > 1 else ''} "
                       f"(the first on line {ln}: {why})")
        if self.truncated:
            out.append(f"{name}: {self.truncated}")
        return out


# ------------------------------------------------------------------ the schema
_MISSING = object()


def _number(v, lo=-MAX_VALUE, hi=MAX_VALUE) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and lo <= v <= hi


def _opt_number(v) -> bool:
    return v is _MISSING or v is None or _number(v)


def _opt_str(v) -> bool:
    return v is _MISSING or v is None or isinstance(v, str)


def _wrench(v) -> bool:
    return isinstance(v, list) and len(v) >= 6 and all(_number(x) for x in v[:6])


def _number_dict(v) -> bool:
    return v is _MISSING or v is None or (isinstance(v, dict) and all(_opt_number(x) for x in v.values()))


# the fields the plots read, per event; other events and fields are not looked at
_FIELDS = {
    "cycle": {"wrench": (_wrench, "a list of six finite numbers"), "depth_mm": (_opt_number, "a finite number")},
    "insert": {"strategy": (_opt_str, "text"), "thresholds": (_number_dict, "finite numbers by name")},
    "result": {"robstate": (_opt_str, "text"), "failure": (_opt_str, "text"), "detail": (_opt_str, "text"),
               "depth_mm": (_opt_number, "a finite number"), "corrections": (_number_dict, "counts by name"),
               "strategy": (_opt_str, "text")},
    "dwell": {"seconds": (lambda v: _number(v, 0.0, MAX_TIME_S), "a finite duration ≥ 0"),
              "action": (_opt_str, "text")},
}
_COMMON = {"prim": (_opt_str, "text"), "phase": (_opt_str, "text"), "source": (_opt_str, "text")}


def record_problem(rec) -> str | None:
    """Why `rec` is not a trace record the plots can use, or None when it is."""
    if not isinstance(rec, dict):
        return "not a JSON object"
    if not isinstance(rec.get("event"), str):
        return '"event" is not text'
    if not _number(rec.get("t"), -MAX_TIME_S, MAX_TIME_S):
        return '"t" is not a finite time in s'
    ln = rec.get("line")
    if not (isinstance(ln, int) and not isinstance(ln, bool) and 0 <= ln <= MAX_LINE):
        return '"line" is not a line number'
    for key, (ok, what) in {**_COMMON, **_FIELDS.get(rec["event"], {})}.items():
        if not ok(rec.get(key, _MISSING)):
            return f'"{key}" of a {rec["event"]} record is not {what}'
    return None


# ------------------------------------------------------------------ the file
def _open_binary(path: Path):
    """The file's bytes, decompressed when it starts with gzip's magic number."""
    raw = open(path, "rb")
    if raw.peek(2)[:2] == b"\x1f\x8b":
        return gzip.GzipFile(fileobj=raw, mode="rb"), raw
    return raw, raw


def read_trace(path: str | Path) -> TraceRead:
    """The good records of a trace file. OSError when it cannot be opened; TraceError
    when no record of it is usable (the message says why)."""
    path = Path(path)
    out = TraceRead()
    stream, raw = _open_binary(path)
    total, lineno = 0, 0
    try:
        while True:
            try:
                data = stream.readline(MAX_RECORD_BYTES + 1)
                if not data:
                    break
                lineno += 1
                total += len(data)
                if len(data) > MAX_RECORD_BYTES and not data.endswith(b"\n"):
                    while data and not data.endswith(b"\n") and total <= MAX_TRACE_BYTES:
                        data = stream.readline(1 << 20)       # the rest of the too-long line, unkept
                        total += len(data)
                    out.skip(lineno, f"longer than {_size(MAX_RECORD_BYTES)}")
                else:
                    _parse(data, lineno, out)
            except (gzip.BadGzipFile, zlib.error, EOFError):
                out.truncated = f"the gzip data is damaged or cut short after line {lineno}: the rest was not read"
                break
            if total > MAX_TRACE_BYTES:
                out.truncated = (f"only the first {_size(MAX_TRACE_BYTES)} (decompressed) were read; "
                                 f"plot a shorter trace or one --line")
                break
    finally:
        stream.close()
        raw.close()
    if not out.records:
        raise TraceError(f"{path} is not a trace: {_why_empty(out)}")
    return out


def _size(n: int) -> str:
    return f"{n // 2**20} MB" if n >= 2**20 else f"{n // 1024} KB"


def _parse(data: bytes, lineno: int, out: TraceRead) -> None:
    if not data.strip():
        return
    try:
        rec = json.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        out.skip(lineno, "not UTF-8 text")
        return
    except (ValueError, RecursionError):     # bad JSON, digits beyond Python's limit, deep nesting
        out.skip(lineno, "not JSON")
        return
    why = record_problem(rec)
    if why:
        out.skip(lineno, why)
    else:
        out.records.append(rec)


def _why_empty(out: TraceRead) -> str:
    if out.first_bad is None:               # nothing skipped
        return out.truncated or "it is empty"
    ln, why = out.first_bad
    return (f"no line of it is a trace record (JSON with `t`, `line` and `event`); "
            f"{out.bad} bad, the first on line {ln}: {why}" + (f"; {out.truncated}" if out.truncated else ""))
