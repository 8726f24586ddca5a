"""Executor.recover(): after a failed task the cell is safe and agrees with the record
(force relieved, the part back where it was presented or in its place, the arm backed off),
and the next instruction runs. On the fake cell, then on the simulator in a REPL session."""
import io
from pathlib import Path

import pytest

from runtime.fake_backend import FakeBackend
from runtime import plan as P
from runtime.executor import ASMFREE, MATFAIL, OBJFAIL, Executor
from runtime.trace import Trace, read_trace
from tal.compiler import compile_file
from tal.repl import Repl
from tal.session import Session

ROOT = Path(__file__).resolve().parent.parent
PEG3 = "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0"



def _hand(move: P.MoveFree):
    """A planned pose as the fake cell reports it (the plan pose of the 4×4 the executor sends)."""
    return P.pose_of(P.pose_matrix(move.pose))

def crimp():
    comp = compile_file(str(ROOT / "programs" / "examples" / "weld_sold.tal"))   # its line 2: CRIP_SHT
    assert comp.ok, comp.report()
    return comp, comp.plan.steps[0]


def soft_floor(comp, step, **kw):
    """A block top that gives way: the crimp's force is never reached (no_force), mid-press."""
    start = next(p for p in step.primitives if isinstance(p, P.MoveFree) and p.why == "position")
    return FakeBackend(comp.cell, floor_z=start.pose[2] - 1.0, k_n_mm=10.0,
                    floor_where=lambda w: abs(w[0] - start.pose[0]) < 5 and abs(w[1] - start.pose[1]) < 5, **kw)


def test_a_failed_press_is_relieved_and_its_part_put_back_where_it_was_grasped(tmp_path):
    comp, step = crimp()
    cell = soft_floor(comp, step)
    with Trace(tmp_path / "t.jsonl") as tr:
        ex = Executor(comp.cell, cell, tr)
        r = ex.run_step(step)
        assert r.robstate == MATFAIL and r.failure == "no_force" and cell.held == "SHEET1"
        assert abs(cell.wrench()[2]) > 5.0                               # still pressing
        rep = ex.recover(r)
    assert rep.ok and rep.returned == ["SHEET1"] and not rep.left and cell.held is None
    assert rep.force_n == 0.0                                            # relieved
    moves = [p for p in step.primitives if isinstance(p, P.MoveFree)]
    grasp_pose = next(_hand(m) for m in moves if m.why == "grasp")
    approach = next(_hand(m) for m in moves if m.why == "approach")
    assert cell.released_at == [("SHEET1", pytest.approx(grasp_pose))]  # let go where it was picked up
    assert cell.pose() == pytest.approx(approach)                      # and backed off above it
    recs = read_trace(tmp_path / "t.jsonl")
    assert recs[-1]["event"] == "recovered" and recs[-1]["returned"] == ["SHEET1"]
    assert any(x["event"] == "cycle" and x["phase"] == "recover" for x in recs)
    assert ex.recover(r).actions == []                                   # used once


def test_after_objfail_the_gripper_opens_and_the_arm_backs_off():
    comp, step = crimp()
    cell = FakeBackend(comp.cell, grasp_ok=False)
    ex = Executor(comp.cell, cell)
    r = ex.run_step(step)
    assert r.robstate == OBJFAIL
    rep = ex.recover(r)
    approach = next(_hand(p) for p in step.primitives if isinstance(p, P.MoveFree) and p.why == "approach")
    assert rep.ok and "gripper opened" in rep.actions and cell.released_at
    assert cell.pose() == pytest.approx(approach)


def test_nothing_moves_after_an_interrupt_or_a_success():
    comp, step = crimp()
    cell = soft_floor(comp, step)
    ex = Executor(comp.cell, cell)
    r = ex.run_step(step)
    r.failure = "interrupted"
    n = len(cell.moves) + len(cell.servos)
    assert ex.recover(r).actions == ["no recovery after interrupted"]
    assert len(cell.moves) + len(cell.servos) == n and cell.held == "SHEET1"


def test_the_session_recovers_and_says_so(thesis_cell):
    comp, step = crimp()
    cells = []
    s = Session(comp.cell, lambda m: cells.append(soft_floor(comp, step)) or cells[-1])
    text = step.source
    o = s.submit(text)
    assert o.result.robstate == MATFAIL and o.recovery is not None and o.recovery.returned == ["SHEET1"]
    out = io.StringIO()
    Repl(s, out).show(o)
    assert "recovered: " in out.getvalue() and "SHEET1 put back where it was presented" in out.getvalue()
    assert "the cell is safe again" in out.getvalue()
    assert cells[0].held is None


def test_sim_a_failed_insertion_is_pulled_out_and_the_next_instruction_runs(still_cell):
    """Before: the peg stayed in the hole in the gripper, and the next instruction ended in
    'internal: SimError: the gripper already holds a part'. On the cell whose parts lie still at the
    end of the belt: the peg put back stays there (a moving belt carries it off: tests/test_conveyor.py)."""
    from runtime.sim.backend import SimBackend
    thesis_cell = still_cell
    s = Session(thesis_cell, lambda m: SimBackend(m, seed=0))
    try:
        # TOUT runs out with the peg well in (20 mm at SPEED 5 take 4.2 s; at the paced 18.6 Hz loop
        # it was 3.9 mm in after 2 s, 15 mm at 240 Hz)
        o = s.submit(PEG3 + " TIMEOUT.EQ. 3.5 s")
        assert o.result.robstate == MATFAIL and o.result.failure == "timeout" and o.result.depth_mm > 5
        rep = o.recovery
        assert rep.ok and rep.returned == ["PEG3"] and not rep.left, rep.summary()
        assert rep.force_n < 1.0
        w = s.where()
        assert w["held"] is None and w["wrench"] is not None and max(map(abs, w["wrench"][:3])) < 1.0
        assert {r["name"]: r["state"] for r in s.objects()}["PEG3"] == "presented"
        import numpy as np
        on_belt = s.backend.sim.object_pose("PEG3")[:3, 3] - thesis_cell.object_in_base("PEG3")[:3, 3]
        assert np.linalg.norm(on_belt) < 10.0               # back on the conveyor, where it was presented
        again = s.submit(PEG3)
        assert again.ok, again.result.to_dict()
        assert again.result.depth_mm == pytest.approx(20.0, abs=0.2)
    finally:
        s.close()


@pytest.mark.slow
def test_sim_the_issue_crimp_at_40_n_now_presses_then_a_good_one(thesis_cell):
    """The issue's case: CRIP_SHT at 40 N ended MATFAIL no_force when every press had a fixed 1 mm of
    travel; the travel now comes from the pressed parts' stiffness (issue 12), so it presses and holds its
    dwell, and afterwards the arm neither presses nor holds (SHEET1 is then crimped: no second one). (A failed press's recovery:
    test_a_failed_press_is_relieved_and_its_part_put_back_where_it_was_grasped.)"""
    from runtime.sim.backend import SimBackend
    s = Session(thesis_cell, lambda m: SimBackend(m, seed=0))
    try:
        assert s.submit("PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST FIXTURE_SIDE1 FREE_MOVE").ok
        o = s.submit("CRIP_SHT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 GUARDED FORCETHR.EQ. 40 N DWELL.EQ. 0.5 s")
        assert o.ok, o.result.detail
        assert o.result.peak_force_n >= 40.0 * 0.95
        assert s.where()["held"] is None and abs(s.where()["wrench"][2]) < 1.0
    finally:
        s.close()


def test_a_pull_out_stopped_by_a_limit_lets_the_part_go_where_it_stuck_and_backs_off(monkeypatch):
    # was: UnboundLocalError (the back-off's goal was set after the pull-out), a traceback from
    # tal run (mult_peg_in_hole.tal on the UR5e: a wedged FORK's pull-out reached 48.2 N)
    from runtime.cell import SafetyStop
    from runtime.scheduler.inject import Fault, FaultyCell
    comp = compile_file(str(ROOT / "programs" / "examples" / "simp_peg_in_hole.tal"))
    step = comp.plan.steps[0]
    cell = FaultyCell(FakeBackend(comp.cell), [Fault(step.line, "matfail", (1,), 300)])   # in the INSERT
    cell.arm(1, step.line, 1)
    ex = Executor(comp.cell, cell)
    r = ex.run_step(step)
    assert r.robstate == MATFAIL and cell.held == "PEG3", r.detail
    stuck_at = cell.pose()

    def stuck(prim):
        raise SafetyStop("force_limit", "|F| = 48.2 N in the mating (limit 48 N)")
    monkeypatch.setattr(ex, "_pull_out", stuck)
    rep = ex.recover(r)
    assert "let go where it stuck" in rep.left["PEG3"] and "48.2 N" in rep.left["PEG3"], rep.left
    assert cell.held is None and cell.pose()[2] > stuck_at[2] + 1.0          # backed off without it
