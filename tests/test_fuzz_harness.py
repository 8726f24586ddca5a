"""The fuzz harness (tests/fuzz/run_fuzz.py): its short form, and that it can fail.

The full form is a command (see the README): python tests/fuzz/run_fuzz.py
"""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "fuzz"))
import run_fuzz  # noqa: E402


def _short(target, n, tmp_path):
    c = run_fuzz.fuzz(target, n, seed=1, timeout=5.0, out=tmp_path)
    assert c.cases == n
    detail = "\n".join((Path(p).with_suffix(".txt") if not p.endswith(".gz") else Path(p[:-9] + ".txt")).read_text()[:2000]
                       for p in c.saved[:3])
    return c, detail


def test_plot_fuzz_short_form(tmp_path):
    c, detail = _short("traces", 12, tmp_path)
    assert (c.traceback, c.hang, c.crash) == (0, 0, 0), detail
    assert set(c.exits) <= {"0", "1", "2"} and c.exits.get("0")           # most mutated traces still draw


def test_program_fuzz_short_form(tmp_path):
    c, detail = _short("programs", 200, tmp_path)
    assert (c.traceback, c.hang, c.crash) == (0, 0, 0), detail


def test_cell_model_fuzz_short_form(tmp_path):
    c, detail = _short("cells", 60, tmp_path)
    assert (c.traceback, c.hang, c.crash) == (0, 0, 0), detail


def test_the_harness_counts_tracebacks_and_hangs_and_keeps_the_inputs(tmp_path):
    with run_fuzz.Runner(timeout=0.3) as runner:
        assert runner.run("selftest", b"raise")[0] == "traceback"
        kind, text, dt = runner.run("selftest", b"hang")
        assert kind == "hang" and dt < 10
        assert runner.run("selftest", b"ok")[:2] == ("ok", "0")            # a fresh worker after the hang
    inputs = [d for _, d in run_fuzz.cases("selftest", 8, 3)]
    c = run_fuzz.fuzz("selftest", 8, seed=3, timeout=0.3, out=tmp_path)
    assert (c.traceback, c.hang) == (inputs.count(b"raise"), inputs.count(b"hang")) and c.failures > 0
    assert sorted(Path(p).read_bytes() for p in c.saved) == sorted(d for d in inputs if d != b"ok")


def test_a_real_traceback_is_caught_in_process(tmp_path, monkeypatch):
    run_fuzz.prepare(tmp_path)
    from tal import cmd_check
    monkeypatch.setattr(cmd_check, "main", lambda args: 1 / 0)
    kind, text = run_fuzz.run_case("programs", b"x", tmp_path)
    assert kind == "traceback" and "ZeroDivisionError" in text


def test_the_mutations_are_the_ones_asked_for():
    progs = [d for _, d in run_fuzz.cases("programs", 250, 1)]
    text = b"\n".join(progs)
    for needle in (b"nan", b"inf", b"1e400", b"-0", "\u2028".encode(), b"\xef\xbb\xbf", b"\x0c", b"\x00"):
        assert needle in text, needle
    assert any(len(max(p.split(b"\n"), key=len)) > 10_000 for p in progs)          # long lines
    assert any(_not_utf8(p) for p in progs)
    cells = b"\n".join(d for _, d in run_fuzz.cases("cells", 120, 1))
    for needle in (b"= nan", b"= inf", b"= true", b'= "text"', b"# ", b"1.0, 1.0, 1.0"):
        assert needle in cells, needle
    traces = [d for _, d in run_fuzz.cases("traces", 30, 1)]
    assert any(t[:2] == b"\x1f\x8b" for t in traces) and any(b"NaN" in t for t in traces)
    assert run_fuzz.cases("traces", 3, 1) and [d for _, d in run_fuzz.cases("traces", 3, 1)] == traces[:3]


def _not_utf8(data):
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return True
    return False
