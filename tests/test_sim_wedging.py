"""Whitney's wedging on the MuJoCo cell (thesis §3.1, eq. 3.2): a peg tilted
beyond C/μ (C = 0.001, μ = 0.5: 0.115°) wedges in the bore and stays there on
friction when the gripper lets go; a peg tilted below it slides to the floor.
Every contact on the way stays within 5 µm of penetration.

The wedging tests hold the peg rigidly (the cell without its [gripper]): they
test the contact at a fixed tilt, and the grasp's pivot in the pads lets a
tilted peg turn and go in (tests/test_sim_compliance.py). The two-point test
takes the peg's true tilt at the contact, so it runs on the cell as it is."""
import dataclasses

import pytest

pytest.importorskip("mujoco")

from runtime.sim import scenes  # noqa: E402
from runtime.sim.cell import SimCell  # noqa: E402

PEG, HOLE = "PEG3_SIDE1", "BLOCKS_SIDE4"


@pytest.fixture
def rigid_cell(thesis_cell):
    return dataclasses.replace(thesis_cell, gripper=None)


def push_then_release(cell, tilt_deg, stop_n=20.0):
    sim = SimCell.from_cell(cell, seed=1, objects=["PEG3"], holes=[HOLE])
    io = scenes.peg_over_hole(sim, PEG, HOLE, height_mm=1.0, tilt_deg=(0.0, tilt_deg))
    dz, fz, worst = 5.0 * io.cycle_s, 0.0, 0.0
    while io.depth_mm() < 6.0 and sim.time < 4.0 and fz > -stop_n:
        io.move(0, 0, -dz)
        fz = io.wrench()[2]
        worst = max(worst, sim.penetration_um())
    held = sim.peg_depth_mm(PEG, HOLE)
    sim.release()
    sim.advance(0.5)
    worst = max(worst, sim.penetration_um())
    return held, sim.peg_depth_mm(PEG, HOLE), fz, worst


@pytest.mark.parametrize("tilt", [1.0, 2.0])
def test_a_tilt_above_c_over_mu_wedges_and_holds_after_release(rigid_cell, tilt):
    held, after, fz, worst = push_then_release(rigid_cell, tilt)
    assert fz <= -20.0 and held < 4.0              # stopped by the wedge, not by the depth
    assert after == pytest.approx(held, abs=0.1)   # hangs on friction, the fingers open
    assert worst <= 5.0


def test_a_tilt_below_c_over_mu_slides_to_the_floor_after_release(thesis_cell):
    held, after, fz, worst = push_then_release(thesis_cell, 0.05)
    assert held >= 5.9 and fz > -20.0              # went in freely to 6 mm
    depth = thesis_cell.sides[HOLE].depth_mm
    assert after == pytest.approx(depth, abs=0.1)  # and dropped to the hole's floor
    assert worst <= 5.0


def two_point_contact(cell, tilt_deg):
    """Push the tilted peg slowly until it touches the bore's edge (the
    chamfer's foot) as well as the wall: Whitney's l, measured along the peg
    from its tip corner on the wall to the edge contact, and the predicted
    l = (D - d·cos θ)/sin θ for the peg's true tilt θ at that moment."""
    import math

    from runtime import geometry as G
    sim = SimCell.from_cell(cell, seed=1, objects=["PEG3"], holes=[HOLE])
    io = scenes.peg_over_hole(sim, PEG, HOLE, height_mm=1.0, tilt_deg=(0.0, tilt_deg))
    side = cell.sides[HOLE]
    D, d, c = side.diameter_mm, cell.objects["PEG3"].diameter_mm, side.chamfer_mm
    geoms = set(sim.sim_object("PEG3").geoms)
    T_H = sim.hole_frame_m(HOLE)
    worst = 0.0
    while io.depth_mm() < 14.0:
        io.move(0, 0, -1.0 * io.cycle_s)                 # 1 mm/s: 4 µm a cycle
        worst = max(worst, sim.penetration_um())
        ks = [((T_H[:3, :3].T @ (k.pos - T_H[:3, 3]))[2] * 1000.0, -k.dist * 1000.0)
              for k in sim.data.contact[:sim.data.ncon] if k.geom1 in geoms or k.geom2 in geoms]
        zs = [z for z, _ in ks]
        if zs and max(zs) > -c - 0.05 and min(zs) < max(zs) - 0.5:
            T = G.inverse(cell.side_in_base(HOLE)) @ sim.side_pose(PEG) @ G.FLIP
            a = T[:3, 2]
            th = math.atan2(math.hypot(a[0], a[1]), a[2])
            gap = max(zs) - min(zs)                      # edge contact above the tip corner
            measured = (gap + d * math.sin(th)) / math.cos(th)
            # Both contacts overlap by their penetration, which widens the bore the
            # peg sees by the sum: at 0.2° a 0.2 µm overlap moves l by 0.06 mm, so
            # Whitney's relation is evaluated with the overlap the contacts really have.
            wall = max(p for z, p in ks if z == min(zs))
            edge = max(p for z, p in ks if z == max(zs))
            seen = D + max(wall, 0.0) + max(edge, 0.0)
            return measured, (seen - d * math.cos(th)) / math.sin(th), math.sin(th), worst
    raise AssertionError("no two-point contact within 14 mm")


@pytest.mark.parametrize("tilt", [0.2, 1.0])
def test_two_point_contact_starts_at_whitneys_depth(thesis_cell, tilt):
    measured, whitney, sin_th, worst = two_point_contact(thesis_cell, tilt)
    # l is (D - d·cos θ)/sin θ: at 0.2° it magnifies a clearance error 286 times, and the
    # last 0.1-0.2 µm differ between CPUs. Asked of the quantity the contact resolves: the
    # bore the measured l implies is the real one within 0.5 µm (1.5 % of the 33 µm clearance;
    # measured here 0.13-0.15 µm at 0.2-1°, after the contacts' own overlap is counted).
    assert abs(measured - whitney) * sin_th <= 0.5e-3
    assert worst <= 5.0
