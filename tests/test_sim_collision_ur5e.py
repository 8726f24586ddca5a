"""The UR5e's links are solid (runtime/robots/ur5e.toml [[shapes]], built by runtime/sim/body_arm.py),
and so are its palm and fingers (the SIR-1's, runtime/sim/gripper.py, on the flange sensor's tool
side): a plan that drives its hand or forearm into the fixture stops as a collision naming both,
with the SIR-1's safety stop (runtime/sim/backend.py); its shapes stand where UR's D-H table and
offsets put them, and the part it holds between its fingers is no collision."""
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


def test_a_plan_driving_the_hand_into_the_block_ends_matfail_collision_naming_both(cell):
    sim = SimCell.from_cell(cell, seed=1, objects=["FORK"], holes=[])
    backend = SimBackend(cell, sim=sim)
    # the fingertips 80 mm above the table beside BLOCKS (y from −50 to 50 mm, from 70 to 120 mm
    # high, on its riser up to 70 mm), then across it. The fingers hang 150 mm below the flange:
    # lower, they would meet the fixture table first (this test drove the wrist 3 into the block
    # at a flange height of 100 mm before the fingers were solid: its fingertips went through the table)
    step = P.Step(line=1, source="sweep", primitives=(
        P.MoveFree(line=1, pose=(-500.0, -200.0, 260.0, 180.0, 0.0, 0.0), speed_mm_s=100.0, why="transfer"),
        P.MoveFree(line=1, pose=(-500.0, -200.0, 230.0, 180.0, 0.0, 0.0), speed_mm_s=100.0, why="position"),
        P.MoveFree(line=1, pose=(-500.0, 0.0, 230.0, 180.0, 0.0, 0.0), speed_mm_s=100.0, why="position"),
    ))
    r = Executor(cell, backend).run_step(step)
    assert r.robstate == MATFAIL and r.failure == "collision", r.detail
    assert r.detail == "the finger a touched BLOCKS during free motion", r.detail
    # it stopped at the touch: the leading finger's outer face (27 + 4 mm off the grip axis, open)
    # at the block's face, far short of the goal
    y = sim.data.xpos[sim.model.body("arm_flange").id][1] * 1000.0
    assert -50.0 - 31.0 - 5.0 < y < -50.0 - 31.0 + 5.0, y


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


def _grip_at(backend, cell, xyz):
    """Move the flange so that the grip frame {G} is at xyz (mm), the hand pointing down."""
    from runtime import geometry as G
    T_G = G.transform(tuple(xyz), G.rot_x(180.0))
    backend.move_flange(T_G @ G.inverse(cell.tool.matrix()), 100.0, 48.0)


def test_the_fingers_are_solid_on_the_sensors_tool_side_and_close_along_the_grip_y(cell):
    from runtime.jaws import jaw_width_mm
    sim = SimCell.from_cell(cell, seed=0, objects=["FORK"], holes=[])
    m = sim.model
    for name in ("palm", "finger_a", "finger_b"):
        assert m.geom(name).contype == [4], name                 # arm shapes: they meet the cell
    # on the flange sensor's tool side (what they touch loads the sensor), massless there: the
    # gripper's 0.3 kg stays on the flange, as the arm always carried it
    assert m.body(m.geom_bodyid[m.geom("palm").id]).name == "ft_tool"
    assert m.body_mass[m.body("ft_tool").id] == 0.0 and m.body_mass[m.body("arm_flange").id] == pytest.approx(0.3)
    # tips at {G}, 150 mm beyond the flange face, from the palm's face 20 mm out
    g = m.geom("finger_a").id
    assert m.geom_size[g][2] * 2000.0 == pytest.approx(130.0)
    widest = max(jaw_width_mm(o) for o in cell.objects.values() if o.location.kind != "fixed")
    assert sim.gripper.open_half_mm == pytest.approx(widest / 2 + 3.0)
    sim.gripper.close_on(cell.objects["FORK"])
    assert np.abs(m.body_pos[sim.gripper.bodies][:, 1]) * 1000.0 == pytest.approx([7.0 + 4.0] * 2)


def test_a_finger_driven_sideways_into_a_standing_pin_stops_as_a_collision_naming_both(cell):
    sim = SimCell.from_cell(cell, seed=1, objects=["LOCPIN1"], holes=["BLOCKS_SIDE9"])
    backend = SimBackend(cell, sim=sim)
    pin = sim.object_pose("LOCPIN1")[:3, 3]          # LOCPIN1 stands 10 mm out of the block's top
    low = pin[2] + 12.5 - 5.0                         # the fingertips 5 mm below the pin's top
    # hand down: {G} y is base −y, so finger b is 27 mm on the −y side of the grip axis (open)
    _grip_at(backend, cell, (pin[0], pin[1] + 60.0, low + 60.0))
    _grip_at(backend, cell, (pin[0], pin[1] + 60.0, low))
    assert sim.arm_contacts() == []
    with pytest.raises(SafetyStop) as stop:
        _grip_at(backend, cell, (pin[0], pin[1], low))
    assert stop.value.kind == "collision"
    assert "the finger b touched LOCPIN1" in stop.value.detail, stop.value.detail
    # stopped at the touch: the pin stands where it stood
    assert np.linalg.norm(sim.object_pose("LOCPIN1")[:3, 3] - pin) < 0.1


def test_the_part_held_between_the_closed_fingers_is_no_collision(cell):
    sim = SimCell.from_cell(cell, seed=1, objects=["LOCPIN1"], holes=["BLOCKS_SIDE9"])
    backend = SimBackend(cell, sim=sim)
    T_G = sim.object_pose("LOCPIN1") @ cell.objects["LOCPIN1"].grasp.matrix()
    _grip_at(backend, cell, T_G[:3, 3] + [0.0, 0.0, 40.0])
    _grip_at(backend, cell, T_G[:3, 3])
    assert sim.grasp("LOCPIN1")
    # the fingers close on its 7.99 mm: their faces on it, and it is not a contact of the arm's
    assert np.abs(sim.model.body_pos[sim.gripper.bodies][:, 1]) * 1000.0 == pytest.approx([7.99 / 2 + 4.0] * 2)
    sim.advance(0.05)
    assert sim.arm_contacts() == []
    _grip_at(backend, cell, T_G[:3, 3] + [0.0, 0.0, 40.0])          # drawn out of its hole, held
    assert sim.arm_contacts() == []
    assert sim.object_pose("LOCPIN1")[2, 3] > T_G[2, 3] + 30.0
