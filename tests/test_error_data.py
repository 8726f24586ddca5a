"""Errors carry data: the code that must tell one error from another reads a field, not the text."""
import pytest

from runtime import bounds
from runtime.cellmodel import CellModelError, loads_cell
from tal.parser import is_not_a_program, parse


def test_a_bound_violation_says_its_kind_and_whether_it_names_its_limit():
    env = {"sensor.force_range": 120.0}
    b = bounds.CONSTRAINTS["FORCETHR"]
    v = bounds.violation(b, 1000.0, {**env, "sensor.force_resolution": 0.05, "defaults.force_limit": 100.0})
    assert v.kind == "high" and v.names_limit and v.phrase.startswith("is beyond")
    assert bounds.violation(b, float("nan"), env).kind == "finite"
    assert bounds.violation(bounds.CONSTRAINTS["ANGLE"], 0.0, env).kind == "zero"


def test_a_toml_error_is_marked_as_one():
    with pytest.raises(CellModelError) as exc:
        loads_cell("[cell\nname = 1\n", "x.toml")
    assert exc.value.syntax and exc.value.line == 1 and not exc.value.file
    with pytest.raises(CellModelError) as exc:
        loads_cell("[cell]\nname = 1\n", "x.toml")
    assert not exc.value.syntax


def test_a_cell_model_given_as_a_program_is_told_by_its_code():
    program, diags = parse('[cell]\nname = "thesis"\n[robot]\nkind = "sir1"\n')
    assert is_not_a_program(diags) and diags[0].code == "not_a_program"
    _, diags = parse("SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT\n")
    assert not is_not_a_program(diags)
