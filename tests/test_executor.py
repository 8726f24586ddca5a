"""The executor on a fake cell: ROBSTATE, OBJFAIL, safety stops, TOUT, grants, preflight, the trace."""
import json
from pathlib import Path

import numpy as np
import pytest

from runtime.fake_backend import FakeBackend
from runtime import plan as P
from runtime.executor import ASMFREE, MATFAIL, OBJFAIL, Executor
from runtime.trace import Trace, read_trace
from tal.compiler import compile_file

ROOT = Path(__file__).resolve().parent.parent


def compiled(name):
    comp = compile_file(str(ROOT / "programs" / "examples" / name))
    assert comp.ok, comp.report()
    return comp


def test_removal_runs_and_is_carried_away(tmp_path):
    comp = compiled("rmv_loc_pin.tal")
    cell = FakeBackend(comp.cell)
    trace = tmp_path / "t.jsonl"
    with Trace(trace) as tr:
        res = Executor(comp.cell, cell, tr).run(comp.plan)
    assert res.ok and [s.robstate for s in res.steps] == [ASMFREE]
    assert cell.carried == ["LOCPIN1"]
    recs = read_trace(trace)
    assert recs[0]["event"] == "task" and recs[-1]["event"] == "result" and recs[-1]["robstate"] == ASMFREE
    assert any(r["event"] == "cycle" and r["phase"] == "pull" for r in recs)


def test_trace_is_flushed_as_written(tmp_path):
    path = tmp_path / "t.jsonl"
    tr = Trace(path)
    tr.write(t=0.0, event="x", wrench=np.array([1.0, 2, 3, 0, 0, 0]))
    # still open: another reader sees the record already
    assert json.loads(path.read_text())["wrench"] == [1.0, 2.0, 3.0, 0.0, 0.0, 0.0]
    tr.close()


def test_grasp_miss_is_objfail_and_stops_the_program():
    comp = compile_file(str(ROOT / "programs" / "demo.tal"))
    cell = FakeBackend(comp.cell, grasp_ok=False)
    res = Executor(comp.cell, cell).run(comp.plan)
    assert res.steps[0].robstate == OBJFAIL and res.steps[0].failure == "objfail"
    assert len(res.steps) == 1 and len(res.not_run) == len(comp.plan.steps) - 1
    assert not res.ok


def test_grant_corrects_the_moves_to_the_part():
    comp = compiled("flip_over.tal")
    shifted = FakeBackend(comp.cell, grant_offset=(1.5, -2.0, 0.0), unsupported={})
    ex = Executor(comp.cell, shifted)
    step = comp.plan.steps[0]
    for prim in step.primitives[:4]:          # request, approach, grasp pose, grasp
        ex.execute(prim, type("R", (), {})(), None)
    planned = [p.pose for p in step.primitives if isinstance(p, P.MoveFree)][:2]
    for want, got in zip(planned, shifted.moves):
        assert got[0] == pytest.approx(want[0] + 1.5) and got[1] == pytest.approx(want[1] - 2.0)
        assert got[2] == pytest.approx(want[2])


def test_collision_during_free_motion_is_a_safety_stop():
    comp = compiled("rmv_loc_pin.tal")
    cell = FakeBackend(comp.cell, floor_z=0.0, k_n_mm=1000.0)     # everything below z = 0 is solid
    r = Executor(comp.cell, cell).run(comp.plan).steps[0]
    assert r.robstate == MATFAIL and r.failure == "collision"
    assert cell.servos[-1] == cell.moves[-1]                    # held where it stopped


def test_guarded_contact_stops_at_its_force_and_never_beyond_the_sensor():
    comp = compiled("weld_sold.tal")
    # a floor 1 mm below where the sheet's guarded contact starts
    contact = [p for p in comp.plan.steps[0].primitives if isinstance(p, P.MoveGuarded)][0]
    start = [p for p in comp.plan.steps[0].primitives if isinstance(p, P.MoveFree) and p.why == "position"][0]
    # the block's top, under the sheet's spot only (the conveyor is elsewhere)
    cell = FakeBackend(comp.cell, floor_z=start.pose[2] - 1.0, k_n_mm=400.0,
                    floor_where=lambda w: abs(w[0] - start.pose[0]) < 5 and abs(w[1] - start.pose[1]) < 5)
    r = Executor(comp.cell, cell).run_step(comp.plan.steps[0])
    assert r.robstate == ASMFREE
    # the press stops within a step's worth of force beyond its target
    press = [p for p in comp.plan.steps[0].primitives if isinstance(p, P.Press)][0]
    assert press.force_n <= r.peak_force_n < press.force_n * 1.1
    assert min(s[2] for s in cell.servos) > start.pose[2] - contact.distance_mm - 1e-6


def test_a_hold_that_never_reaches_its_force_fails():
    comp = compiled("weld_sold.tal")
    start = [p for p in comp.plan.steps[0].primitives if isinstance(p, P.MoveFree) and p.why == "position"][0]
    soft = FakeBackend(comp.cell, floor_z=start.pose[2] - 1.0, k_n_mm=10.0,
                    floor_where=lambda w: abs(w[0] - start.pose[0]) < 5 and abs(w[1] - start.pose[1]) < 5)
    r = Executor(comp.cell, soft).run_step(comp.plan.steps[0])
    assert r.robstate == MATFAIL and r.failure == "no_force"


def test_stale_sensor_stops_motion():
    comp = compiled("weld_sold.tal")
    cell = FakeBackend(comp.cell, stale_after=3)
    r = Executor(comp.cell, cell).run(comp.plan).steps[0]
    assert r.robstate == MATFAIL and r.failure == "stale_sensor"


def test_guarded_press_times_out_as_matfail():
    comp = compiled("weld_sold.tal")
    # a soft floor: the 40 N press never gets there before TOUT
    cell = FakeBackend(comp.cell, floor_z=1e9, k_n_mm=0.0)
    plan = comp.plan
    prims = list(plan.steps[0].primitives)
    i = next(k for k, p in enumerate(prims) if isinstance(p, P.Press))
    prims[i] = P.Press(line=prims[i].line, direction=prims[i].direction, distance_mm=1e6, force_n=40.0,
                       speed_mm_s=5.0, timeout_s=2.0, why="hold")
    step = P.Step(plan.steps[0].line, plan.steps[0].source, tuple(prims))
    r = Executor(comp.cell, cell).run_step(step)
    assert r.robstate == MATFAIL and r.failure == "timeout" and "2 s" in r.detail
    contact = next(p for p in prims if isinstance(p, P.MoveGuarded))
    servo_time = len(cell.servos) * cell.cycle_s
    assert servo_time <= contact.distance_mm / contact.speed_mm_s + 2.0 + 3 * cell.cycle_s


def test_preflight_lists_what_the_backend_cannot_do():
    comp = compile_file(str(ROOT / "programs" / "examples" / "screw.tal"))
    cell = FakeBackend(comp.cell, unsupported={"SCREW": "SCREW is not executable on this backend yet: threads"})
    assert Executor(comp.cell, cell).preflight(comp.plan) == [(3, "SCREW is not executable on this backend yet: threads")]
    assert cell.moves == [] and cell.requests == []


def test_a_plan_the_backend_cannot_execute_is_refused_before_anything_moves():
    from runtime.executor import PlanRefused
    from runtime.scheduler.core import Scheduler
    from runtime.scheduler.inject import FaultyCell
    comp = compile_file(str(ROOT / "programs" / "examples" / "screw.tal"))
    cell = FakeBackend(comp.cell, unsupported={"SCREW": "SCREW is not executable on this backend yet: threads"})
    with pytest.raises(PlanRefused) as exc:
        Executor(comp.cell, cell).run(comp.plan)
    assert exc.value.blocked == [(3, "SCREW is not executable on this backend yet: threads")]
    assert "line 3: SCREW is not executable" in str(exc.value)
    wrapped = FaultyCell(cell, [])                       # a wrapper refuses what its inner cell refuses
    with pytest.raises(PlanRefused):
        Scheduler(Executor(comp.cell, wrapped)).run(comp.plan)
    step = next(s for s in comp.plan.steps if s.line == 3)
    r = Executor(comp.cell, cell).run_step(step)        # a step run alone fails before it moves
    assert (r.robstate, r.failure) == (MATFAIL, "unsupported") and "refusing to run it" in r.detail
    assert cell.moves == [] and cell.servos == [] and cell.requests == []


def test_sim_backend_refuses_what_it_cannot_simulate(tmp_path):
    from runtime.cellmodel import load_cell
    from runtime.sim.backend import SimBackend
    comp = compile_file(str(ROOT / "programs" / "examples" / "screw.tal"))
    # a simulated cell whose hole has no thread: no contact model pairs BOLT with it
    text = (ROOT / "programs" / "cells" / "thesis.toml").read_text()
    (tmp_path / "cell.toml").write_text(text.replace("thread_pitch = 1.5\njoint_stiffness", "joint_stiffness"))
    be = SimBackend(load_cell(str(tmp_path / "cell.toml")), seed=0)
    blocked = Executor(comp.cell, be).preflight(comp.plan)
    assert blocked and "not executable on this backend" in blocked[0][1] and "no screw contact model" in blocked[0][1]
    assert Executor(comp.cell, SimBackend(comp.cell, seed=0)).preflight(comp.plan) == []
    assert Executor(comp.cell, be).preflight(compile_file(str(ROOT / "programs" / "demo.tal")).plan) == []
