"""The checker's coarse swept-path check: the fingers and the held part along the straight path
between planned free poses, against what stands in the cell (tal/path_checks.py)."""

from runtime import plan as P
from tal.path_checks import path_diagnostics

DOWN = (180.0, 0.0, 0.0)      # roll pitch yaw of a wrist pointing down


def _plan(*moves):
    prims = tuple(P.MoveFree(line=4, pose=(*xyz, *DOWN), speed_mm_s=100.0, why=why) for xyz, why in moves)
    return P.Plan("thesis", "", steps=(P.Step(line=4, source="test", primitives=prims),))


def _pin_top(cell):
    return cell.object_in_base("LOCPIN1")[2, 3] + cell.objects["LOCPIN1"].length_mm / 2


def test_open_fingers_swept_through_the_standing_locating_pin_are_reported_naming_it(thesis_cell):
    pin = thesis_cell.object_in_base("LOCPIN1")[:3, 3]
    tool = thesis_cell.tool.xyz_mm[2]
    z = _pin_top(thesis_cell) - 5.0 + tool            # the fingertips 5 mm below the pin's top
    # along the jaws' axis (base y for this hand): a finger runs into the pin
    plan = _plan(((pin[0], pin[1] - 60.0, z), "transfer"), ((pin[0], pin[1] + 60.0, z), "position"))
    diags = path_diagnostics(thesis_cell, plan, [])
    assert len(diags) == 1 and diags[0].severity == "error"
    assert "LOCPIN1" in diags[0].message and "transfer" in diags[0].message and "position" in diags[0].message


def test_the_same_sweep_above_the_pin_or_straddling_it_is_clean(thesis_cell):
    pin = thesis_cell.object_in_base("LOCPIN1")[:3, 3]
    tool = thesis_cell.tool.xyz_mm[2]
    high = _pin_top(thesis_cell) + 2.0 + tool
    assert path_diagnostics(thesis_cell, _plan(((pin[0], pin[1] - 60, high), "a"), ((pin[0], pin[1] + 60, high), "b")), []) == []
    low = _pin_top(thesis_cell) - 5.0 + tool
    # across the jaws' axis, the pin between the open fingers: they straddle it
    assert path_diagnostics(thesis_cell, _plan(((pin[0] - 60, pin[1], low), "a"), ((pin[0] + 60, pin[1], low), "b")), []) == []


def test_the_shipped_examples_pass_the_path_check(root):
    from tal.compiler import compile_file
    for f in sorted((root / "programs").glob("**/*.tal")):
        comp = compile_file(str(f))
        assert not [d for d in comp.diagnostics if "hand's path" in d.message], f


def test_a_repeated_step_is_reported_on_each_line_and_the_memo_follows_the_standing_parts(thesis_cell):
    """The check remembers steps it has seen (a long program repeats its instructions): the answer
    must still be given on every line, and must change when what stands in the cell changes."""
    pin = thesis_cell.object_in_base("LOCPIN1")[:3, 3]
    z = _pin_top(thesis_cell) - 5.0 + thesis_cell.tool.xyz_mm[2]
    prims = tuple(P.MoveFree(line=4, pose=(*xyz, *DOWN), speed_mm_s=100.0, why=why)
                  for xyz, why in (((pin[0], pin[1] - 60.0, z), "transfer"), ((pin[0], pin[1] + 60.0, z), "position")))
    steps = tuple(P.Step(line=k, source="test", primitives=tuple(P.same_on_line(p, k) for p in prims)) for k in (4, 5))
    plan = P.Plan("thesis", "", steps=steps)
    diags = path_diagnostics(thesis_cell, plan, [])
    assert [d.span.line for d in diags] == [4, 5] and all("LOCPIN1" in d.message for d in diags)
    world = {o.name: thesis_cell.object_in_base(o.name) for o in thesis_cell.objects.values()
             if o.location.kind in ("fixed", "assembled") and o.name != "LOCPIN1"}
    assert path_diagnostics(thesis_cell, plan, [], world=world) == []        # the pin taken out: clear
    assert len(path_diagnostics(thesis_cell, plan, [])) == 2                 # and back: hit again


def test_the_fingers_are_as_long_as_the_cells_tool_reaches_beyond_the_palm(thesis_cell, root):
    # a pin whose foot is 60 mm above the grip point, in a finger's path: past the SIR-1's 40 mm
    # fingers (its tool 60 mm beyond the wrist, less the 20 mm palm), across the UR5e's 130 mm
    from runtime import geometry as G
    from runtime.cellmodel import load_cell
    from tal.path_checks import finger
    ur5e = load_cell(root / "programs" / "cells" / "thesis_ur5e.toml")
    assert finger(thesis_cell).size_mm[2] == 40.0 and finger(ur5e).size_mm[2] == 130.0
    for cell, hits in ((thesis_cell, False), (ur5e, True)):
        tool = cell.tool.xyz_mm[2]
        grip = (-450.0, 250.0, 150.0) if cell is ur5e else (400.0, 0.0, -100.0)
        side = 27.0                                    # a finger's middle off the grip axis (open)
        pin = G.translate(grip[0], grip[1] + side, grip[2] + 60.0 + cell.objects["LOCPIN1"].length_mm / 2)
        plan = _plan(((grip[0] - 60.0, grip[1], grip[2] + tool), "transfer"),
                     ((grip[0] + 60.0, grip[1], grip[2] + tool), "position"))
        plan = P.Plan(cell.name, "", steps=plan.steps)
        diags = path_diagnostics(cell, plan, [], world={"LOCPIN1": pin})
        assert bool(diags) == hits, (cell.name, [d.message for d in diags])
        if hits:
            assert "the hand's path from the transfer pose to the position pose runs into LOCPIN1: a finger" in diags[0].message
