"""Run one fastening task in the simulated cell from where the part is held above its side.

The whole example programs run with `tal run` in the slow suite; these start the task at its
"position" pose with the part already in the gripper (runtime.fastening_task, as `tal bench` runs
it), so that a test takes seconds."""
from __future__ import annotations

from pathlib import Path

from runtime.cellmodel import load_cell
from runtime.fastening_task import Errors, FasteningRun, run_fastening
from tal.compiler import compile_text

ROOT = Path(__file__).resolve().parent.parent
THESIS = ROOT / "programs" / "cells" / "thesis.toml"


def cell_with(tmp_path: Path, *edits: tuple[str, str]):
    """The thesis cell with text edits (each (old, new), old must occur)."""
    text = THESIS.read_text()
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "cell.toml"
    path.write_text(text)
    return load_cell(str(path))


Run = FasteningRun


def run_task(tmp_path: Path, line: str, parts: list[str], plan_cell=None, run_cell=None, seed: int = 1,
             host: tuple[str, str, float] | None = None, grasp_tilt_deg: float = 0.0, axial_mm: float = 0.0,
             cycle_s: float | None = None) -> Run:
    """Plan `line` on `plan_cell` (the thesis cell), run its mating on a sim of `run_cell` (the same
    unless the real cell differs from the model), from the position pose with the part held.
    `host` = (part, hole side, depth): a part already in a hole (PEG1 for PEG_RETAIN); `axial_mm` the
    part held lower in the fingers than believed (+: its tip lower); `cycle_s` the control cycle
    (default: the sensor's data rate)."""
    plan_cell, step, sides = plan_task(tmp_path, line, plan_cell, host)
    return run_fastening(plan_cell, step, sides, parts, tmp_path / "trace.jsonl",
                         run_cell=run_cell, seed=seed, host=host, cycle_s=cycle_s,
                         errors=Errors(grasp_tilt_deg=grasp_tilt_deg, axial_mm=axial_mm))


def plan_task(tmp_path: Path, line: str, plan_cell=None, host: tuple[str, str, float] | None = None):
    """(the plan's cell, the fastening step of `line`, (held side, assembly side)): what run_task runs."""
    plan_cell = plan_cell or load_cell(str(THESIS))
    text = ("" if host is None else f"SIMP_PEG_IN_HOLE {host[0]} {host[0]}_SIDE1 FIT {host[1]} GUARDED\n") + line + "\n"
    comp = compile_text(text, str(tmp_path / "t.tal"), cell=plan_cell)
    assert comp.ok, comp.report()
    words = line.split()                   # VERB OBJ OBJ_SIDE FIT SIDE ...
    return plan_cell, comp.plan.steps[-1], (words[2], words[4])
