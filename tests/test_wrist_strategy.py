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
