"""The simulated cell's interface: presenting, grasping, the sensor in place."""
import numpy as np
import pytest

from runtime import geometry as G
from runtime.sim import SimCell, SimError, scenes
from runtime.sim.cell import SCATTER_MM, _to_m

import mujoco  # noqa: E402  (after runtime.sim, which guards MUJOCO_GL)


@pytest.fixture()
def sim(thesis_cell):
    return SimCell.from_cell(thesis_cell, seed=11, objects=["PEG3", "SUPPORT1"], holes=["BLOCKS_SIDE4"])


def test_presented_part_lands_near_its_pose_and_vision_is_within_its_noise(sim, thesis_cell):
    nominal = thesis_cell.object_in_base("PEG3")
    seen = sim.present("PEG3")
    true = sim.object_pose("PEG3")
    assert np.linalg.norm(true[:2, 3] - nominal[:2, 3]) <= SCATTER_MM + 1e-9
    assert true[2, 3] == pytest.approx(nominal[2, 3], abs=1e-6)
    noise = thesis_cell.objects["PEG3"].location.noise_mm
    assert np.linalg.norm(np.array(seen.xyz_mm[:2]) - true[:2, 3]) <= noise + 1e-9
    sim.advance(0.3)                                    # it stands on the belt
    assert sim.object_pose("PEG3")[2, 3] == pytest.approx(nominal[2, 3], abs=0.01)
    assert sim.warnings() == {}


def test_presentation_is_reproducible_from_the_seed(thesis_cell):
    a = SimCell.from_cell(thesis_cell, seed=3, objects=["PEG3"], holes=["BLOCKS_SIDE4"]).present("PEG3")
    b = SimCell.from_cell(thesis_cell, seed=3, objects=["PEG3"], holes=["BLOCKS_SIDE4"]).present("PEG3")
    c = SimCell.from_cell(thesis_cell, seed=4, objects=["PEG3"], holes=["BLOCKS_SIDE4"]).present("PEG3")
    assert a == b and a != c


def test_fixed_parts_cannot_be_presented_and_unknown_parts_are_refused(sim, thesis_cell):
    with pytest.raises(SimError):
        sim.present("BLOCKS")
    with pytest.raises(SimError):
        SimCell.from_cell(thesis_cell, seed=0, objects=["NOPE"])


def test_grasp_fails_away_from_the_part_and_holds_it_once_closed(sim, thesis_cell):
    seen = sim.present("PEG3")
    assert sim.grasp("PEG3") is False                   # the arm is at home: OBJFAIL
    T_W = seen.matrix() @ thesis_cell.objects["PEG3"].grasp.matrix() @ G.inverse(thesis_cell.tool.matrix())
    above = G.translate(0, 0, 40) @ T_W
    sim.move_joints_deg(sim.sir1.ik_matrix(above), 1.0)
    sim.move_joints_deg(sim.sir1.ik_matrix(T_W), 0.4)
    assert sim.grasp("PEG3") is True
    rel = G.inverse(sim.hand_pose()) @ sim.object_pose("PEG3")
    sim.move_joints_deg(sim.sir1.ik_matrix(above), 0.4)
    assert sim.object_pose("PEG3")[2, 3] == pytest.approx(thesis_cell.object_in_base("PEG3")[2, 3] + 40, abs=0.5)
    assert np.allclose(G.inverse(sim.hand_pose()) @ sim.object_pose("PEG3"), rel, atol=0.01)
    assert sim.held() == "PEG3"
    sim.release()
    sim.advance(0.5)
    assert sim.held() is None
    assert sim.object_pose("PEG3")[2, 3] == pytest.approx(thesis_cell.object_in_base("PEG3")[2, 3], abs=0.05)
    assert sim.warnings() == {}


def test_mujoco_sensor_agrees_with_the_contact_forces_summed_by_hand(sim, thesis_cell):
    """The plate's force/torque sensor = fixture weight + every contact on it."""
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", "BLOCKS_SIDE4", height_mm=1.0, offset_mm=(3.0, 1.0))
    for _ in range(60):
        io.move(0, 0, -0.05)
    mujoco.mj_forward(sim.model, sim.data)
    assert sim.contact_force_n() > 5.0
    assert np.allclose(sim.true_load(), sim.contact_load(), atol=1e-6)


def test_reading_changes_only_at_the_data_rate(sim, thesis_cell):
    face = thesis_cell.side_in_base("BLOCKS_SIDE1")
    so = sim.sim_object("PEG3")
    sim.place(so, _to_m(face @ G.translate(0, 0, 22.5)))
    sim.advance(0.1)
    changes, last, times = 0, None, set()
    for i in range(400):                                # 0.2 s, with a growing push
        sim.data.xfrc_applied[so.body, 2] = -0.1 * i
        sim.step(1)
        w = sim.sensor_wrench()
        times.add(sim.sensor.sample_time_s)
        if last is not None and not np.array_equal(w, last):
            changes += 1
        last = w
    assert len(times) == pytest.approx(0.2 * thesis_cell.sensor.rate_hz, abs=1)
    assert 0 < changes <= len(times)


def test_sensor_wrench_in_the_hole_frame_turns_the_sensor_frame(sim, thesis_cell):
    face = thesis_cell.side_in_base("BLOCKS_SIDE1")
    place = face @ G.translate(0, 0, 22.5)
    sim.place(sim.sim_object("PEG3"), _to_m(place))
    sim.data.xfrc_applied[sim.sim_object("PEG3").body, 0] = 0.5     # +x of {B}, below friction and tipping
    sim.advance(0.3)
    w_s = sim.sensor_wrench()
    w_h = sim.sensor_wrench("BLOCKS_SIDE4")
    R = thesis_cell.T_H_S("BLOCKS_SIDE4")[:3, :3]
    assert np.allclose(w_h[:3], R.T @ w_s[:3], atol=1e-9)
    # {S} is turned 180° about z from {B} (§5.3.1): a push along +x_B reads −x in {S}
    assert w_s[0] == pytest.approx(-0.5, abs=1e-9)


def test_support_standing_on_the_fixture_does_not_load_the_sensor(sim, thesis_cell):
    spot = thesis_cell.side_in_base("FIXTURE_SIDE1")
    sim.reset_bias()
    sim.place(sim.sim_object("SUPPORT1"), _to_m(spot @ G.translate(0, 0, 50.0)))
    sim.advance(0.3)
    assert np.allclose(sim.sensor_wrench(), 0.0)
    assert sim.warnings() == {}


def test_assembled_part_sits_on_its_hole_floor(thesis_cell):
    sim = SimCell.from_cell(thesis_cell, seed=0, objects=["LOCPIN1"], holes=["BLOCKS_SIDE9"])
    assert sim.penetration_um() < 1.0                   # it starts free, not sunk into the floor
    sim.advance(0.3)
    depth = sim.peg_depth_mm("LOCPIN1", "BLOCKS_SIDE9")
    assert depth == pytest.approx(thesis_cell.sides["BLOCKS_SIDE9"].depth_mm, abs=0.02)
    # its weight is on the sensor (zeroed at start, read once it has settled)
    assert sim.true_load()[2] == pytest.approx(-(2.0 + 0.01) * 9.81, abs=0.01)


def test_reset_with_a_seed_repeats_a_trial(sim):
    sim.reset(seed=21)
    a = sim.present("PEG3")
    sim.reset(seed=21)
    assert sim.present("PEG3") == a
