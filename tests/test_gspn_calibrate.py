"""Calibration of the station's net from `tal bench --json` and from `tal run --trace`."""
import math
from pathlib import Path

import pytest

from runtime.fake_backend import FakeBackend
from runtime.executor import Executor
from runtime.gspn.calibrate import CalibrationError, from_bench, from_traces, task_tries
from runtime.gspn.net import Deterministic, Exponential, Fitted
from runtime.gspn.params import defaults
from runtime.trace import Trace, read_trace
from tal.compiler import compile_file

ROOT = Path(__file__).resolve().parent.parent


def compiled(name):
    comp = compile_file(str(ROOT / "programs" / name))
    assert comp.ok, comp.report()
    return comp


def bench_summary():
    """The shape `tal bench --json` prints (tal/cmd_bench.to_json), with the README's 500-trial figures."""
    return {"program": "programs/peg_in_hole.tal", "line": 5, "peg_side": "PEG3_SIDE1", "hole_side": "BLOCKS_SIDE4",
            "depth_mm": 20.0, "cell": "sim", "trials": 500, "seed": 1,
            "strategies": [
                {"name": "thesis", "trials": 500, "successes": 312, "success_rate": 0.624, "ci95": [0.581, 0.665],
                 "median_time_s": 4.59, "p95_time_s": 20.9, "p99_peak_force_n": 25.4,
                 "failures": {"lost_hole": 84, "timeout": 104}},
                {"name": "admittance", "trials": 500, "successes": 500, "success_rate": 1.0, "ci95": [0.992, 1.0],
                 "median_time_s": 2.81, "p95_time_s": 3.36, "p99_peak_force_n": 10.4, "failures": {}}]}


def test_bench_gives_the_failure_frequencies_and_the_insertion_law():
    shapes, params = defaults(compiled("demo.tal").plan)
    out, notes = from_bench(params, shapes, bench_summary(), "b.json", "thesis")
    assert out["L7.p_timeout"].value == pytest.approx(104 / 500) and out["L7.p_timeout"].n == 500
    assert out["L7.p_otherfail"].value == pytest.approx(84 / 500)
    assert "lost_hole 84" in out["L7.p_otherfail"].source and "b.json" in out["L7.p_otherfail"].source
    sigma = math.log(20.9 / 4.59) / 1.6448536269514722
    mean = 4.59 * math.exp(sigma ** 2 / 2)
    contact = 4 / 5                                    # the guarded contact before the INSERT, from the plan
    law = out["L7.mate"].value
    assert isinstance(law, Fitted) and out["L7.mate"].n == 312
    assert law.mean == pytest.approx(mean + contact)
    assert law.cv * law.mean == pytest.approx(math.sqrt(math.expm1(sigma ** 2)) * mean)
    # only the bench's own insertion (PEG3 into BLOCKS_SIDE4) is calibrated
    assert out["L8.p_timeout"] is params["L8.p_timeout"] and not out["L8.mate"].measured
    assert notes == ["line 7: insertion calibrated from b.json (thesis)"]


def test_bench_default_strategy_is_the_executors():
    shapes, params = defaults(compiled("demo.tal").plan)
    out, _ = from_bench(params, shapes, bench_summary(), "b.json")
    assert out["L7.p_timeout"].value == 0 and out["L7.p_otherfail"].value == 0
    assert "admittance" in out["L7.mate"].source


def test_bench_with_trials_is_used_trial_by_trial():
    shapes, params = defaults(compiled("peg_in_hole.tal").plan)
    data = bench_summary()
    times = [2.0, 2.5, 3.0, 3.5]
    data["outcomes"] = ([{"strategy": "admittance", "ok": True, "time_s": t} for t in times]
                        + [{"strategy": "thesis", "ok": True, "time_s": 99.0}])
    out, _ = from_bench(params, shapes, data, "b.json")
    law = out["L5.mate"].value
    sd = float(__import__("numpy").std(times, ddof=1))
    assert law.mean == pytest.approx(2.75 + 0.8) and law.cv * law.mean == pytest.approx(sd)
    assert len(law.samples) == 4 and min(law.samples) == pytest.approx(2.8)


def test_bench_of_another_insertion_or_no_bench_is_an_error():
    shapes, params = defaults(compiled("demo.tal").plan)
    data = bench_summary()
    data["peg_side"], data["hole_side"] = "PEG9_SIDE1", "BLOCKS_SIDE4"
    with pytest.raises(CalibrationError, match="PEG9_SIDE1 into BLOCKS_SIDE4, which this program does not insert"):
        from_bench(params, shapes, data, "b.json")
    with pytest.raises(CalibrationError, match="not the JSON of `tal bench --json`"):
        from_bench(params, shapes, {"x": 1}, "b.json")
    with pytest.raises(CalibrationError, match="no strategy spiral"):
        from_bench(params, shapes, bench_summary(), "b.json", "spiral")


def run_traced(comp, path, **cell):
    with Trace(path) as tr:
        Executor(comp.cell, FakeBackend(comp.cell, **cell), tr).run(comp.plan)
    return read_trace(path)


def test_trace_stage_times_are_the_recorded_intervals(tmp_path):
    comp = compiled("demo.tal")
    recs = run_traced(comp, tmp_path / "a.jsonl")
    shapes, params = defaults(comp.plan)
    out, notes = from_traces(params, shapes, [("a.jsonl", recs)])
    t = {r["event"]: r["t"] for r in recs if r.get("line") == 7 and r["event"] in ("grant", "grasp", "result")}
    assert out["L7.grasp"].value == Exponential(t["grasp"] - t["grant"])      # one sample: the model's law kept
    assert out["L7.grasp"].n == 1 and out["L7.grasp"].source.startswith("trace a.jsonl")
    assert isinstance(out["L7.orient"].value, Deterministic)
    assert out["L7.p_objfail"].value == 0 and out["L7.p_objfail"].n == 1
    # the fake cell's CRIP_SHT never reaches its force: MATFAIL before TOUT, and line 13 never ran
    assert out["L12.p_otherfail"].value == 1.0
    assert any("line 13: not in the traces" in n for n in notes)
    assert any("REQ -> GNT took 0 s" in n for n in notes)


def test_two_traces_pool_their_samples(tmp_path):
    comp = compiled("peg_in_hole.tal")
    a = run_traced(comp, tmp_path / "a.jsonl")
    b = run_traced(comp, tmp_path / "b.jsonl", grasp_ok=False)
    shapes, params = defaults(comp.plan)
    out, _ = from_traces(params, shapes, [("a.jsonl", a), ("b.jsonl", b)])
    assert out["L5.p_objfail"].value == pytest.approx(0.5) and out["L5.p_objfail"].n == 2
    assert "(+1 more)" in out["L5.p_objfail"].source
    assert [tr["robstate"] for tr in task_tries(b)] == ["OBJFAIL"]


def test_trace_of_another_program_is_an_error(tmp_path):
    recs = run_traced(compiled("peg_in_hole.tal"), tmp_path / "a.jsonl")
    shapes, params = defaults(compiled("demo.tal").plan)
    with pytest.raises(CalibrationError, match="the trace is of another program"):
        from_traces(params, shapes, [("a.jsonl", recs)])
    with pytest.raises(CalibrationError, match="no task records"):
        from_traces(params, shapes, [("x.jsonl", [{"t": 0, "event": "cycle"}])])


def test_a_try_the_operator_stopped_is_no_failure_of_the_cell():
    """A `tal run` ended by SIGTERM writes the task's result as MATFAIL 'terminated': it is not a
    MATFAIL of the cell and must not become a failure frequency."""
    shapes, params = defaults(compiled("peg_in_hole.tal").plan)
    src = shapes[0].source
    recs = [{"t": 0.0, "line": 5, "event": "task", "source": src}, {"t": 1.0, "line": 5, "event": "grant"},
            {"t": 4.0, "line": 5, "event": "grasp"}, {"t": 8.0, "line": 5, "event": "cycle"},
            {"t": 12.0, "line": 5, "event": "cycle"}, {"t": 13.0, "line": 5, "event": "result", "robstate": "ASMFREE"},
            {"t": 20.0, "line": 5, "event": "task", "source": src}, {"t": 21.0, "line": 5, "event": "grant"},
            {"t": 22.0, "line": 5, "event": "result", "robstate": "MATFAIL", "failure": "terminated"}]
    out, notes = from_traces(params, shapes, [("t.jsonl", recs)])
    assert out["L5.p_otherfail"].value == 0.0 and out["L5.p_otherfail"].n == 1
    assert any("stopped by the operator" in n for n in notes)
