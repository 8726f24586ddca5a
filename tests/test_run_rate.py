"""`tal run` / `tal repl` on the simulator run the control loop at the rate the cell's lines allow
(the rate `tal bench` runs its trials at: runtime.control.loop_rate.control_rate), not at the
sensor's data rate; --rate overrides it, is IDEALISED above the lines' bound, and is reported in
the header line, the --json and the trace's header record."""
import json
import math

import pytest

from runtime.bench import SimTrialFactory
from runtime.control.loop_rate import cell_loop_rate, check_rate, control_rate
from runtime.sim.backend import SimBackend
from runtime.sim.cell import SimCell
from tests.cli_util import run_cli
from tests.test_repl_stdin import PIN, ROOT, tal

UR5E = ROOT / "programs" / "cells" / "thesis_ur5e.toml"
RMV = str(ROOT / "programs" / "examples" / "rmv_loc_pin.tal")


def _backend(cell, **kw):
    """A SimBackend on a small scene (one part, no hole cut): the loop does not depend on it."""
    return SimBackend(cell, sim=SimCell.from_cell(cell, seed=0, objects=["PEG3"], holes=[]), **kw)


def test_the_sim_backend_runs_the_thesis_cell_at_its_lines_paced_rate_as_the_bench(thesis_cell):
    be = _backend(thesis_cell)
    paced = cell_loop_rate(thesis_cell)["paced_hz"]
    assert paced == pytest.approx(18.55, abs=0.05)          # both lines at 9600 baud
    assert be.cycle_s == pytest.approx(1.0 / paced)
    assert 1.0 / be.cycle_s < thesis_cell.sensor.rate_hz / 10   # not the FS6-120A's 240 Hz
    assert SimTrialFactory().conditions()["rate_hz"] == pytest.approx(1.0 / be.cycle_s)
    assert be.loop["rate_source"].startswith("cell lines 9600/9600 baud") and be.idealised == []
    # the mating cycles run at it too
    assert be.mating_io("PEG3_SIDE1", "BLOCKS_SIDE4").cycle_s == pytest.approx(be.cycle_s)


def test_the_ur5e_cell_has_its_own_rate_the_same_in_bench_and_run():
    from runtime.cellmodel import load_cell
    cell = load_cell(UR5E)
    loop = control_rate(cell)
    assert loop["rate_hz"] == cell.sensor.rate_hz and loop["arm_baud"] is None
    assert SimTrialFactory(cell_path=str(UR5E)).conditions()["rate_hz"] == loop["rate_hz"]


def test_a_rate_asked_is_used_and_idealised_only_above_the_lines_bound(thesis_cell):
    slow = _backend(thesis_cell, rate_hz=20.0)              # below the lines' 21.3 Hz bound
    assert slow.cycle_s == pytest.approx(0.05) and slow.loop["rate_source"] == "--rate" and slow.idealised == []
    fast = _backend(thesis_cell, rate_hz=240.0)
    assert fast.cycle_s == pytest.approx(1 / 240)
    assert fast.idealised == ["loop 240 Hz above what the cell's lines allow (21.3 Hz)"]
    for bad in (0.0, -5.0, 1.0, 241.0, math.inf, math.nan):       # what --rate may not be (0: not given)
        with pytest.raises(ValueError, match="give a loop rate from 1.8 to 240 Hz"):
            check_rate(thesis_cell, bad)
    for bad in (-5.0, 241.0, math.nan):
        with pytest.raises(ValueError, match="give a loop rate from 1.8 to 240 Hz"):
            control_rate(thesis_cell, bad)


def test_run_reports_the_default_loop_in_its_header_json_and_trace(tmp_path, capsys):
    trace = tmp_path / "t.jsonl"
    code, out, err = run_cli(["run", RMV, "--json", "--trace", str(trace)], capsys)
    assert code == 0, err
    loop = json.loads(out)["control_loop"]
    assert loop["rate_hz"] == pytest.approx(18.55, abs=0.05) and loop["rate_source"].startswith("cell lines 9600/9600")
    head = json.loads(trace.read_text().splitlines()[0])
    assert head["event"] == "header" and head["backend"] == "sim" and head["rate_hz"] == pytest.approx(loop["rate_hz"])
    assert head["cycle_s"] == pytest.approx(1 / loop["rate_hz"], rel=1e-4) and head["idealised"] == []  # 6 digits
    # the cycle records are that far apart in cell time
    ts = [json.loads(r)["t"] for r in trace.read_text().splitlines() if '"event":"cycle"' in r]
    steps = [b - a for a, b in zip(ts, ts[1:]) if b > a]
    assert steps and sorted(steps)[len(steps) // 2] == pytest.approx(head["cycle_s"], rel=0.03)


def test_run_with_a_rate_above_the_lines_says_idealised_and_records_it(tmp_path, capsys):
    trace = tmp_path / "t.jsonl"
    code, out, err = run_cli(["run", RMV, "--rate", "100", "--trace", str(trace)], capsys)
    assert code == 0, err
    assert "IDEALISED: loop 100 Hz above what the cell's lines allow (21.3 Hz)" in err
    assert "tal run: control loop 100.0 Hz, from --rate" in err
    assert out.splitlines()[-1].endswith("; loop 100.0 Hz (--rate, IDEALISED); trace " + str(trace))
    head = json.loads(trace.read_text().splitlines()[0])
    assert (head["rate_hz"], head["rate_source"]) == (100.0, "--rate")
    assert head["idealised"] == ["loop 100 Hz above what the cell's lines allow (21.3 Hz)"]


@pytest.mark.parametrize("rate, words", [
    ("0", "give a loop rate from 1.8 to 240 Hz"), ("-3", "give a loop rate from 1.8 to 240 Hz"),
    ("1000", "give a loop rate from 1.8 to 240 Hz"), ("nan", "not a finite number"),
    ("inf", "not a finite number"), ("fast", "not a number"),
])
def test_a_bad_rate_is_a_usage_error_before_anything_runs(rate, words, tmp_path, capsys):
    trace = tmp_path / "t.jsonl"
    code, out, err = run_cli(["run", RMV, "--rate", rate, "--trace", str(trace)], capsys)
    assert code == 2 and words in err and "Traceback" not in err, err
    assert "ASMFREE" not in out and (not trace.exists() or trace.read_text() == "")


@pytest.mark.parametrize("backend", ["fake", "serial"])
def test_rate_is_for_the_simulator(backend, capsys):
    code, _, err = run_cli(["run", RMV, "--backend", backend, "--rate", "40"], capsys)
    assert code == 2 and "--rate is for --backend sim" in err, err


def test_the_repl_runs_at_the_rate_and_says_so(tmp_path):
    trace = tmp_path / "t.jsonl"
    p = tal(["repl", "--rate", "30", "--trace", str(trace)], PIN + "\n")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "control loop 30.0 Hz, from --rate" in p.stderr and "IDEALISED: loop 30 Hz" in p.stderr
    head = json.loads(trace.read_text().splitlines()[0])
    assert head["event"] == "header" and head["rate_hz"] == 30.0
    assert tal(["repl", "--rate", "0"], "").returncode == 2
