"""The task scheduler (runtime/scheduler) on the fake cell: OBJFAIL and MATFAIL rescheduled and the
product completed, MAXTRY honoured and bounded, `skip` skipping exactly the dependent tasks, the
dependencies the checker derives, the plan carrying them, and the changeover of --repeat."""
from pathlib import Path

import pytest

from runtime.fake_backend import FakeBackend
from runtime import plan as P
from runtime.cell import CellError
from runtime.executor import Executor
from runtime.scheduler import Scheduler, Status
from runtime.scheduler.changeover import ChangeoverCell
from runtime.scheduler.inject import FaultyCell, parse_fault
from runtime.trace import Trace, read_trace
from tal.compiler import compile_text

ROOT = Path(__file__).resolve().parent.parent
CELL = f'CELL "{ROOT / "programs" / "cells" / "thesis.toml"}"'
SUPPORT = "PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST FIXTURE_SIDE1 FREE_MOVE"
PIN = "RMV_LOC_PIN LOCPIN1 LOCPIN1_SIDE1 FIT BLOCKS_SIDE9 GUARDED"
UNSUPPORT = "RMV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST FIXTURE_SIDE1 FREE_MOVE"


def compiled(*lines):
    comp = compile_text("\n".join((CELL, *lines)) + "\n", "p.tal")
    assert comp.ok, comp.report()
    return comp


def schedule(comp, faults=(), policy=None, trace=None, cell=None):
    cell = FaultyCell(cell or FakeBackend(comp.cell), [parse_fault(f) for f in faults], trace)
    ex = Executor(comp.cell, cell, trace)
    return Scheduler(ex, policy=policy, before_try=cell.arm).run(comp.plan), cell


def statuses(res):
    return {o.line: (o.status, len(o.tries)) for o in res.outcomes}


# ------------------------------------------------------------------ rescheduling

def test_objfail_and_matfail_are_rescheduled_and_the_product_completed(tmp_path):
    comp = compiled(PIN, SUPPORT, UNSUPPORT)             # lines 2, 3, 4
    with Trace(tmp_path / "t.jsonl") as tr:
        res, cell = schedule(comp, ["2:matfail@50", "3:objfail"], trace=tr)
    assert res.ok and statuses(res) == {2: (Status.DONE, 2), 3: (Status.DONE, 2), 4: (Status.DONE, 1)}
    assert [(i["line"], i["kind"], i["try"]) for i in cell.injected] == [(2, "matfail", 1), (3, "objfail", 1)]
    first2, first3 = res.outcomes[0].tries[0], res.outcomes[1].tries[0]
    assert (first2.result.robstate, first2.result.failure) == ("MATFAIL", "injected")
    assert first2.recovery.released == ["LOCPIN1"]        # mid-pull: let go back in its hole, then tried again
    assert first3.result.robstate == "OBJFAIL" and "gripper opened" in first3.recovery.actions
    assert cell.carried == ["LOCPIN1", "SUPPORT1"]        # each removed part carried away once, after its good try
    assert res.counts()["tries"] == 5 and res.reschedules == 2
    recs = read_trace(tmp_path / "t.jsonl")
    tries = [(r["line"], r["try"]) for r in recs if r["event"] == "try"]
    assert tries == [(2, 1), (2, 2), (3, 1), (3, 2), (4, 1)]
    assert [r["line"] for r in recs if r["event"] == "reschedule"] == [2, 3]


def test_the_last_failed_try_stops_the_run_by_default():
    comp = compiled(SUPPORT, PIN, UNSUPPORT)
    res, _ = schedule(comp, ["2:objfail:1,2"])          # the cell model's max_tries is 2
    assert not res.ok and comp.cell.defaults.on_failure == "stop"
    assert statuses(res) == {2: (Status.FAILED, 2), 3: (Status.NOT_RUN, 0), 4: (Status.NOT_RUN, 0)}
    assert "used up" in res.outcomes[0].last_why


def test_skip_skips_exactly_the_tasks_that_depend_on_the_failed_one():
    comp = compiled(SUPPORT, PIN, UNSUPPORT)             # 4 takes away what 2 placed; 3 is independent
    assert [s.depends_on for s in comp.plan.steps] == [(), (), (2,)]
    res, cell = schedule(comp, ["2:objfail:1,2"], policy="skip")
    assert statuses(res) == {2: (Status.FAILED, 2), 3: (Status.DONE, 1), 4: (Status.SKIPPED, 0)}
    assert res.outcomes[2].because == (2,) and cell.carried == ["LOCPIN1"]


def test_skip_follows_dependencies_through_skipped_tasks(thesis_cell):
    """A task mated onto something placed on the failed part's successor is skipped too."""
    def step(line, deps=()):
        return P.Step(line, f"task {line}", (P.Grasp(line=line, obj="PEG1", width_mm=12.0),
                                             P.Release(line=line, obj="PEG1", width_mm=12.0)), 0, deps)
    plan = P.Plan("thesis", "", (step(1), step(2, (1,)), step(3, (2,)), step(4), step(5, (4,))))
    cell = FaultyCell(FakeBackend(thesis_cell), [parse_fault("1:objfail:1,2")])
    res = Scheduler(Executor(thesis_cell, cell), policy="skip", before_try=cell.arm).run(plan)
    assert [o.status for o in res.outcomes] == [Status.FAILED, Status.SKIPPED, Status.SKIPPED, Status.DONE, Status.DONE]


class ReleaseFails(FakeBackend):
    def release(self):
        raise CellError("the gripper does not open")


class DwellFails(FakeBackend):
    def dwell(self, s):
        raise CellError("the arm's controller does not answer")


@pytest.mark.parametrize("make, fault, failure", [(ReleaseFails, ["1:objfail"], "objfail"), (DwellFails, [], "device")])
def test_a_cell_left_unsafe_or_faulty_stops_the_run_even_under_skip(thesis_cell, make, fault, failure):
    def step(line):
        return P.Step(line, f"task {line}", (P.Grasp(line=line, obj="PEG1", width_mm=12.0), P.Dwell(line=line, seconds=0.1)))
    plan = P.Plan("thesis", "", (step(1), step(2)))       # independent of each other
    cell = FaultyCell(make(thesis_cell), [parse_fault(f) for f in fault])
    res = Scheduler(Executor(thesis_cell, cell), policy="skip", before_try=cell.arm).run(plan)
    first, second = res.outcomes
    assert first.status is Status.FAILED and first.result.failure == failure and first.halts
    assert len(first.tries) == 1 and second.status is Status.NOT_RUN


def test_a_failure_another_try_cannot_change_is_not_rescheduled(thesis_cell):
    step = P.Step(1, "t", (P.Dwell(line=1, seconds=float("nan")),))
    res = Scheduler(Executor(thesis_cell, FakeBackend(thesis_cell))).run(P.Plan("thesis", "", (step,)))
    (o,) = res.outcomes
    assert o.status is Status.FAILED and len(o.tries) == 1 and o.result.failure == "invalid"


# ------------------------------------------------------------------ MAXTRY

def test_maxtry_is_honoured_both_ways():
    res, _ = schedule(compiled(SUPPORT + " MAXTRY.EQ. 3"), ["2:objfail:1,2"])
    assert statuses(res) == {2: (Status.DONE, 3)}                    # more than the cell's default 2
    res, _ = schedule(compiled(SUPPORT + " MAXTRY.EQ. 1"), ["2:objfail"])
    assert statuses(res) == {2: (Status.FAILED, 1)}                  # fewer


def test_maxtry_is_carried_in_the_plan_and_round_trips():
    comp = compiled(SUPPORT + " MAXTRY.EQ. 4", UNSUPPORT)
    s1, s2 = comp.plan.steps
    assert (s1.max_tries, s1.depends_on, s2.max_tries, s2.depends_on) == (4, (), 0, (2,))
    assert P.from_text(P.to_text(comp.plan)) == comp.plan
    assert P.from_json(P.to_json(comp.plan)) == comp.plan
    with pytest.raises(P.PlanFormatError):
        P.from_text(P.to_text(comp.plan).replace("# max tries: 4", "# max tries: four"))


@pytest.mark.parametrize("value, words", [("0", "below one try"), ("-2", "below one try"), ("11", "beyond the most tries"),
                                          ("1e999", "finite"), ("2.5", "whole number"), ("nan", ""), ("2 s", "no unit")])
def test_maxtry_out_of_bounds_is_an_error_at_its_value(value, words):
    text = "\n".join((CELL, SUPPORT + f" MAXTRY.EQ. {value}")) + "\n"
    comp = compile_text(text, "p.tal")
    assert not comp.ok
    (d,) = [d for d in comp.diagnostics if d.severity == "error"]
    col = text.splitlines()[1].index("MAXTRY") + 1
    assert d.span.line == 2 and d.span.column >= col, (d.span, d.message)
    assert words.lower() in d.message.lower(), d.message


def test_the_cell_models_max_tries_is_bounded(tmp_path):
    from runtime.cellmodel import CellModelError, load_cell
    text = (ROOT / "programs" / "cells" / "thesis.toml").read_text()
    line = next(i for i, s in enumerate(text.splitlines(), 1) if s.startswith("max_tries = 2 "))
    for bad in ("0", "1000", "inf", "2.5", '"two"'):
        p = tmp_path / "c.toml"
        p.write_text(text.replace("max_tries = 2 ", f"max_tries = {bad} "))
        with pytest.raises(CellModelError) as exc:
            load_cell(p)
        assert f"c.toml:{line}:" in str(exc.value) and "defaults.max_tries" in str(exc.value), (bad, str(exc.value))
    p.write_text(text.replace('on_failure = "stop"', 'on_failure = "retry"'))
    with pytest.raises(CellModelError, match="on_failure"):
        load_cell(p)


# ------------------------------------------------------------------ dependencies the checker derives

def test_dependencies_follow_the_assembly():
    comp = compiled("SIMP_PEG_IN_HOLE PEG1 PEG1_SIDE1 FIT BLOCKS_SIDE5 GUARDED",
                    "PEG_RETAIN CLIP1 CLIP1_SIDE1 FIT PEG1_SIDE2 GUARDED FORCETHR.EQ. 40 N",   # onto PEG1
                    "CRIP_SHT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 GUARDED FORCETHR.EQ. 20 N",  # onto BLOCKS
                    "WELD_SOLD TAB1 TAB1_SIDE2 COPLANAR SHEET1_SIDE3 GUARDED")               # onto SHEET1
    assert [(s.line, s.depends_on) for s in comp.plan.steps] == [(2, ()), (3, (2,)), (4, ()), (5, (4,))]


def test_a_task_onto_a_side_a_removal_freed_depends_on_the_removal():
    comp = compiled("PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST BLOCKS_SIDE2 GUARDED",
                    "RMV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST BLOCKS_SIDE2 GUARDED",
                    "PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST BLOCKS_SIDE2 GUARDED")    # back from the conveyor
    assert [(s.line, s.depends_on) for s in comp.plan.steps] == [(2, ()), (3, (2,)), (4, (3,))]


# ------------------------------------------------------------------ --repeat

class ResettableCell(FakeBackend):
    def __init__(self, model):
        super().__init__(model)
        self.resets = 0

    def reset_scene(self):
        self.resets += 1
        self.t = 0.0                     # as the simulator's reset: the backend's clock starts again


def test_repeat_assembles_each_product_with_a_timed_changeover_between(tmp_path):
    comp = compiled(PIN, SUPPORT, UNSUPPORT)
    d = comp.cell.defaults
    inner = ResettableCell(comp.cell)
    with Trace(tmp_path / "t.jsonl") as tr:
        cell = ChangeoverCell(inner, d.unload_time_s, d.setup_time_s, tr)
        res = Scheduler(Executor(comp.cell, cell, tr)).run(comp.plan, 3, cell.changeover)
    assert res.ok and len(res.products) == 3 and inner.resets == 2
    assert inner.carried == ["LOCPIN1", "SUPPORT1"] * 3               # the presenter fed each product's parts
    per_product = sum(p.time_s for p in res.products)
    assert res.time_s == pytest.approx(per_product + 2 * (d.unload_time_s + d.setup_time_s))
    recs = read_trace(tmp_path / "t.jsonl")
    ts = [r["t"] for r in recs]
    assert ts == sorted(ts)                                          # the clock goes on across the changeover
    changes = [r for r in recs if r["event"] == "changeover"]
    assert [c["product"] for c in changes] == [2, 3] and all(c["assumed"] for c in changes)
    assert [c["unload_s"] + c["setup_s"] for c in changes] == [50.0, 50.0]


def test_a_cell_that_cannot_unload_cannot_repeat(thesis_cell):
    with pytest.raises(CellError, match="cannot assemble a product after another"):
        ChangeoverCell(FakeBackend(thesis_cell), 1.0, 1.0)


def test_a_fault_that_never_fires_is_reported_not_dropped():
    comp = compiled(SUPPORT)                       # FREE_MOVE: no control cycle after the grasp
    res, cell = schedule(comp, ["2:matfail@5"])
    assert res.ok and cell.injected == []
    assert cell.missed() == [{"product": 1, "line": 2, "try": 1, "kind": "matfail"}]


@pytest.mark.parametrize("spec", ["7", "7:crash", "x:objfail", "7:matfail@0", "7:objfail:0"])
def test_a_bad_fault_spec_is_refused(spec):
    with pytest.raises(ValueError):
        parse_fault(spec)


def test_the_repl_refuses_maxtry_instead_of_ignoring_it(thesis_cell):
    from tal.session import Session
    s = Session(thesis_cell, lambda model: FakeBackend(model))
    out = s.submit(SUPPORT + " MAXTRY.EQ. 3")
    assert out.result is None and out.restored
    (d,) = out.diagnostics
    assert "MAXTRY" in d.message and d.span.column == len(SUPPORT) + 2
    assert s.submit(SUPPORT).result.ok                   # the same line without it runs, the state was kept clean
