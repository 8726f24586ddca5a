"""The grammar and parser: the thesis's instruction form, constraints, units, case, comments, positions."""
import pytest

from tal.parser import parse


def one(text):
    prog, diags = parse(text)
    assert not diags, [d.message for d in diags]
    assert len(prog.instructions) == 1
    return prog.instructions[0]


def test_thesis_instruction():
    ins = one("SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0")
    assert (ins.verb.text, ins.obj.text, ins.side.text, ins.relation.text, ins.asm_side.text) == \
        ("SIMP_PEG_IN_HOLE", "PEG3", "PEG3_SIDE1", "FIT", "BLOCKS_SIDE4")
    assert ins.modifier.text == "GUARDED"
    (c,) = ins.constraints
    assert c.name.text == "FORCETHR" and c.op.text == ".EQ." and c.value.number == 8.0 and c.value.unit is None


@pytest.mark.parametrize("form", ["FORCETHR.EQ. 8.0", "FORCETHR.EQ.8.0", "FORCETHR .EQ. 8.0", "FORCETHR = 8.0",
                                  "forcethr.eq.8"])
def test_constraint_spellings(form):
    (c,) = one(f"SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 {form}").constraints
    assert c.name.text == "FORCETHR" and c.value.number == 8.0


@pytest.mark.parametrize("value,number,unit", [("8 N", 8, "N"), ("0.5Nm", 0.5, "Nm"), ("20 mm", 20, "mm"),
                                               ("5 mm/s", 5, "mm/s"), ("30 s", 30, "s"), ("1.5 deg", 1.5, "deg"),
                                               ("0.5 N.m", 0.5, "N.m"), ("-3", -3, None), ("1e1", 10, None)])
def test_units(value, number, unit):
    (c,) = one(f"SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 X.EQ. {value}").constraints
    assert c.value.number == number and c.value.unit == unit


def test_several_constraints_and_a_unit_that_looks_like_a_name():
    ins = one("SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TIMEOUT.EQ. 30 MAXREP.EQ.3 SPEED.EQ. 2 mm/s STRATEGY.EQ. thesis")
    assert [c.name.text for c in ins.constraints] == ["TIMEOUT", "MAXREP", "SPEED", "STRATEGY"]
    assert ins.constraints[0].value.unit is None          # "30 MAXREP" is not "30 M" + "AXREP"
    assert ins.constraints[3].value.name == "THESIS"


def test_case_insensitive_and_upper_cased():
    ins = one("simp_peg_in_hole peg3 peg3_side1 fit blocks_side4 guarded")
    assert ins.verb.text == "SIMP_PEG_IN_HOLE" and ins.verb.keyword and ins.obj.text == "PEG3"


def test_keyword_prefix_is_a_name():
    ins = one("SCREWS A B FITS C")
    assert ins.verb.text == "SCREWS" and not ins.verb.keyword and not ins.relation.keyword


def test_comments_blank_lines_header_and_positions():
    text = 'CELL "cells/thesis.toml"  # the cell\n\n# a comment\n   SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 # tail\n'
    prog, diags = parse(text)
    assert not diags and prog.headers[0].path == "cells/thesis.toml"
    ins = prog.instructions[0]
    assert (ins.span.line, ins.span.column) == (4, 4)
    assert (ins.obj.span.line, ins.obj.span.column, ins.obj.span.end_column) == (4, 10, 14)


def test_all_syntax_errors_are_collected_and_good_lines_kept():
    text = "SIMP_PEG_IN_HOLE PEG3\nSCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6\n8 8 8\n"
    prog, diags = parse(text)
    assert [d.span.line for d in diags] == [1, 3]
    assert len(prog.instructions) == 1 and prog.instructions[0].line == 2


def test_eof_maps_to_the_end_of_the_text():
    text = "SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6\nSIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1"
    _, diags = parse(text)
    (d,) = diags
    assert (d.span.line, d.span.column) == (2, len("SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1") + 1)
    assert "missing" in d.message


def test_windows_line_endings():
    prog, diags = parse("SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6\r\nSCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6\r\n")
    assert not diags and len(prog.instructions) == 2
