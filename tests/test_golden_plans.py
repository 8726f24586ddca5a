"""Every example program compiles to its checked-in plan (tests/golden/plans)."""
import os
from pathlib import Path

import pytest

from runtime.plan import from_json, from_text, to_json, to_text
from tal.compiler import compile_file
from golden_util import check_golden

ROOT = Path(__file__).resolve().parent.parent
PROGRAMS = sorted((ROOT / "programs").glob("*.tal")) + sorted((ROOT / "programs" / "examples").glob("*.tal"))
GOLDEN = ROOT / "tests" / "golden" / "plans"


def _rel(p: Path) -> str:
    return os.path.relpath(p, ROOT)


@pytest.mark.parametrize("program", PROGRAMS, ids=lambda p: p.stem)
def test_program_compiles_to_its_golden_plan(program, update_golden, monkeypatch):
    monkeypatch.chdir(ROOT)
    comp = compile_file(_rel(program))
    assert comp.ok, comp.report()
    text = to_text(comp.plan)
    check_golden(GOLDEN / f"{program.stem}.plan", text, update_golden)


@pytest.mark.parametrize("program", PROGRAMS, ids=lambda p: p.stem)
def test_plan_round_trips_through_text_and_json(program, monkeypatch):
    monkeypatch.chdir(ROOT)
    plan = compile_file(_rel(program)).plan
    assert from_text(to_text(plan)) == plan
    assert from_json(to_json(plan)) == plan


def test_every_verb_has_an_example():
    from tal.vocabulary import VERBS
    text = " ".join(p.read_text() for p in PROGRAMS)
    missing = [v for v in VERBS if f"\n{v} " not in text]
    assert not missing, f"verbs without an example program: {missing}"


def test_thesis_example_line_compiles(thesis_cell):
    from tal.compiler import compile_text
    comp = compile_text("SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0\n", "x.tal",
                        cell=thesis_cell)
    assert comp.ok, comp.report()
    ins = [p for p in comp.plan.primitives if p.KIND == "INSERT"]
    assert len(ins) == 1 and ins[0].fz_th1_n == 8.0 and ins[0].depth_mm == 20.0
