"""The checker tells the truth: finite, bounded numbers; no cascades; no constraint accepted and ignored."""
from pathlib import Path

import pytest

from runtime import plan as P
from tal.compiler import compile_text
from tal.vocabulary import VERBS

ROOT = Path(__file__).resolve().parent.parent
CELL = str(ROOT / "programs" / "cells" / "thesis.toml")


def _compile(thesis_cell, *lines, reach=False):
    return compile_text("\n".join(lines) + "\n", "p.tal", cell=thesis_cell, check_reach=reach)


def _errors(comp):
    return [(d.span.line, d.span.column, d.message) for d in comp.diagnostics if d.severity == "error"]


# ------------------------------------------------------------------ numbers that are not numbers

@pytest.mark.parametrize("constraint, verb_line", [
    ("MAXREP.EQ. 1e400", "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED"),
    ("FORCETHR.EQ. 1e400 N", "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED"),
    ("DWELL.EQ. 1e400 s", "CRIP_SHT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 GUARDED"),
    ("DEPTH.EQ. 1e400 mm", "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED"),
    ("TIMEOUT.EQ. 1e400 min", "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED"),
    ("ANGLE.EQ. -1e400 deg", "PUSH_TWIST CAP1 CAP1_SIDE1 FIT BLOCKS_SIDE10 GUARDED"),
    ("SPEED.EQ. 1e308 m/s", "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED"),   # inf after the unit
])
def test_a_number_that_is_not_finite_is_an_error_at_its_column(thesis_cell, constraint, verb_line):
    comp = _compile(thesis_cell, f"{verb_line} {constraint}")
    col = len(verb_line) + 2 + constraint.index(" ") + 1
    errs = _errors(comp)
    assert len(errs) == 1 and errs[0][:2] == (1, col) and "finite" in errs[0][2], errs
    assert comp.plan is None


@pytest.mark.parametrize("constraints, words", [
    ("SPEED.EQ. 1e-300", "SPEED of 1e-300 mm/s is below the slowest mating speed (0.1 mm/s)"),
    ("SPEED.EQ. 500 mm/s", "beyond the robot's top speed at the finger tip (460 mm/s)"),
    ("MAXREP.EQ. 101", "MAXREP of 101 is beyond the most repetitions (100)"),
    ("MAXREP.EQ. 0", "is below one repetition (1)"),
    ("TIMEOUT.EQ. 2 ms", "TIMEOUT of 0.002 s is below the shortest TOUT (0.1 s)"),
    ("TIMEOUT.EQ. 2 min TORQTHR.EQ. 3 Nm", "TORQTHR of 3 N·m is beyond the cell's torque_limit (2 N·m)"),
    ("FORCETHR.EQ. 0.05", "below the sensor's force resolution (0.1 N)"),
])
def test_constraints_have_bounds(thesis_cell, constraints, words):
    comp = _compile(thesis_cell, f"SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED {constraints}")
    assert any(words in m for _, _, m in _errors(comp)), _errors(comp)


def test_dwell_is_bounded_by_the_tasks_timeout(thesis_cell):
    line = "CRIP_SHT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 GUARDED FORCETHR.EQ. 20 N"
    errs = _errors(_compile(thesis_cell, f"{line} DWELL.EQ. 1e9 s"))
    assert len(errs) == 1 and "DWELL of 1e+09 s is beyond the task's TIMEOUT (60 s)" in errs[0][2]
    assert not _errors(_compile(thesis_cell, f"{line} DWELL.EQ. 70 s TIMEOUT.EQ. 80 s"))
    assert _errors(_compile(thesis_cell, f"{line} DWELL.EQ. 70 s TIMEOUT.EQ. 65 s"))


def test_every_constraint_has_a_bound():
    from runtime import bounds
    from tal.vocabulary import CONSTRAINTS
    assert set(CONSTRAINTS) - {"STRATEGY"} == set(bounds.CONSTRAINTS)


def test_the_readme_table_of_bounds_is_the_codes():
    from runtime import bounds
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    start = readme.index("<!-- bounds:begin -->")
    end = readme.index("<!-- bounds:end -->")
    assert readme[start:end].split("\n", 1)[1] == bounds.markdown(), \
        "README's table of bounds differs from runtime/bounds.py: paste bounds.markdown() between the markers"


# ------------------------------------------------------------------ no cascades

def test_a_rejected_instruction_changes_no_assembly_state(thesis_cell):
    comp = _compile(thesis_cell,
                    "SIMP_PEG_IN_HOLE PEG1 PEG1_SIDE1 AGAINST BLOCKS_SIDE5 GUARDED",    # wrong relation
                    "SIMP_PEG_IN_HOLE PEG1 PEG1_SIDE1 FIT BLOCKS_SIDE5 GUARDED",        # PEG1 is still unused
                    "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED DEPTH.EQ. 99",  # rejected
                    "PEG_RETAIN CLIP1 CLIP1_SIDE1 FIT PEG3_SIDE2 GUARDED",              # depends on line 3: not repeated
                    "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED")        # PEG3 is still unused
    errs = _errors(comp)
    assert sorted({e[0] for e in errs}) == [1, 3], errs
    assert "already used" not in " ".join(m for _, _, m in errs)
    assert [t.line for t in comp.tasks] == [2, 5]


def test_a_line_that_only_fails_for_an_earlier_rejection_still_has_its_own_errors_listed(thesis_cell):
    comp = _compile(thesis_cell,
                    "PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST FIXTURE_SIDE1",
                    "RMV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST FIXTURE_SIDE1 GUARDED")
    assert [(l, "cannot be felt" in m) for l, _, m in _errors(comp)] == [(1, True), (2, True)]


def test_reach_errors_are_listed_with_the_rest(monkeypatch):
    monkeypatch.chdir(ROOT)
    text = ('CELL "tests/golden/errors/far_cell.toml"\n'
            "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED\n"
            "SIMP_PEG_IN_HOLE PEG9 PEG1_SIDE1 FIT BLOCKS_SIDE5 GUARDED\n")
    comp = compile_text(text, "p.tal")
    lines = sorted((d.span.line, "cannot reach" in d.message) for d in comp.errors)
    assert lines == [(2, True), (3, False)], comp.report()


# ------------------------------------------------------------------ words in the wrong slot

@pytest.mark.parametrize("line, message, col", [
    ("SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 BLOCKS_SIDE4 GUARDED",
     "expected a relation (FIT, AGAINST, COPLANAR) before BLOCKS_SIDE4", 34),
    ("SIMP_PEG_IN_HOLE PEG3 FIT BLOCKS_SIDE4 GUARDED", "expected the object's side before FIT", 23),
    ("SIMP_PEG_IN_HOLE PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED", "expected an object before PEG3_SIDE1", 18),
    ("PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED", "expected a verb before PEG3", 1),
])
def test_a_known_word_in_the_wrong_slot_names_what_is_missing(thesis_cell, line, message, col):
    errs = _errors(_compile(thesis_cell, line))
    assert errs == [(1, col, message)]


# ------------------------------------------------------------------ hints that are true

def test_the_unsensed_hint_fits_the_part(thesis_cell):
    comp = _compile(thesis_cell, "PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST FIXTURE_SIDE1 GUARDED")
    (d,) = comp.errors
    assert 'fixed_in = "S"' not in d.hint and "below the sensor" in d.hint and "FREE_MOVE (PROV_TEMP_SUP allows it)" in d.hint


# ------------------------------------------------------------------ no constraint accepted and ignored

_VALUES = {"FORCETHR": ("3 N", "4 N"), "TORQTHR": ("0.5 Nm", "0.6 Nm"), "DEPTH": ("5 mm", "6 mm"),
           "SPEED": ("2 mm/s", "3 mm/s"), "TIMEOUT": ("50 s", "55 s"), "MAXREP": ("2", "4"),
           "ANGLE": ("20 deg", "25 deg"), "DWELL": ("0.4 s", "0.6 s"), "STRATEGY": ("THESIS", "ADMITTANCE"),
           "MAXTRY": ("2", "3")}
_DEPTH = {"PEG_RETAIN": ("2 mm", "3 mm")}
# verb -> (lines before it, the instruction without modifier or constraints)
_SCENES = {
    "SIMP_PEG_IN_HOLE": ((), "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4"),
    "PUSH_TWIST": ((), "PUSH_TWIST CAP1 CAP1_SIDE1 FIT BLOCKS_SIDE10"),
    "MULT_PEG_IN_HOLE": ((), "MULT_PEG_IN_HOLE FORK FORK_SIDE1 FIT BLOCKS_SIDE7"),
    "PEG_RETAIN": (("SIMP_PEG_IN_HOLE PEG1 PEG1_SIDE1 FIT BLOCKS_SIDE5 GUARDED",),
                   "PEG_RETAIN CLIP1 CLIP1_SIDE1 FIT PEG1_SIDE2"),
    "SCREW": ((), "SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6"),
    "FORCE_FIT": ((), "FORCE_FIT DOWEL1 DOWEL1_SIDE1 FIT BLOCKS_SIDE8"),
    "RMV_LOC_PIN": ((), "RMV_LOC_PIN LOCPIN1 LOCPIN1_SIDE1 FIT BLOCKS_SIDE9"),
    "FLIP_OVER": ((), "FLIP_OVER WASHER10 WASHER10_SIDE2 AGAINST BLOCKS_SIDE1"),
    "PROV_TEMP_SUP": ((), "PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST BLOCKS_SIDE2"),
    "CRIP_SHT": ((), "CRIP_SHT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3"),
    "RMV_TEMP_SUP": (("PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST BLOCKS_SIDE2 GUARDED",),
                     "RMV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST BLOCKS_SIDE2"),
    "WELD_SOLD": (("CRIP_SHT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 GUARDED",),
                  "WELD_SOLD TAB1 TAB1_SIDE2 COPLANAR SHEET1_SIDE3"),
}
_CASES = [(v, m, c) for v, spec in VERBS.items() for m in spec.modifiers for c in spec.constraints]


def test_every_verb_has_a_scene():
    assert set(_SCENES) == set(VERBS)


@pytest.mark.parametrize("verb, modifier, name", _CASES, ids=lambda x: str(x))
def test_no_constraint_is_accepted_and_ignored(thesis_cell, verb, modifier, name):
    """Two values of a constraint give two plans, or the constraint is refused on this verb and modifier."""
    before, ins = _SCENES[verb]
    a, b = (_DEPTH.get(verb) if name == "DEPTH" else None) or _VALUES[name]
    comps = [_compile(thesis_cell, *before, f"{ins} {modifier} {name}.EQ. {v}") for v in (a, b)]
    if name in VERBS[verb].free_ignores and modifier == "FREE_MOVE":
        assert all(any("does not apply" in m for _, _, m in _errors(c)) for c in comps)
        return
    for c in comps:
        assert c.ok, c.report()
    last = [P.to_text(P.Plan("", "", (c.plan.steps[-1],))) for c in comps]
    assert last[0] != last[1], f"{name} on {verb} {modifier} changes nothing in the plan"


def test_torqthr_is_the_insertions_moment_stop(thesis_cell):
    line = "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED TORQTHR.EQ. "
    (ins,) = [p for p in _compile(thesis_cell, line + "0.5 Nm").plan.primitives if type(p) is P.Insert]
    assert ins.moment_stop_nm == 0.5
    (ins,) = [p for p in _compile(thesis_cell, "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4").plan.primitives
              if type(p) is P.Insert]
    assert ins.moment_stop_nm == 0.0
    errs = _errors(_compile(thesis_cell, line + "0.005 Nm"))
    assert len(errs) == 1 and "correction trigger" in errs[0][2], errs


# ------------------------------------------------------------------ time and moments

def test_a_mating_that_cannot_finish_in_its_timeout_gets_a_warning(thesis_cell):
    comp = _compile(thesis_cell, "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED "
                                 "DEPTH.EQ. 20 mm SPEED.EQ. 2 mm/s TIMEOUT.EQ. 1 s")
    warnings = [d for d in comp.diagnostics if d.severity == "warning"]
    assert comp.ok and len(warnings) == 1
    assert "20 mm at 2 mm/s, which takes 10 s: longer than its TIMEOUT of 1 s" in warnings[0].message
    assert warnings[0].span.column == comp.text.index("TIMEOUT") + 1
    comp = _compile(thesis_cell, "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED "
                                 "DEPTH.EQ. 20 mm SPEED.EQ. 2 mm/s TIMEOUT.EQ. 11 s")
    assert not comp.diagnostics


def test_a_press_beyond_the_torque_limit_at_the_sensor_is_refused(thesis_cell):
    # BLOCKS_SIDE1 is (55, 30) mm from the sensor's axis: 62.65 mm; 40 N there make 2.51 N·m > 2 N·m
    line = "CRIP_SHT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE1 GUARDED FORCETHR.EQ. "
    errs = _errors(_compile(thesis_cell, line + "40 N"))
    assert len(errs) == 1 and "63 mm off the sensor's axis" in errs[0][2] and "2.51 N·m" in errs[0][2], errs
    assert errs[0][1] == len(line) - len("FORCETHR.EQ. ") + 1
    assert not _errors(_compile(thesis_cell, line + "30 N"))       # 1.88 N·m


def test_a_press_on_a_part_the_sensor_does_not_carry_makes_no_moment_there(thesis_cell):
    comp = _compile(thesis_cell, "PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST FIXTURE_SIDE1 FREE_MOVE",
                    "WELD_SOLD TAB1 TAB1_SIDE1 AGAINST SUPPORT1_SIDE2 FREE_MOVE FORCETHR.EQ. 60 N")
    assert comp.ok, comp.report()     # 60 N 70 mm off the axis would make 4.2 N·m, were SUPPORT1 on the sensor


def test_every_shipped_example_checks(thesis_cell):
    from tal.compiler import compile_file
    for path in sorted((ROOT / "programs").rglob("*.tal")):
        comp = compile_file(str(path))
        assert comp.ok and not comp.diagnostics, comp.report()


def test_the_sim_names_the_real_reason_for_push_twist():
    # the sim seats a bayonet on its contact model; without one it says so (not "interference")
    from types import SimpleNamespace
    from runtime.sim.backend import SimBackend
    seat = P.Press(line=1, direction=(0, 0, -1), distance_mm=1, force_n=1, speed_mm_s=1, timeout_s=1, why="seat")
    why = SimBackend.refusal(SimpleNamespace(sim=SimpleNamespace(mounts=SimpleNamespace(all=[]))), seat)
    assert "interference" not in why and "no push_twist contact model" in why


# ------------------------------------------------------------------ the command line's numbers

@pytest.mark.parametrize("argv", [
    ["bench", "programs/peg_in_hole.tal", "--lateral", "nan"],
    ["bench", "programs/peg_in_hole.tal", "--tilt", "inf"],
    ["emulate", "--noise", "1e400"],
    ["emulate", "--measure", "--seconds=-inf"],
    ["kin", "ik", "nan", "0", "0", "0", "180"],
])
def test_numeric_options_must_be_finite(argv, capsys, monkeypatch):
    from cli_util import run_cli
    monkeypatch.chdir(ROOT)
    code, out, err = run_cli(argv, capsys)
    assert code == 2 and "not a finite number" in err and "Traceback" not in err


def test_the_repl_refuses_a_press_beyond_the_torque_limit_and_judges_the_next_line_on_the_real_state(thesis_cell):
    from runtime.fake_backend import FakeBackend
    from tal.session import Session
    s = Session(thesis_cell, lambda model: FakeBackend(model))
    bad = s.submit("SIMP_PEG_IN_HOLE PEG1 PEG1_SIDE1 AGAINST BLOCKS_SIDE5 GUARDED")
    assert not bad.ok and "does not take the relation AGAINST" in bad.diagnostics[0].message
    # the refused line placed nothing: PEG1_SIDE2 is not there, and that is said (not swallowed)
    after = s.submit("PEG_RETAIN CLIP1 CLIP1_SIDE1 FIT PEG1_SIDE2 GUARDED")
    assert not after.ok and "not part of the assembly yet" in after.diagnostics[0].message
    press = s.submit("CRIP_SHT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE1 GUARDED FORCETHR.EQ. 40 N")
    assert not press.ok and press.result is None and "torque_limit" in press.diagnostics[0].message


def test_the_readme_verb_table_lists_the_constraints_each_verb_takes():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    rows = {cells[1].strip(): cells for line in readme.splitlines()
            if line.startswith("| ") and (cells := line.split("|")) and cells[1].strip() in VERBS}
    assert set(rows) == set(VERBS)
    for verb, cells in rows.items():
        listed = cells[5].strip()
        if listed.startswith("as "):
            listed = rows[listed[3:].strip()][5].strip()
        spec = VERBS[verb]
        assert listed.split(" (")[0].split() == list(spec.constraints), verb
        assert ("GUARDED only)" in listed) == bool(spec.free_ignores), verb


@pytest.mark.parametrize("line", [
    "FORCE_FIT DOWEL1 DOWEL1_SIDE1 FIT BLOCKS_SIDE8 GUARDED FORCETHR.EQ. 150 N DEPTH.EQ. 12 mm",
    "RMV_LOC_PIN LOCPIN1 LOCPIN1_SIDE1 FIT BLOCKS_SIDE9 GUARDED FORCETHR.EQ. 120 N",
])
def test_a_force_the_cells_force_limit_stops_first_is_an_error(thesis_cell, line):
    # was accepted: the executor stops every motion at force_limit (100 N), so 150 N was never reached
    errs = _errors(_compile(thesis_cell, line))
    assert any("safety force limit" in m and "could never be reached" in m for _, _, m in errs), errs
