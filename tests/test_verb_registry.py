"""A verb is one record in tal/vocabulary.py's registry and one expansion function: two toy verbs
added here, without touching any other module, parse, check and plan."""
import pytest

from runtime import plan as P
from tal import planner
from tal.compiler import compile_text
from tal.diagnostics import Diagnostic
from tal.vocabulary import VERBS, VerbSpec, register, unregister

CHECKED = []


def lay(c):
    """LAY: put a part on a face with a guarded contact, nothing more."""
    planner.fetch(c)
    up = planner.position(c)
    planner.contact(c, up, float(c.param("FORCETHR", c.d.contact_force_n)))
    planner.release_and_retract(c, up)
    planner.settle(c, 0.0)


def lift(c):
    """LIFT: take a part that LAY put down away again."""
    planner.pick_assembled(c)
    planner.pull_out(c, 0.0)
    planner.take_away(c, c.approach_mm())


def lay_check(cell, spec, obj, held, asm, params, span, cs):
    CHECKED.append((spec.name, obj, asm.name))
    return [Diagnostic(f"{spec.name} of {obj} is a toy", span, severity="warning")]


@pytest.fixture
def toy_verbs():
    register(VerbSpec("LAY", ("AGAINST",), (("face", "face"),), ("GUARDED",), ("FORCETHR", "SPEED"), "presented",
                      "lay a part on a face", lay, checks=(lay_check,)))
    register(VerbSpec("LIFT", ("AGAINST",), (("face", "face"),), ("GUARDED", "FREE_MOVE"), ("SPEED",), "assembled",
                      "take away a part LAY put down", lift, placed_by="LAY"))
    CHECKED.clear()
    yield
    unregister("LAY")
    unregister("LIFT")


def test_a_toy_verb_parses_checks_and_plans(toy_verbs, thesis_cell):
    text = ("LAY SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 GUARDED FORCETHR.EQ. 20 N MAXTRY.EQ. 2\n"
            "LIFT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 FREE_MOVE\n")
    comp = compile_text(text, "toy.tal", cell=thesis_cell)
    assert comp.ok, comp.report()
    assert CHECKED == [("LAY", "SHEET1", "BLOCKS_SIDE3")]           # the record's check ran
    assert [d.message for d in comp.diagnostics if d.severity == "warning"] == ["LAY of SHEET1 is a toy"]
    first, second = comp.plan.steps
    kinds = [p.KIND for p in first.primitives]
    assert kinds[0] == "REQUEST" and "MOVE_GUARDED" in kinds and first.max_tries == 2   # MAXTRY: every verb's
    guarded = next(p for p in first.primitives if isinstance(p, P.MoveGuarded))
    assert guarded.stop_force_n == 20.0
    mated = [p for p in second.primitives if isinstance(p, P.Mated)]
    assert mated and mated[0].removed                                 # the removal puts it on the conveyor


def test_a_toy_removal_is_judged_by_its_record(toy_verbs, thesis_cell):
    comp = compile_text("CRIP_SHT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 GUARDED FORCETHR.EQ. 20 N\n"
                        "LIFT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 FREE_MOVE\n", "toy.tal", cell=thesis_cell)
    assert [d.message for d in comp.diagnostics if d.severity == "error"] == [
        "LIFT removes a part placed by LAY, but SHEET1 was placed by CRIP_SHT"]
    bad = compile_text("LAY SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 DEPTH.EQ. 2 mm\n", "toy.tal", cell=thesis_cell)
    assert any(d.message == "DEPTH does not apply to LAY" for d in bad.diagnostics)


def test_the_registry_refuses_a_second_record_and_unknown_words():
    with pytest.raises(ValueError, match="already registered"):
        register(VERBS["SCREW"])
    with pytest.raises(ValueError, match="unknown words"):
        register(VerbSpec("BEND", ("BENDS",), (("face", "face"),), ("GUARDED",), (), "presented", "", lay))
    assert "BEND" not in VERBS


def test_every_built_in_verb_names_an_expansion_and_checks_that_exist():
    for spec in VERBS.values():
        assert callable(planner.__dict__[spec.expansion.split(":")[1]]), spec.name
        assert all(callable(f) for f in spec.check_functions()), spec.name
        assert "MAXTRY" in spec.constraints
