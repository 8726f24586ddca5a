"""The arm's links and fingers are solid: a motion that drives them into anything stops as a
collision naming both, on the sim backend (runtime/sim/gripper.py)."""
import numpy as np
import pytest

from runtime import plan as P
from runtime.cell import SafetyStop
from runtime.executor import MATFAIL, Executor
from runtime.jaws import jaw_width_mm
from runtime.sim.backend import SimBackend
from runtime.sim.cell import SimCell

DOWN = (0.0, 180.0)          # roll, pitch: the hand pointing down


@pytest.fixture()
def backend(thesis_cell):
    sim = SimCell.from_cell(thesis_cell, seed=1, objects=["LOCPIN1", "SUPPORT1"], holes=["BLOCKS_SIDE9"])
    return SimBackend(thesis_cell, sim=sim)


def _flange(backend, w5) -> np.ndarray:
    """The SIR-1's flange pose for (x, y, z, roll, pitch), the arm's own five numbers."""
    from runtime.robots.sir1_robot import sir1_model_of
    m = sir1_model_of(backend.robot)
    return np.asarray(m.fk(m.reach(*w5).joints_deg).matrix)


def _over(backend, xyz):
    backend.move_flange(_flange(backend, (*xyz, *DOWN)), 100.0, 100.0)
    assert backend.sim.arm_contacts() == []


def test_a_finger_driven_onto_a_standing_pin_stops_as_a_collision_naming_both(backend):
    sim = backend.sim
    pin = sim.object_pose("LOCPIN1")[:3, 3]           # LOCPIN1 stands 10 mm out of BLOCKS_SIDE9
    top = pin[2] + 12.5
    # the open fingers close along the gripper's y: a finger's middle is over the pin
    reach = sim.gripper.open_half_mm + 4.0
    wrist = sim.hand_pose()
    _over(backend, (pin[0], pin[1] + reach, top + 70.0))
    y_g = sim.hand_pose()[:3, 1]
    if abs(y_g[1]) < 0.9:                             # the jaws' axis is not along base y here
        pytest.fail(f"the gripper's y axis is {y_g}: the test's aim assumes base y")
    with pytest.raises(SafetyStop) as stop:
        backend.move_flange(_flange(backend, (pin[0], pin[1] + reach, top + 45.0, *DOWN)), 20.0, 100.0)
    assert stop.value.kind == "collision"
    assert "finger" in stop.value.detail and "LOCPIN1" in stop.value.detail, stop.value.detail
    # stopped at the touch: the pin is neither pushed over nor the sensor loaded
    assert np.linalg.norm(sim.object_pose("LOCPIN1")[:3, 3] - pin) < 0.1
    assert wrist is not None


def test_the_hand_driven_into_the_conveyor_stops_though_the_sensor_feels_nothing(backend, thesis_cell):
    # the conveyor is not on the FS6-120A: before the arm was solid this motion "succeeded"
    c = thesis_cell.T_C_B.matrix()[:3, 3]
    _over(backend, (c[0], c[1], c[2] + 100.0))
    with pytest.raises(SafetyStop) as stop:
        backend.move_flange(_flange(backend, (c[0], c[1], c[2] + 40.0, *DOWN)), 50.0, 100.0)
    assert stop.value.kind == "collision" and "conveyor" in stop.value.detail, stop.value.detail
    assert float(np.linalg.norm(backend.wrench()[:3])) < 1.0


def test_a_plan_driving_the_forearm_into_a_standing_part_ends_matfail_collision(backend, thesis_cell):
    sim = backend.sim
    # SUPPORT1 (100 mm tall) stands on the block's top, under the forearm's sweep to the far edge
    from runtime.sim.cell import _to_m
    from runtime import geometry as G
    so = sim.sim_object("SUPPORT1")
    block_top = thesis_cell.object_in_base("BLOCKS")[2, 3] + 25.0
    sim.place(so, _to_m(G.translate(370.0, 0.0, block_top + 50.0 + 0.01)))
    sim.advance(0.2)
    steps = [P.Step(line=1, source="sweep", primitives=(
        P.MoveFree(line=1, pose=(380.0, -120.0, -135.0, 180.0, 0.0, 180.0), speed_mm_s=100.0, why="transfer"),
        P.MoveFree(line=1, pose=(420.0, 0.0, -135.0, 180.0, 0.0, 180.0), speed_mm_s=100.0, why="position"),
    ))]
    ex = Executor(thesis_cell, backend)
    r = ex.run_step(steps[0])
    assert r.robstate == MATFAIL and r.failure == "collision", r.detail
    assert "the forearm touched SUPPORT1" in r.detail, r.detail
    # it stopped at the touch, short of the goal: the part still stands
    assert sim.object_pose("SUPPORT1")[2, 2] > 0.999


def test_the_fingers_close_on_the_width_the_plan_grasps_and_open_past_the_widest_part(thesis_cell):
    sim = SimCell.from_cell(thesis_cell, seed=2, objects=["FORK"], holes=[])
    widest = max(jaw_width_mm(o) for o in thesis_cell.objects.values() if o.location.kind != "fixed")
    assert sim.gripper.open_half_mm == pytest.approx(widest / 2 + 3.0)
    sim.gripper.close_on(thesis_cell.objects["FORK"])
    pos = sim.model.body_pos[sim.gripper.bodies]
    # inner faces at ±7 mm: the FORK is 14 mm across the jaws (its y), the fingers 8 mm thick
    assert np.abs(pos[:, 1]) * 1000.0 == pytest.approx([7.0 + 4.0] * 2)
    assert jaw_width_mm(thesis_cell.objects["FORK"]) == pytest.approx(14.0)
