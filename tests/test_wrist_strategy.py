"""The wrist strategy (runtime/control/wrist.py): what it knows of its sensor, and its signals."""
import math
from pathlib import Path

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
    assert s.g.probe_push_n == 25.0 and s.g.probe_s == WristGains().probe_s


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
    import pytest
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
