"""`tal run` / `tal repl` on the simulator read the cell model's real sensor by default: its
noise and drift (the FS6-120A's counts, the UR5e sensor's precision as 1σ), seeded by --seed.
The noise-free sensor is the opt-in `--ideal-sensor`, said in the output as IDEALISED."""
import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from cli_util import run_cli
from runtime.cellmodel import load_cell
from runtime.sim.backend import SimBackend
from tal.cmd_run import add_backend_arguments, make_backend

ROOT = Path(__file__).resolve().parent.parent
UR5E = ROOT / "programs" / "cells" / "thesis_ur5e.toml"


def _readings(backend, n=40):
    backend.reset_bias()
    out = []
    for _ in range(n):
        backend.dwell(backend.cycle_s)
        out.append(backend.wrench())
    return np.array(out)


def _args(*argv):
    parser = argparse.ArgumentParser()
    add_backend_arguments(parser)
    return parser.parse_args(list(argv))


def test_the_default_sensor_has_the_cell_models_noise_and_drift(thesis_cell):
    be = make_backend(_args("--seed", "2"), thesis_cell)
    assert be.idealised == []
    assert be.sim.sensor.noise_counts == thesis_cell.sensor.noise_counts == 0.5
    assert be.sim.sensor.drift_counts == thesis_cell.sensor.drift_counts == 1.0
    w = _readings(be)
    # a resting arm read through 0.5-count noise and up to ±1 count of drift: not all zero, within a few counts
    assert np.ptp(w[5:], axis=0).max() > 0 and np.all(np.abs(w[5:, :3]) <= 0.1 * 5.01)


def test_the_ur5e_sensor_is_noisy_by_its_datasheet_precision_and_the_host_averages_it():
    cell = load_cell(UR5E)
    be = SimBackend(cell, seed=1)
    assert be.sim.sensor.noise_counts == 1.0 and be.sim.sensor.drift_counts == 0.0
    assert be.sim.sensor.average == 25                # 50 ms of its 500 Hz readings
    w = _readings(be, 400)[50:]
    # 3.5 N per reading as 1σ, the mean of 25: 0.7 N (the moving mean's samples are correlated: a loose band)
    assert 0.4 < w[:, 2].std() < 1.0
    assert SimBackend(cell, seed=1, ideal_sensor=True).sim.sensor.noise_counts == 0.0


def test_the_noise_is_the_seeds(thesis_cell):
    a, b, c = (_readings(SimBackend(thesis_cell, seed=s)) for s in (5, 5, 6))
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_the_ideal_sensor_is_opt_in_and_named(thesis_cell):
    be = make_backend(_args("--ideal-sensor"), thesis_cell)
    assert be.idealised == ["noise-free sensor (no noise, no drift)"]
    assert be.sim.sensor.noise_counts == 0.0 and be.sim.sensor.drift_counts == 0.0
    w = _readings(be)
    assert np.ptp(w[5:], axis=0).max() == 0.0       # a resting arm's reading does not flicker


def test_the_ideal_sensor_is_refused_for_a_real_cell(capsys):
    code, out, err = run_cli(["run", str(ROOT / "programs" / "peg_in_hole.tal"), "--backend", "serial",
                              "--arm", "loop://", "--sensor", "loop://", "--ideal-sensor"], capsys)
    assert code == 2 and "--ideal-sensor is for --backend sim" in err


def test_tal_run_says_idealised_in_its_output_and_trace(tmp_path, capsys):
    trace = tmp_path / "t.jsonl"
    code, out, err = run_cli(["run", str(ROOT / "programs" / "examples" / "rmv_loc_pin.tal"), "--ideal-sensor",
                              "--json", "--trace", str(trace)], capsys)
    assert code == 0, err
    assert "tal run: IDEALISED: noise-free sensor" in err
    assert json.loads(out)["idealised"] == ["noise-free sensor (no noise, no drift)"]
    head, first = (json.loads(r) for r in trace.read_text().splitlines()[:2])
    assert head["event"] == "header" and head["idealised"] == ["noise-free sensor (no noise, no drift)"]
    assert first["event"] == "idealised"
