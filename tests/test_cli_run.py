"""`tal run` on the simulator: results, exit codes, determinism, the trace, what cannot run."""
import json
from pathlib import Path

import pytest

from runtime.trace import read_trace
from cli_util import run_cli, strip_wall as _strip_wall
from tal.cli import main

ROOT = Path(__file__).resolve().parent.parent
EX = ROOT / "programs" / "examples"


run = run_cli


@pytest.fixture(scope="module")
def removal_runs(tmp_path_factory):
    """The fastest physical instruction, run twice with the same seed."""
    import io
    import contextlib
    tmp = tmp_path_factory.mktemp("run")
    outs = []
    for k in range(2):
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            code = main(["run", str(EX / "rmv_loc_pin.tal"), "--json", "--seed", "7", "--trace", str(tmp / f"t{k}.jsonl")])
        outs.append((code, json.loads(buf.getvalue()), tmp / f"t{k}.jsonl"))
    return outs


def test_run_succeeds_and_reports_each_task(removal_runs):
    code, data, trace = removal_runs[0]
    assert code == 0 and data["ok"] and data["backend"] == "sim" and data["idealised"] == []   # the real sensor
    (task,) = data["tasks"]
    assert task["robstate"] == "ASMFREE" and task["line"] == 3 and task["time_s"] > 0
    assert set(task) >= {"robstate", "time_s", "depth_mm", "peak_force_n", "peak_torque_nm", "corrections", "wall_s"}


def test_same_seed_same_results(removal_runs):
    (_, a, _), (_, b, _) = removal_runs
    a.pop("trace"), b.pop("trace")
    assert _strip_wall(a) == _strip_wall(b)


def test_trace_has_every_cycle_with_time_steps_pose_wrench_phase_and_line(removal_runs):
    recs = read_trace(removal_runs[0][2])
    cycles = [r for r in recs if r["event"] == "cycle"]
    assert cycles, "no control cycles traced"
    for r in cycles[:50]:
        assert {"t", "line", "prim", "phase", "wrench", "joints_deg", "steps", "flange"} <= set(r)
        assert len(r["wrench"]) == 6 and len(r["steps"]) == 5 and r["line"] == 3
    ts = [r["t"] for r in recs]
    assert ts == sorted(ts)


def test_text_output_and_summary(capsys):
    code, out, err = run(["run", str(EX / "rmv_loc_pin.tal")], capsys)
    assert code == 0
    assert "ASMFREE" in out.splitlines()[0] and "RMV_LOC_PIN LOCPIN1" in out.splitlines()[0]
    assert "1/1 tasks ASMFREE" in out


def test_what_the_simulator_cannot_do_is_refused_before_anything_moves(tmp_path, capsys):
    trace = tmp_path / "t.jsonl"
    # every verb runs in the thesis cell now: a FLIP_OVER in a cell without its flip station cannot
    cell = tmp_path / "no_flipper.toml"
    cell.write_text((ROOT / "programs" / "cells" / "thesis.toml").read_text(encoding="utf-8")
                    .replace('station = "flip"', ""), encoding="utf-8")
    code, out, err = run(["run", str(EX / "flip_over.tal"), "--cell", str(cell), "--trace", str(trace)], capsys)
    assert code == 1
    assert "no flip station" in err and "nothing was run" in err
    assert not any(r["event"] == "cycle" for r in read_trace(trace))


def test_compile_errors_exit_2(tmp_path, capsys):
    p = tmp_path / "bad.tal"
    p.write_text(f'CELL "{ROOT / "programs" / "cells" / "thesis.toml"}"\nSIMP_PEG_IN_HOLE PEG9 PEG3_SIDE1 FIT BLOCKS_SIDE4\n')
    code, out, err = run(["run", str(p)], capsys)
    assert code == 2 and "unknown object PEG9" in err


@pytest.mark.parametrize("argv", [["run", str(EX / "rmv_loc_pin.tal"), "--backend", "serial"],
                                  ["run", str(EX / "rmv_loc_pin.tal"), "--arm", "loop://"],
                                  ["run", str(EX / "rmv_loc_pin.tal"), "--strategy", "magic"]])
def test_usage_errors_exit_2(argv, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2 and "Traceback" not in err


def test_trace_of_an_insertion_carries_its_thresholds(tmp_path, capsys):
    trace = tmp_path / "t.jsonl"
    code, out, err = run(["run", str(EX / "simp_peg_in_hole.tal"), "--trace", str(trace)], capsys)
    assert code == 0, err
    recs = read_trace(trace)
    (ins,) = [r for r in recs if r["event"] == "insert"]
    assert ins["thresholds"]["fz_th1_n"] == 8.0 and ins["thresholds"]["fx_th_n"] == pytest.approx(2.071)
    assert [r["prim"] for r in recs if r["event"] in ("task", "result")] == ["", ""]
    assert any(r["event"] == "cycle" and r["depth_mm"] is not None for r in recs)


def test_the_fake_backend_runs_from_the_command_line_and_refuses_what_it_has_no_model_for(capsys):
    code, out, err = run(["run", str(EX / "rmv_loc_pin.tal"), "--backend", "fake", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["ok"] and d["backend"] == "fake"
    code, out, err = run(["run", str(EX / "screw.tal"), "--backend", "fake"], capsys)
    assert code == 1 and "SCREW is not executable on the fake backend" in err and "nothing was run" in err
    code, out, err = run(["run", str(EX / "rmv_loc_pin.tal"), "--backend", "fake", "--arm", "loop://"], capsys)
    assert code == 2 and "--arm, --sensor and --presenter are for --backend serial" in err
