"""The contact models' keys in the cell model: read in their units, bounded, checked against the part."""
from pathlib import Path

import pytest

from runtime.cellmodel import CellModelError, load_cell

ROOT = Path(__file__).resolve().parent.parent
THESIS = (ROOT / "programs" / "cells" / "thesis.toml").read_text()


def _load(tmp_path, text):
    p = tmp_path / "cell.toml"
    p.write_text(text)
    return load_cell(p)


def _problems(tmp_path, old, new):
    assert old in THESIS
    with pytest.raises(CellModelError) as e:
        _load(tmp_path, THESIS.replace(old, new, 1))
    return [(p.key, p.message) for p in e.value.problems]


def test_the_thesis_parts_have_the_geometry_their_operations_need():
    cell = load_cell(ROOT / "programs" / "cells" / "thesis.toml")
    s = cell.sides
    assert s["BLOCKS_SIDE6"].depth_mm > s["BOLT_SIDE1"].param("thread_length")   # the head seats
    assert s["DOWEL1_SIDE1"].param("shoulder") < s["BLOCKS_SIDE8"].depth_mm       # the shoulder stops it
    assert s["BLOCKS_SIDE8"].param("youngs_modulus") == 1000.0                   # "1 GPa" in MPa
    assert s["PEG1_SIDE2"].param("groove_depth") == 0.6
    assert s["CLIP1_SIDE1"].param("hooks") == 3
    assert s["BLOCKS_SIDE10"].param("slot_depth") <= s["BLOCKS_SIDE10"].depth_mm
    assert s["CAP1_SIDE1"].param("lugs") == 2 and s["CAP1_SIDE1"].param("missing", 7.0) == 7.0


@pytest.mark.parametrize("old, new, key, words", [
    ("shoulder = 12.0", "shoulder = 25.0", "DOWEL1_SIDE1.shoulder", "reaches the end of DOWEL1"),
    ("bush_diameter = 8.0", "bush_diameter = 5.0", "BLOCKS_SIDE8.bush_diameter", "more than the hole's diameter"),
    ("poisson = 0.4", "poisson = 0.6", "BLOCKS_SIDE8.poisson", "0.499"),
    ('youngs_modulus = "1 GPa"', 'youngs_modulus = "1 N"', "BLOCKS_SIDE8.youngs_modulus", "unit of force"),
    ("hooks = 3", "hooks = 2.5", "CLIP1_SIDE1.hooks", "whole number"),
    ("slot_depth = 8.0", "slot_depth = 13.0", "BLOCKS_SIDE10.slot_depth", "socket's depth"),
    ("spring_start = 5.0", "spring_start = 9.0", "BLOCKS_SIDE10.spring_start", "above slot_depth"),
    ("thread_length = 30.0", "thread_length = 40.0", "BOLT_SIDE1.thread_length", "reaches the end of BOLT"),
    ("groove_depth = 0.6", "groove_dept = 0.6", "PEG1_SIDE2", "did you mean 'groove_depth'"),
])
def test_a_bad_contact_key_is_one_clear_problem(tmp_path, old, new, key, words):
    problems = _problems(tmp_path, old, new)
    assert len(problems) == 1, problems
    assert key in problems[0][0] and words in problems[0][1], problems


def test_a_contact_key_of_the_wrong_side_kind_is_unknown(tmp_path):
    problems = _problems(tmp_path, "groove_depth = 0.6", "groove_depth = 0.6\nslot_depth = 3.0")
    assert len(problems) == 1 and "unknown key" in problems[0][1]
