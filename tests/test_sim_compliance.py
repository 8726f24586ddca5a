"""The passive compliance between wrist and part (runtime/sim/compliance.py)
does what its physics says: an RCC shifts the part under a force through its
centre and turns it under a moment, each at the cell model's stiffness; the
part pivots elastically in the pads, then slips and stays turned; and an RCC
lets a peg tilted in the grasp align as it goes in (Whitney: the tilt falls
with depth, no wedge), where a rigidly held one wedges."""
import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("mujoco")

from runtime.sim import compliance, scenes  # noqa: E402
from runtime.sim.cell import SimCell  # noqa: E402

PEG, HOLE = "PEG3_SIDE1", "BLOCKS_SIDE4"


def held_peg(cell, rcc, height_mm=10.0):
    sim = SimCell.from_cell(cell, seed=1, objects=["PEG3"], holes=[HOLE], rcc=rcc)
    io = scenes.peg_over_hole(sim, PEG, HOLE, height_mm=height_mm)
    sim.advance(0.2)
    return sim, io


def part_in_wrist(sim):
    return np.linalg.inv(sim.hand_pose()) @ sim.side_pose(PEG)


def angle_deg(a, b):
    return math.degrees(math.acos(min(1.0, (np.trace(a[:3, :3].T @ b[:3, :3]) - 1.0) / 2.0)))


def load(sim, force_wrist=(0, 0, 0), moment_wrist=(0, 0, 0), at_wrist_m=None, seconds=0.6):
    """Hold a force (through a point given in {W}, m) and a moment, both in {W} axes, on the part."""
    d, body = sim.data, sim.sim_object("PEG3").body
    W = sim.hand_pose()
    f = W[:3, :3] @ np.asarray(force_wrist, float)
    m = W[:3, :3] @ np.asarray(moment_wrist, float)
    if at_wrist_m is not None:
        point = W[:3, :3] @ np.asarray(at_wrist_m) + W[:3, 3] / 1000.0
        m = m + np.cross(point - d.xipos[body], f)
    d.xfrc_applied[body, :3], d.xfrc_applied[body, 3:] = f, m
    sim.advance(seconds)
    out = part_in_wrist(sim)
    d.xfrc_applied[body] = 0.0
    return out


@pytest.fixture
def rcc_only(thesis_cell):
    return dataclasses.replace(thesis_cell, gripper=None)


def test_an_rcc_shifts_the_part_at_its_lateral_stiffness_without_turning_it(rcc_only):
    sim, _ = held_peg(rcc_only, rcc=True)
    k = rcc_only.rcc.lateral_stiffness_n_mm
    centre = sim.compliance.handles.centre_in_wrist_m
    for axis in (0, 1):
        before = part_in_wrist(sim)
        f = np.zeros(3)
        f[axis] = 2.0
        after = load(sim, force_wrist=f, at_wrist_m=centre)
        shift = (after[:3, 3] - before[:3, 3])[axis]
        assert 2.0 / shift == pytest.approx(k, rel=0.10)
        assert angle_deg(before, after) < 0.05          # a force through the centre only shifts
        sim.advance(0.5)


def test_an_rcc_turns_the_part_about_its_centre_at_its_angular_stiffness(rcc_only):
    sim, _ = held_peg(rcc_only, rcc=True)
    k = rcc_only.rcc.angular_stiffness_nm_deg
    c = sim.compliance.handles.centre_in_wrist_m * 1000.0
    for axis in (0, 1):
        before = part_in_wrist(sim)
        mo = np.zeros(3)
        mo[axis] = 0.03
        after = load(sim, moment_wrist=mo)
        assert 0.03 / angle_deg(before, after) == pytest.approx(k, rel=0.10)
        # the centre stays put: the part's point there moves < 20 µm
        p = np.append(np.linalg.inv(before) @ np.append(c, 1.0), 0)[:4]
        moved = (after @ p)[:3] - (before @ p)[:3]
        assert np.linalg.norm(moved) < 0.02
        sim.advance(0.5)


def test_the_part_pivots_elastically_in_the_pads_then_slips_and_stays_turned(thesis_cell):
    # A 40 N grip: its slip moment (0.2 N·m) is one a brief overload turns by degrees, not by
    # tens of them (at the cell's 350 N, 1.5 x 1.75 N·m for 50 ms spins the part 70°).
    import dataclasses
    cell = dataclasses.replace(thesis_cell, gripper=dataclasses.replace(thesis_cell.gripper, grip_force_n=40.0))
    sim, _ = held_peg(cell, rcc=False)
    g = cell.gripper
    slip_x, _ = compliance.slip_moments_nm(g)
    before = part_in_wrist(sim)
    m_small = 0.5 * slip_x
    turned = load(sim, moment_wrist=(m_small, 0, 0))
    assert m_small / angle_deg(before, turned) == pytest.approx(g.pad_stiffness_nm_deg, rel=0.10)
    sim.advance(0.6)
    assert angle_deg(before, part_in_wrist(sim)) < 0.02          # elastic: back when let go
    load(sim, moment_wrist=(1.5 * slip_x, 0, 0), seconds=0.05)    # above the slip moment, briefly
    sim.advance(0.6)
    kept = angle_deg(before, part_in_wrist(sim))
    assert 0.2 < kept < 20.0                                       # slipped: stays turned
    assert kept == pytest.approx(abs(sim.compliance.slipped_deg()["pad_tilt_x"]), abs=0.05)


def push_tilted_in_grasp(cell, rcc, tilt_deg=1.0, depth_mm=14.0, stop_n=20.0):
    sim = SimCell.from_cell(cell, seed=1, objects=["PEG3"], holes=[HOLE], rcc=rcc)
    io = scenes.peg_over_hole(sim, PEG, HOLE, height_mm=1.0, grasp_tilt_deg=(tilt_deg, 0.0))
    rows, fz = [], 0.0
    while io.depth_mm() < depth_mm and sim.time < 8.0 and fz > -stop_n:
        io.move(0, 0, -5.0 * io.cycle_s)
        fz = io.wrench()[2]
        e = scenes.realised_error(io, 1.0)
        rows.append((sim.peg_depth_mm(PEG, HOLE), math.hypot(e["tilt_x_deg"], e["tilt_y_deg"]), fz,
                     sim.penetration_um()))
    return np.array(rows)


def test_an_rcc_lets_a_peg_tilted_in_the_grasp_align_as_it_goes_in(rcc_only):
    rows = push_tilted_in_grasp(rcc_only, rcc=True)
    depth, tilt = rows[:, 0], rows[:, 1]
    assert depth[-1] >= 13.9                                       # no wedge (rigid: 3 mm, below)
    at = [tilt[np.argmax(depth >= z)] for z in (4.0, 8.0, 13.0)]
    assert at[0] > at[1] > at[2]                                   # the tilt falls with depth
    # two-point contact holds the tilt near Whitney's (D - d)/l, l ~ the depth
    D, d = rcc_only.sides[HOLE].diameter_mm, rcc_only.objects["PEG3"].diameter_mm
    assert at[2] == pytest.approx(math.degrees((D - d) / 13.0), rel=0.35)
    assert rows[:, 3].max() <= 5.0


def test_a_rigidly_held_peg_tilted_in_the_grasp_wedges(rcc_only):
    rows = push_tilted_in_grasp(rcc_only, rcc=False)
    assert rows[-1, 2] <= -20.0 and rows[-1, 0] < 4.0


def test_the_mating_io_says_which_turns_the_arm_makes_and_the_grasp_lever(thesis_cell):
    """At BLOCKS_SIDE4 the 5-DOF SIR-1 turns the part about {H} y (its pitch) but not
    about x (the admittance strategy pivots it in the pads instead); PEG3 is
    grasped 32.5 mm above its tip."""
    _, io = held_peg(thesis_cell, rcc=False)
    assert io.turns_about == ("y",)
    assert io.grip_lever_mm == pytest.approx(32.5)
