"""Is the simulated fit really the thesis's fit? (§5.4.1: D = 25.460 mm,
d = 25.427 mm — C = 0.001, 16.5 µm of radial clearance.)

Each test checks a number against a hand estimate, so a softer contact, a
hole of the wrong size, a chamfer that catches or a sensor with the wrong
sign would fail it."""
import math

import numpy as np
import pytest

from runtime import geometry as G
from runtime.sim import SimCell, scenes
from runtime.sim.cell import MM, _to_m

import mujoco  # noqa: E402  (after runtime.sim, which guards MUJOCO_GL)

HOLE = "BLOCKS_SIDE4"
PEG = "PEG3"                       # d = 25.427 mm
CLEARANCE_UM = (25.460 - 25.427) / 2 * 1000.0
G_ACC = 9.81


@pytest.fixture()
def sim(thesis_cell):
    """The contact physics with the part held rigidly (the cell without its
    [gripper]): in the pads a peg pushed straight down 0.5 mm off the axis turns
    about the fingers and jams (up to 180 N measured: the grasp's compliance
    centre is at the fingers, as Whitney's analysis says), which is the
    grasp's physics, tested in tests/test_sim_compliance.py, not the contact's."""
    import dataclasses
    return SimCell.from_cell(dataclasses.replace(thesis_cell, gripper=None), seed=5,
                             objects=["PEG3", "PEG1"], holes=[HOLE, "BLOCKS_SIDE5"])


def place_free(sim, name, T_mm):
    so = sim.sim_object(name)
    sim.place(so, _to_m(T_mm))
    mujoco.mj_forward(sim.model, sim.data)
    return so


def test_every_model_loads_and_steps_without_warnings(thesis_cell):
    """The whole cell, every presented part on the conveyor, a grasp, a release."""
    sim = SimCell.from_cell(thesis_cell, seed=1)
    assert sim.warnings() == {}
    for name, o in thesis_cell.objects.items():
        if o.location.kind == "presented":
            sim.present(name)
            sim.advance(0.05)
            assert sim.warnings() == {}, name
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", HOLE, height_mm=2.0)
    io.move(0, 0, -1.0)
    sim.release()
    sim.advance(0.2)
    assert sim.warnings() == {}
    assert np.isfinite(sim.data.qpos).all()


def test_peg_resting_on_the_block_reads_its_weight(sim, thesis_cell):
    """Fz = −m·g after RB; the moment about the sensor is r × F."""
    face = thesis_cell.side_in_base("BLOCKS_SIDE1")
    sim.reset_bias()
    place_free(sim, PEG, face @ G.translate(0, 0, 22.5))
    sim.advance(0.3)
    weight = thesis_cell.objects[PEG].mass_kg * G_ACC
    true = sim.true_load() - sim.dead_load()
    assert true[2] == pytest.approx(-weight, rel=0.01)
    assert sim.sensor_wrench()[2] == pytest.approx(round(-weight, 1), abs=1e-9)
    r = (G.inverse(thesis_cell.T_S_B.matrix()) @ face)[:3, 3] * MM
    assert np.allclose(true[3:], np.cross(r, [0, 0, -weight]), atol=2e-3)
    # pushed with F = 10 N: Fz = −(m·g + F)
    so = sim.sim_object(PEG)
    sim.data.xfrc_applied[so.body, 2] = -10.0
    sim.advance(0.2)
    assert (sim.true_load() - sim.dead_load())[2] == pytest.approx(-(weight + 10.0), rel=0.01)
    assert sim.penetration_um() < 3.0
    assert sim.warnings() == {}


def test_radial_clearance_is_the_parts_clearance_in_every_direction(sim, thesis_cell):
    """A peg standing on the hole's floor, pushed sideways with 5 N, stops
    where its side meets the bore: (D − d)/2 = 16.5 µm off the axis plus the
    contact's own sink, the same in every direction, also between facets (16
    facets may add 1.9 % of the clearance, 0.3 µm)."""
    T_H = thesis_cell.side_in_base(HOLE)
    depth = thesis_cell.sides[HOLE].depth_mm
    so = sim.sim_object(PEG)
    offsets = []
    for direction_deg in (0.0, 7.0, 11.25, 29.0, 101.0, 222.5):
        place_free(sim, PEG, T_H @ G.translate(0, 0, -depth + 22.5 + 0.001))
        a = math.radians(direction_deg)
        sim.data.xfrc_applied[so.body, :3] = T_H[:3, :3] @ np.array([math.cos(a), math.sin(a), 0.0]) * 5.0
        sim.advance(0.4)
        p = (G.inverse(T_H) @ sim.object_pose(PEG))[:3, 3]
        heading = math.degrees(math.atan2(p[1], p[0]))
        assert abs((heading - direction_deg + 180) % 360 - 180) < 2.0
        sink = sim.penetration_um()
        assert sink < 2.5
        offsets.append(math.hypot(p[0], p[1]) * 1000.0)
        assert offsets[-1] == pytest.approx(CLEARANCE_UM + sink, abs=0.5)
    assert max(offsets) - min(offsets) < 0.2
    assert sim.warnings() == {}


def test_sliding_contact_penetration_stays_under_5_um(sim):
    """The held peg pressed against the bore wall (about 10 N) and pushed 10 mm
    further in: the deepest penetration stays well inside the 16.5 µm
    clearance."""
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", HOLE, height_mm=-3.0)
    for _ in range(25):                                   # lean 0.5 mm into the wall
        io.move(0.02, 0, 0)
    worst, lateral = 0.0, []
    for _ in range(240):                                  # 10 mm at 10 mm/s
        io.move(0, 0, -10.0 * io.cycle_s)
        worst = max(worst, sim.penetration_um())
        lateral.append(abs(io.wrench()[0]))
    assert np.median(lateral) > 5.0                       # the wall really is loaded
    assert worst <= 5.0
    assert sim.peg_depth_mm("PEG3_SIDE1", HOLE) > 12.0
    assert sim.warnings() == {}


def test_aligned_peg_inserts_20_mm_under_a_small_force(sim):
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", HOLE, height_mm=1.0)
    rows = np.array(scenes.insert_straight(io, 20.0, 10.0, record=True))
    assert sim.peg_depth_mm("PEG3_SIDE1", HOLE) == pytest.approx(20.0, abs=0.05)
    assert np.max(np.abs(rows[:, 3])) <= 0.5                # FS6 Fz never beyond 0.5 N
    assert sim.warnings() == {}


@pytest.mark.parametrize("direction_deg", [0.0, 90.0, 135.0, 200.0, 290.0])
def test_chamfer_guides_an_offset_peg_without_catching(sim, thesis_cell, direction_deg):
    """Half a millimetre off the axis, inside the 1 mm chamfer, pushed straight
    down by the stiff arm: the peg rides over the chamfer into the bore from
    any direction. The force peaks on the chamfer (the arm must be bent 0.5 mm
    sideways, and pushing down also pushes it sideways); once the tip is past
    the chamfer only the bore's friction is left — a facet edge that caught
    would show as a second peak."""
    c = thesis_cell.sides[HOLE].chamfer_mm
    a = math.radians(direction_deg)
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", HOLE, height_mm=1.0,
                              offset_mm=(0.5 * math.cos(a), 0.5 * math.sin(a)))
    rows = np.array(scenes.insert_straight(io, 10.0, 10.0, record=True))
    assert sim.peg_depth_mm("PEG3_SIDE1", HOLE) > 9.5
    true_depth, fz = rows[:, 2], np.abs(rows[:, 3])
    assert fz.max() < 100.0
    assert true_depth[np.argmax(fz)] < c + 0.1
    assert fz[true_depth > c + 0.5].max() < 15.0
    assert sim.warnings() == {}


@pytest.mark.parametrize("offset", [(2.0, 0.0), (0.0, 2.0)])
def test_peg_two_mm_off_the_axis_does_not_drop_in(sim, offset):
    """2 mm off, beyond the 1 mm chamfer: the tip lands on the top face and
    stays there while the arm presses down with 8 N (y, across the arm, has
    the base joint's play too)."""
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", HOLE, height_mm=1.0, offset_mm=offset)
    for _ in range(400):
        io.move(0, 0, -0.02)
        if io.wrench()[2] <= -8.0:
            break
    assert io.wrench()[2] <= -8.0
    sim.advance(0.2)
    assert sim.peg_depth_mm("PEG3_SIDE1", HOLE) < 0.01
    assert sim.warnings() == {}


def test_chamfer_surface_is_a_45_degree_cone(sim, thesis_cell):
    """Rays down onto the hole's mouth see the bore, the 45° chamfer and the
    top face at the heights the side's numbers give (1 mm chamfer)."""
    side = thesis_cell.sides[HOLE]
    R, c = side.diameter_mm / 2, side.chamfer_mm
    T_H = _to_m(thesis_cell.side_in_base(HOLE))
    m, d = sim.model, sim.data
    so = place_free(sim, PEG, thesis_cell.side_in_base(HOLE) @ G.translate(3.0, 0, 30.0))
    sim.turn_holes()
    mujoco.mj_forward(m, d)
    gid = np.zeros(1, np.int32)
    for r in np.arange(R + 0.05, R + c + 1.0, 0.1):
        start = T_H @ np.array([r * MM, 0, 0.005, 1.0])
        dist = mujoco.mj_ray(m, d, start[:3], -T_H[:3, 2], None, 1, so.body, gid)
        z_mm = (0.005 - dist) / MM
        want = 0.0 if r >= R + c else -(c - (r - R))
        assert z_mm == pytest.approx(want, abs=1e-3), r
