"""The UR5e's links are solid (runtime/robots/ur5e.toml [[shapes]], built by runtime/sim/body_arm.py):
a plan that drives its wrist or forearm into the fixture stops as a collision naming both, with the
SIR-1's safety stop (runtime/sim/backend.py), and its shapes stand where UR's D-H table and
offsets put them."""
from pathlib import Path

import mujoco
import numpy as np
import pytest

from runtime import plan as P
from runtime.cell import SafetyStop
from runtime.cellmodel import load_cell
from runtime.executor import MATFAIL, Executor
from runtime.sim.backend import SimBackend
from runtime.sim.cell import SimCell

UR5E = Path(__file__).resolve().parent.parent / "programs" / "cells" / "thesis_ur5e.toml"
SHAPES = ("base", "shoulder", "upper_arm", "elbow", "forearm", "wrist_1", "wrist_2", "wrist_3")


@pytest.fixture(scope="module")
def cell():
    return load_cell(UR5E)


def _ends_mm(sim, name: str) -> np.ndarray:
    g = sim.model.geom(name).id
    axis = sim.data.geom_xmat[g].reshape(3, 3)[:, 2] * sim.model.geom_size[g][1]
    c = sim.data.geom_xpos[g]
    return np.array([c - axis, c + axis]) * 1000.0


def test_the_links_stand_where_the_d_h_table_and_urs_offsets_put_them(cell):
    sim = SimCell.from_cell(cell, seed=0, objects=["FORK"], holes=[])
    m, d = sim.model, sim.data
    assert [m.geom(n).contype for n in SHAPES] == [[4]] * len(SHAPES)     # arm shapes: they meet the cell
    d.qpos[sim.arm_qpos_slots()] = np.radians(cell.robot.home_joints_deg)
    mujoco.mj_forward(m, d)
    flange = d.xpos[m.body("arm_flange").id] * 1000.0
    # home: the upper arm up, 138 mm out along the shoulder axis (−y here), the forearm level 7 mm out
    up = _ends_mm(sim, "upper_arm")
    assert sorted(up[:, 2]) == pytest.approx([162.5, 162.5 + 425.0]) and up[:, 1] == pytest.approx([-138.0] * 2)
    fore = _ends_mm(sim, "forearm")
    assert fore[:, 2] == pytest.approx([587.5] * 2) and sorted(fore[:, 0]) == pytest.approx([-392.2, 0.0], abs=1e-6)
    # the wrist 3 housing ends at the flange face, d6 above it the wrist 2 axis
    w3 = _ends_mm(sim, "wrist_3")
    assert min(w3[:, 2]) == pytest.approx(flange[2]) and max(w3[:, 2]) == pytest.approx(flange[2] + 99.6)
    assert sim.arm_contacts() == []
    # stretched out along −x at the shoulder's height, the elbow housing is on BLOCKS (top 120 mm)
    d.qpos[sim.arm_qpos_slots()] = 0.0
    mujoco.mj_forward(m, d)
    assert ("elbow", "BLOCKS") in sim.arm_contacts()


def test_a_plan_driving_the_wrist_into_the_block_ends_matfail_collision_naming_both(cell):
    sim = SimCell.from_cell(cell, seed=1, objects=["FORK"], holes=[])
    backend = SimBackend(cell, sim=sim)
    # the flange 100 mm above the table beside BLOCKS (y from −50 to 50 mm, its top at 120 mm), then
    # across it: the wrist 3 housing (r 45 mm, from the flange up) meets the block's side
    step = P.Step(line=1, source="sweep", primitives=(
        P.MoveFree(line=1, pose=(-500.0, -160.0, 250.0, 180.0, 0.0, 0.0), speed_mm_s=100.0, why="transfer"),
        P.MoveFree(line=1, pose=(-500.0, -160.0, 100.0, 180.0, 0.0, 0.0), speed_mm_s=100.0, why="position"),
        P.MoveFree(line=1, pose=(-500.0, 0.0, 100.0, 180.0, 0.0, 0.0), speed_mm_s=100.0, why="position"),
    ))
    r = Executor(cell, backend).run_step(step)
    assert r.robstate == MATFAIL and r.failure == "collision", r.detail
    assert "the wrist 3 touched BLOCKS" in r.detail, r.detail
    # it stopped at the touch: the wrist housing's edge at the block's face, far short of the goal
    y = sim.data.xpos[sim.model.body("arm_flange").id][1] * 1000.0
    assert -50.0 - 45.0 - 5.0 < y < -50.0 - 45.0 + 5.0, y


def test_the_forearm_lowered_onto_the_block_stops_there_naming_it(cell):
    sim = SimCell.from_cell(cell, seed=1, objects=["FORK"], holes=[])
    backend = SimBackend(cell, sim=sim)
    backend.move_flange(cell.robot.forward(cell.robot.home_joints_deg), 100.0, 48.0)
    # reaching out past the block's far edge, the wrist low: the forearm comes down across BLOCKS
    # (at these joints it touches the block only; the hand is beyond it, 59 mm above the table)
    beyond = cell.robot.forward(np.array([0.0, -35.0, 80.0, -150.0, -90.0, 0.0]))
    with pytest.raises(SafetyStop) as stop:
        backend.move_flange(beyond, 100.0, 48.0)
    assert stop.value.kind == "collision" and "the forearm touched BLOCKS" in stop.value.detail, stop.value.detail
    assert sim.arm_contacts()                        # stopped in the cycle of the touch, not past it
