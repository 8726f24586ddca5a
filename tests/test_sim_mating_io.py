"""SimMatingIO keeps the conventions of runtime/control/io.py."""
import math

import numpy as np
import pytest

from runtime import geometry as G
from runtime.control.io import MatingIO
from runtime.sim import SimCell, scenes

HOLE = "BLOCKS_SIDE4"


@pytest.fixture()
def io(thesis_cell):
    sim = SimCell.from_cell(thesis_cell, seed=7, objects=["PEG3"], holes=[HOLE])
    return scenes.peg_over_hole(sim, "PEG3_SIDE1", HOLE, height_mm=5.0)


def true_tip(io):
    """The peg frame {P} in {H} where the peg really is (mm)."""
    return G.inverse(io.T_H_B) @ io.sim.side_pose(io.peg_side)


def test_it_is_a_mating_io(io):
    assert isinstance(io, MatingIO)
    assert io.cycle_s == pytest.approx(1 / 240)


def test_moves_go_along_the_hole_axes(io):
    start = true_tip(io)[:3, 3]
    d0 = io.depth_mm()
    for _ in range(10):
        io.move(0.1, -0.2, -0.2)
    io.sim.advance(0.2)
    moved = true_tip(io)[:3, 3] - start
    assert moved[0] == pytest.approx(1.0, abs=0.05)
    assert moved[2] == pytest.approx(-2.0, abs=0.05)
    # y of {H} is across the arm: the base joint's play (±0.1° at 350 mm) may
    # swallow up to 1.2 mm of it, and the robot's own depth does not see it
    play = 2 * math.radians(0.1) * 350.0
    assert -2.0 - 0.05 <= moved[1] <= -2.0 + play + 0.05
    assert io.depth_mm() - d0 == pytest.approx(2.0, abs=0.02)


def test_time_advances_one_cycle_per_move(io):
    t0 = io.time_s()
    for _ in range(240):
        io.move(0, 0, 0)
    assert io.time_s() - t0 == pytest.approx(1.0, abs=io.sim.timestep)


def test_tilts_follow_the_documented_signs(io):
    axis = lambda: -true_tip(io)[:3, 2]                 # the peg axis, from the tip up
    for _ in range(10):
        io.move(0, 0, 0, dry_deg=0.2)                   # +y turns the axis from +z to +x
    io.sim.advance(0.2)
    a = axis()
    assert math.degrees(math.atan2(a[0], a[2])) == pytest.approx(2.0, abs=0.1)
    assert io.unreachable_deg < 1e-6
    # about x of {H} the hand would leave the arm's vertical plane: a 5-axis arm cannot
    io.move(0, 0, 0, drx_deg=1.0)
    assert io.unreachable_deg == pytest.approx(1.0, abs=0.05)


def test_pressing_on_the_top_face_reads_fz_negative_about_the_tip(thesis_cell):
    # held rigidly: in the pads the pressed peg tips onto its rim, which moves the
    # contact off the tip (and nearer the sensor's axis) - not what is tested here
    import dataclasses
    sim = SimCell.from_cell(dataclasses.replace(thesis_cell, gripper=None), seed=7, objects=["PEG3"], holes=[HOLE])
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", HOLE, height_mm=0.5, offset_mm=(3.0, 0.0))
    while io.wrench()[2] > -8.0:
        io.move(0, 0, -0.02)
    io.move(0, 0, 0)
    w = io.wrench()
    assert w[2] == pytest.approx(-sim.contact_force_n(), abs=0.3)
    # the contact is at the tip, so about the tip the moments are small, while
    # about the sensor's origin they are not (the hole is 20 mm off its axis)
    assert np.abs(w[3:5]).max() < 0.05
    assert np.abs(sim.sensor.reading()[3:5] + np.cross(sim.sensor.frame_point_m, sim.sensor.reading()[:3])[:2]).max() > 0.1


def test_step_quantised_moves_whole_motor_steps(thesis_cell):
    sim = SimCell.from_cell(thesis_cell, seed=7, objects=["PEG3"], holes=[HOLE])
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", HOLE, height_mm=5.0, step_quantised=True)
    io.move(0, 0, -0.3)
    steps = sim.sir1.steps_exact(sim.joint_targets_deg())
    assert np.allclose(steps, np.round(steps), atol=1e-6)


def test_grasp_errors_tilt_and_shift_the_peg_unknown_to_the_robot(thesis_cell):
    sim = SimCell.from_cell(thesis_cell, seed=7, objects=["PEG3"], holes=[HOLE])
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", HOLE, height_mm=5.0,
                              grasp_error_mm=(0.3, 0.0, 0.0), grasp_tilt_deg=(0.5, 0.0))
    tip = true_tip(io)
    believed = io.tip_in_hole()
    assert np.linalg.norm(tip[:2, 3] - believed[:2, 3]) == pytest.approx(0.3, abs=0.02)
    axis = -tip[:3, 2]
    assert math.degrees(math.acos(axis[2])) == pytest.approx(0.5, abs=0.02)
    assert io.depth_mm() == pytest.approx(-5.0, abs=0.01)
