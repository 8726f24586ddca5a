"""Every shipped example runs ASMFREE in the simulator on both cells (the thesis's SIR-1 and the
UR5e), with the cells' real sensors: none is refused (force_fit.tal's 90 N was beyond the UR5e
sensor's 50 N range and weld_sold.tal's 3 N below its 3.5 N precision; the examples and DOWEL1's
fit changed, and the refusal itself is tested with programs of its own). The refusals and the
fastest run are in the default suite; the other runs are slow-marked."""
import json
from pathlib import Path

import pytest

from runtime import plan as P
from tal.compiler import compile_text
from tests.cli_util import run_cli, strip_wall

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "programs").glob("*.tal")) + sorted((ROOT / "programs" / "examples").glob("*.tal"))
CELLS = {"sir1": None, "ur5e": str(ROOT / "programs" / "cells" / "thesis_ur5e.toml")}
# refused by the sim backend's preflight, per cell; a verb made executable there leaves this list
NOT_SIMULATED: dict[str, dict[str, str]] = {}      # none today: the fastening models hang in both cells
# refused by the check on a cell, with the reason
REFUSED_AT_CHECK: dict[str, dict[str, str]] = {}   # none today; the refusal: test_a_forcethr_the_sensor_cannot_measure_...
# what the UR5e's sensor cannot measure: programs of their own, refused before anything moves
UR5E_REFUSED = [
    ("FORCE_FIT DOWEL1 DOWEL1_SIDE1 FIT BLOCKS_SIDE8 GUARDED FORCETHR.EQ. 90 N DEPTH.EQ. 12 mm",
     "FORCETHR of 90 N is beyond the sensor's force range (50 N)"),
    ("CRIP_SHT SHEET1 SHEET1_SIDE1 AGAINST BLOCKS_SIDE3 GUARDED\n"
     "WELD_SOLD TAB1 TAB1_SIDE2 COPLANAR SHEET1_SIDE3 GUARDED FORCETHR.EQ. 3 N DWELL.EQ. 2 s",
     "FORCETHR of 3 N is below the sensor's force resolution (3.5 N)"),
]
# runs that fail today (seed 0, the cells' real sensors), with what was seen; strict: a fix shows
KNOWN_FAILING: dict[tuple[str, str], str] = {}   # none today
FAST = {"rmv_loc_pin"}           # runs in the default suite on both cells (~12 s of CPU each)


def _cases():
    for program in EXAMPLES:
        for cell in sorted(CELLS):
            quick = (program.stem in FAST or program.stem in NOT_SIMULATED.get(cell, {})
                     or program.stem in REFUSED_AT_CHECK.get(cell, {}))
            marks = [] if quick else [pytest.mark.slow]
            if (program.stem, cell) in KNOWN_FAILING:
                marks.append(pytest.mark.xfail(strict=True, reason=KNOWN_FAILING[program.stem, cell]))
            yield pytest.param(program, cell, id=f"{program.stem}-{cell}", marks=marks)


def _cell_args(cell: str) -> list[str]:
    return [] if CELLS[cell] is None else ["--cell", CELLS[cell]]


@pytest.mark.parametrize("program, cell", list(_cases()))
def test_every_example_runs_or_is_refused_before_moving(program, cell, tmp_path, capsys):
    code, out, err = run_cli(["run", str(program), *_cell_args(cell), "--trace", str(tmp_path / "t.jsonl")], capsys)
    refused = REFUSED_AT_CHECK.get(cell, {}).get(program.stem)
    verb = NOT_SIMULATED.get(cell, {}).get(program.stem)
    if refused:
        assert code == 2 and refused in err, err
    elif verb:
        assert code == 1 and "nothing was run" in err and f"{verb} is not executable" in err, err
    else:
        assert code == 0, out + err
        assert "ASMFREE" in out and "MATFAIL" not in out and "OBJFAIL" not in out, out


@pytest.mark.parametrize("lines, refusal", UR5E_REFUSED, ids=["beyond_the_range", "below_the_precision"])
def test_a_forcethr_the_sensor_cannot_measure_is_refused_before_moving(lines, refusal, tmp_path, capsys):
    prog = tmp_path / "p.tal"
    prog.write_text(f"CELL {json.dumps(CELLS['ur5e'])}\n{lines}\n")
    code, out, err = run_cli(["run", str(prog), "--trace", str(tmp_path / "t.jsonl")], capsys)
    assert code == 2 and refusal in err and "Traceback" not in err, err
    assert not (tmp_path / "t.jsonl").exists() or "cycle" not in (tmp_path / "t.jsonl").read_text()


@pytest.mark.slow
def test_the_demo_on_the_ur5e_is_the_same_for_the_same_seed(capsys):
    runs = []
    for _ in range(2):
        code, out, err = run_cli(["run", str(ROOT / "programs" / "demo.tal"), *_cell_args("ur5e"),
                                  "--json", "--seed", "3"], capsys)
        assert code == 0, err
        runs.append(strip_wall(json.loads(out)))
    assert runs[0] == runs[1]
    assert [t["robstate"] for t in runs[0]["tasks"]] == ["ASMFREE"] * 6


def test_a_hold_press_may_drive_past_contact_by_the_cells_hold_travel(thesis_cell):
    # was: 1 mm (the location noise) only, and the SIR-1's 15-50 N/mm servo compliance needs up to
    # 2.7 mm for 40 N, so temp_support.tal's crimp stopped at 38.6 N (MATFAIL no_force)
    text = (ROOT / "programs" / "examples" / "temp_support.tal").read_text()
    comp = compile_text(text, str(ROOT / "programs" / "examples" / "temp_support.tal"))
    holds = [p for st in comp.plan.steps for p in st.primitives if type(p) is P.Press and p.why == "hold"]
    assert holds and all(p.distance_mm == pytest.approx(1.0 + thesis_cell.defaults.hold_travel_mm) for p in holds)
    assert thesis_cell.defaults.hold_travel_mm == 2.0
