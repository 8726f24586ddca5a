"""The executor's and the backends' safety limits: both of the cell's limits in every cycle,
and no run at all with a limit that is not a finite positive number (NaN switches a comparison off)."""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from runtime.fake_backend import FakeBackend
from runtime import plan as P
from runtime.cell import CellError, Limits, SafetyStop
from runtime.executor import ASMFREE, MATFAIL, Executor
from tal.compiler import compile_file

ROOT = Path(__file__).resolve().parent.parent
BAD = [math.nan, math.inf, -math.inf, 0.0, -1.0]


def with_defaults(model, **kw):
    return dataclasses.replace(model, defaults=dataclasses.replace(model.defaults, **kw))


def compiled(name):
    comp = compile_file(str(ROOT / "programs" / "examples" / name))
    assert comp.ok, comp.report()
    return comp


@pytest.mark.parametrize("bad", BAD)
@pytest.mark.parametrize("key", ["force_limit_n", "torque_limit_nm"])
def test_executor_refuses_a_limit_that_is_not_a_finite_positive_number(thesis_cell, key, bad):
    model = with_defaults(thesis_cell, **{key: bad})
    with pytest.raises(CellError, match="refusing to run"):
        Executor(model, FakeBackend(thesis_cell))


@pytest.mark.parametrize("bad", [math.nan, math.inf])
@pytest.mark.parametrize("attr", ["force_range_n", "torque_range_nm"])
def test_executor_refuses_a_sensor_range_that_is_not_finite(thesis_cell, attr, bad):
    cell = FakeBackend(thesis_cell)
    setattr(cell, attr, bad)
    with pytest.raises(CellError, match="refusing to run"):
        Executor(thesis_cell, cell)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
@pytest.mark.parametrize("key", ["force_limit_n", "torque_limit_nm"])
def test_backends_refuse_a_non_finite_limit_before_opening_anything(thesis_cell, key, bad):
    from runtime.devices.backend import SerialBackend
    from runtime.sim.backend import SimBackend
    model = with_defaults(thesis_cell, **{key: bad})
    with pytest.raises(CellError, match="refusing to run"):
        SerialBackend(model, "/nonexistent/sir1", "/nonexistent/fs6")     # no line is opened
    with pytest.raises(CellError, match="refusing to run"):
        SimBackend(model)


@pytest.mark.parametrize("reading", [[math.nan, 0, 0, 0, 0, 0], [0, 0, 0, 0, math.nan, 0],
                                     [0, 0, math.inf, 0, 0, 0]])
def test_a_reading_that_is_not_a_number_stops_motion(reading):
    with pytest.raises(SafetyStop):
        Limits(100.0, 2.0).check(np.array(reading, float), "here")
    with pytest.raises(SafetyStop):
        Limits(100.0, 2.0).check(np.zeros(6), "here", force_n=math.nan)   # a NaN bound stops too


def test_a_primitive_with_a_non_finite_number_is_refused_before_anything_moves(thesis_cell):
    comp = compiled("weld_sold.tal")
    step = comp.plan.steps[0]
    prims = list(step.primitives)
    i = next(k for k, p in enumerate(prims) if isinstance(p, P.Press))
    prims[i] = dataclasses.replace(prims[i], force_n=math.nan)
    bad = P.Step(step.line, step.source, tuple(prims))
    cell = FakeBackend(comp.cell)
    ex = Executor(comp.cell, cell)
    (why,) = ex.preflight(P.Plan("thesis", "", (bad,)))
    assert "force_n" in why[1] and "not a finite number" in why[1]
    r = ex.run_step(bad)
    assert r.robstate == MATFAIL and r.failure == "invalid"
    assert cell.servos == cell.moves == cell.requests == []      # nothing of the task ran


def _weld_on_floor(comp, lever_mm):
    start = next(p for p in comp.plan.steps[0].primitives if isinstance(p, P.MoveFree) and p.why == "position")
    return FakeBackend(comp.cell, floor_z=start.pose[2] - 1.0, k_n_mm=400.0, lever_mm=lever_mm,
                    floor_where=lambda w: abs(w[0] - start.pose[0]) < 5 and abs(w[1] - start.pose[1]) < 5)


def test_guarded_motion_stops_at_the_cells_torque_limit_not_the_sensors_range():
    comp = compiled("weld_sold.tal")          # its first task presses the sheet with 40 N and more
    model = with_defaults(comp.cell, torque_limit_nm=1.0)
    ok = Executor(model, _weld_on_floor(comp, lever_mm=10.0)).run_step(comp.plan.steps[0])
    assert ok.robstate == ASMFREE and 0.3 < ok.peak_torque_nm < 1.0     # ~60 N x 10 mm
    # the same press 61 mm off the axis: ~3.7 N·m, beyond 1 N·m but below the sensor's 4 N·m
    r = Executor(model, _weld_on_floor(comp, lever_mm=61.0)).run_step(comp.plan.steps[0])
    assert r.robstate == MATFAIL and r.failure == "torque_limit" and "limit 1 N·m" in r.detail
    assert r.peak_torque_nm < 1.2                                          # stopped in that cycle


def test_guarded_motion_stops_at_the_cells_force_limit_not_the_sensors_range():
    comp = compiled("weld_sold.tal")
    model = with_defaults(comp.cell, force_limit_n=2.0)        # below the 3 N the hold asks for
    r = Executor(model, _weld_on_floor(comp, lever_mm=0.0)).run_step(comp.plan.steps[0])
    assert r.robstate == MATFAIL and r.failure == "force_limit" and "limit 2 N" in r.detail


def test_sim_a_contact_off_the_sensors_axis_stops_at_the_cells_torque_limit(thesis_cell):
    """The peg's contact and insertion at BLOCKS_SIDE4, off the FS6-120A's axis, make about
    0.2 N·m at the sensor: a cell whose torque_limit is 0.1 N·m stops there. Before, guarded
    motion compared |M| with the sensor's 4 N·m and the task ended ASMFREE."""
    from runtime.sim.backend import SimBackend
    comp = compiled("simp_peg_in_hole.tal")           # planned with the cell's own limits
    model = with_defaults(thesis_cell, torque_limit_nm=0.1)
    r = Executor(model, SimBackend(model, seed=0)).run_step(comp.plan.steps[0])
    assert r.robstate == MATFAIL and r.failure == "torque_limit", r.to_dict()
    assert "limit 0.1 N·m" in r.detail
