"""The wrist strategy (runtime/control/wrist.py): what it knows of its sensor, and its signals."""
import importlib.util
import math
from pathlib import Path

import pytest

from runtime import cellmodel
from runtime.control import STRATEGIES, get_strategy
from runtime.control.strategy_params import configured
from runtime.control.wrist import WristGains
from runtime.host_filter import reading_sigma
from runtime.mating_frames import MatingFrames

CELLS = Path(__file__).resolve().parent.parent / "programs" / "cells"


def test_it_is_registered_and_a_cell_model_table_sets_its_gains():
    assert STRATEGIES["wrist"] is type(get_strategy("wrist"))
    s = configured("wrist", {"probe_push_n": 25.0})
    assert s.g.probe_push_n == 25.0 and s.g.couple_ref_nm == WristGains().couple_ref_nm


def test_the_ur5e_io_gives_its_readings_sigma():
    cell = cellmodel.load_cell(str(CELLS / "thesis_ur5e.toml"))
    sf, sm = reading_sigma(cell.sensor)           # 3.5 N, 0.2 N·m over √25 readings (50 ms at 500 Hz)
    assert math.isclose(sf, 0.7) and math.isclose(sm, 0.04)
    io = MatingFrames()
    io._init_frames(cell, "PEG3_SIDE1", "BLOCKS_SIDE4")
    assert io.reading_sigma == (sf, sm)


def test_the_fixture_sensor_has_no_precision_figure():
    cell = cellmodel.load_cell(str(CELLS / "thesis.toml"))
    io = MatingFrames()
    io._init_frames(cell, "PEG3_SIDE1", "BLOCKS_SIDE4")
    assert io.reading_sigma is None


# -- which cells run it ----------------------------------------------------------------------
ROOT = CELLS.parent.parent
PEG3 = "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0"


def test_the_ur5e_cell_runs_it_where_an_insertion_names_no_strategy():
    from runtime.control import resolve
    from runtime.executor import Executor
    from runtime.fake_backend import FakeBackend
    ur5e, sir1 = (cellmodel.load_cell(str(CELLS / f)) for f in ("thesis_ur5e.toml", "thesis.toml"))
    assert ur5e.defaults.strategy == "wrist" and sir1.defaults.strategy == ""
    assert resolve("auto", ur5e.defaults.strategy) == "wrist" and resolve("auto", "") == "admittance"
    assert resolve("thesis", "wrist") == "thesis"
    assert resolve("auto", "wrist", pins=2) == "admittance"      # it has no turn about the hole's axis
    assert Executor(ur5e, FakeBackend(ur5e)).default_strategy == "wrist"
    assert Executor(ur5e, FakeBackend(ur5e), strategy="thesis").default_strategy == "thesis"
    assert Executor(sir1, FakeBackend(sir1)).default_strategy == "admittance"


def test_wrist_on_the_five_joint_sir1_is_a_check_time_error_at_its_column():
    from tal.compiler import compile_text
    text = f'CELL "cells/thesis.toml"\n{PEG3} STRATEGY.EQ. WRIST\n'
    comp = compile_text(text, str(ROOT / "programs" / "x.tal"))
    errors = [d for d in comp.diagnostics if d.severity == "error"]
    assert not comp.ok and len(errors) == 1, comp.report()
    e = errors[0]
    assert (e.span.line, e.span.column) == (2, text.splitlines()[1].index("WRIST") + 1)
    assert "6 joints" in e.message and "SIR-1 has 5" in e.message and "x axis" in e.message
    assert "ADMITTANCE" in e.hint and "THESIS" in e.hint
    ok = compile_text(f'CELL "cells/thesis_ur5e.toml"\n{PEG3} STRATEGY.EQ. WRIST\n', str(ROOT / "programs" / "x.tal"))
    assert ok.ok, ok.report()


def test_a_sir1_cell_model_that_defaults_to_wrist_is_refused():
    import tomllib
    data = tomllib.loads((CELLS / "thesis.toml").read_text())
    data["defaults"]["strategy"] = "wrist"
    with pytest.raises(cellmodel.CellModelError, match=r"defaults.strategy.*6 joints.*SIR-1 has 5"):
        cellmodel.parse_cell(data, "x.toml")
    data["defaults"]["strategy"] = "wirst"
    with pytest.raises(cellmodel.CellModelError, match="'wirst' is not one of admittance, thesis, wrist"):
        cellmodel.parse_cell(data, "x.toml")


def test_the_command_line_cannot_ask_the_sir1_for_wrist(capsys):
    from tests.cli_util import run_cli
    for argv in (["run", str(ROOT / "programs" / "demo.tal"), "--strategy", "wrist"],
                 ["bench", str(ROOT / "programs" / "peg_in_hole.tal"), "--strategies", "wrist", "--trials", "1"]):
        code, out, err = run_cli(argv, capsys)
        assert code == 2 and "6 joints" in err and "admittance or thesis" in err and "Traceback" not in err, err


# -- its decisions (a scripted contact) and a draw on the simulated UR5e -----------------------
def _stall_at(stall_mm: float, couple_nm: float = 0.15):
    """A contact that holds the tip at stall_mm (100 N/mm beyond it) until the peg is turned by
    0.3° or more; pushed past 20 N it shows the two contacts' couple about y."""
    import numpy as np

    def script(io):
        turned = math.hypot(io.pose[3], io.pose[4])
        push = 0.0 if turned > 0.3 else 100.0 * max(0.0, io.depth_mm() - stall_mm)
        return np.array([0.0, 0.0, -push, 0.0, couple_nm if push > 20.0 else 0.0, 0.0])
    return script


def _run_scripted(stall_mm: float):
    from runtime.control.params import InsertParams
    from runtime.control.scripted import ScriptedIO
    io = ScriptedIO(_stall_at(stall_mm), start_depth_mm=-1.0, cycle_s=0.002, quantise=False)
    io.reading_sigma = (0.7, 0.04)                  # the UR5e's, as the host reads it
    p = InsertParams(obj="PEG3", peg_side="PEG3_SIDE1", depth_mm=6.0, speed_mm_s=5.0, force_limit_n=48.0,
                     torque_limit_nm=8.0, timeout_s=20.0, peg_d_mm=25.427, hole_d_mm=25.460, chamfer_mm=1.0)
    r = get_strategy("wrist").run(io, p)
    return r, io.total()


def test_a_stall_on_the_chamfer_is_not_taken_for_one_in_the_bore():
    # PEG3's chamfer zone: up to 1 mm + 0.5 mm (grasp) + 12.71 mm · sin 1.5° = 1.83 mm of depth
    r, moved = _run_scripted(1.2)
    assert r.ok, (r.failure, r.detail)
    assert r.corrections.lateral == WristGains().max_chamfer_stalls      # first: centring goes on
    assert r.corrections.angular == 1
    # then one turn back along the couple by half the tilt bound, not Whitney's l = (D − d)/θ
    # of a 0.2 mm "l" (which said the 2.5° cap, past any tilt the cell draws)
    assert moved[4] == pytest.approx(-WristGains().chamfer_turn_deg, abs=1e-6) and moved[3] == pytest.approx(0.0)


def test_a_stall_in_the_bore_turns_by_whitneys_tilt():
    r, moved = _run_scripted(4.0)
    assert r.ok, (r.failure, r.detail)
    assert r.corrections.lateral == 0 and r.corrections.angular == 1
    # two-point contact 3 mm past the chamfer's foot: θ = (D − d)/l = 0.033/3 rad
    assert moved[4] == pytest.approx(-math.degrees(0.033 / 3.0), rel=0.05)


@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="needs MuJoCo")
def test_a_draw_tilted_about_both_axes_inserts_on_the_simulated_ur5e():
    """The UR5e's real conditions (its sensor's noise, the 500 Hz loop), PEG3 0.3 mm off and
    tilted 0.7° about x and −0.6° about y, 10 mm of the bench's insertion."""
    import dataclasses
    from runtime import bench
    from runtime.plan import Insert
    from tal.compiler import compile_file
    comp = compile_file(str(ROOT / "programs" / "peg_in_hole.tal"), str(CELLS / "thesis_ur5e.toml"))
    ins = dataclasses.replace(next(p for p in comp.plan.primitives if isinstance(p, Insert)), depth_mm=10.0)
    f = bench.SimTrialFactory(cell_path=str(CELLS / "thesis_ur5e.toml"), peg=ins.peg_side,
                              hole_side=ins.hole_side, reduced=True)
    io = f(bench.TrialSpec(0, 7, (0.3, -0.1), (0.7, -0.6)))
    assert io.realised["tilt_x_deg"] == pytest.approx(0.7, abs=0.05) and io.realised["tilt_y_deg"] == pytest.approx(-0.6, abs=0.05)
    r = get_strategy("wrist").run(io, ins)
    assert r.ok, (r.failure, r.detail)
    assert r.peak_force_n < ins.force_limit_n and r.depth_mm >= 10.0 - 1e-6
