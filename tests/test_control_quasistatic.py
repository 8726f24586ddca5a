"""The quasi-static peg-in-hole fake: signs, chamfer guidance, wall contact and
Whitney's wedging, the things the strategy tests rely on."""
import math

import numpy as np
import pytest

from runtime.control.quasistatic import ArmCompliance, HoleGeometry, QuasiStaticPegHole

V = 0.05                  # mm per cycle (12 mm/s at 240 Hz)


def push(io, mm, step=V):
    for _ in range(int(round(mm / step))):
        io.move(0.0, 0.0, -step)


def test_free_motion_has_no_force_and_follows_the_command():
    io = QuasiStaticPegHole(start_height_mm=2.0)
    push(io, 1.5)
    assert np.all(io.wrench() == 0.0)
    assert io.true_depth_mm() == pytest.approx(io.depth_mm())
    assert io.time_s() == pytest.approx(30 / 240)


def test_aligned_peg_slides_in_without_load():
    io = QuasiStaticPegHole()
    push(io, 6.0)
    assert io.true_depth_mm() == pytest.approx(5.0, abs=1e-3)
    assert np.max(np.abs(io.wrench())) <= 0.1


def test_chamfer_guides_an_offset_peg_into_the_bore():
    io = QuasiStaticPegHole(offset_mm=(0.5, 0.0))
    seen_fx = []
    for _ in range(int(4.0 / V)):
        io.move(0, 0, -V)
        seen_fx.append(io.wrench()[0])
    # On the chamfer the peg pushes the hole outwards (+x): Fx > 0, and the
    # chamfer moves it towards the axis against the arm's spring.
    assert max(seen_fx) > 0.5
    x, _, _, _, _ = io.true_pose()
    assert 0.0 < x < (io.R - io.r) + 1e-3          # against the +x wall, in the bore
    assert io.true_depth_mm() > 2.5
    # what is left is the arm spring pulling it back towards its target
    assert io.wrench()[0] == pytest.approx(5.0 * (0.5 - x), abs=0.15)


def test_pressing_into_the_wall_reads_along_the_motion():
    io = QuasiStaticPegHole()
    push(io, 6.0)
    for _ in range(10):
        io.move(0.01, 0, 0)
    fx = io.wrench()[0]
    clearance = io.R - io.r
    assert fx == pytest.approx(5.0 * (0.1 - clearance), abs=0.1)


def test_turning_in_the_bore_reads_a_moment_of_the_same_sign():
    io = QuasiStaticPegHole()
    push(io, 11.0)                                # 10 mm in
    for _ in range(10):
        io.move(0, 0, 0, 0.0, 0.1)                # +1° about y
    w = io.wrench()
    assert w[4] > 0.05                            # the hole is turned about +y too
    for _ in range(20):
        io.move(0, 0, 0, 0.0, -0.1)               # -1° net
    assert io.wrench()[4] < -0.05


def test_tilted_peg_wedges_when_pushed_straight():
    # 2° tilt > C/μ (0.15° here): two-point contact near the entrance; pushing
    # on builds Fz with small lateral forces and little progress (§5.2).
    io = QuasiStaticPegHole(tilt_deg=(0.0, 2.0))
    push(io, 6.0)                                 # commanded 5 mm into the hole
    w = io.wrench()
    assert -w[2] > 40.0
    assert math.hypot(w[0], w[1]) < 0.1 * -w[2]
    assert io.true_depth_mm() < 0.75 * io.depth_mm()


def test_peg_beside_the_chamfer_stands_on_the_face_on_its_rim():
    io = QuasiStaticPegHole(offset_mm=(1.3, 0.0))
    push(io, 1.1)                                 # 0.1 mm "into" the face
    w = io.wrench()
    assert -w[2] == pytest.approx(20.0 * 0.1, rel=0.25)   # the arm's axial spring
    # The push sits on the rim's arc over the face, about r off the tip (the
    # eccentric load tips the peg a little, so the arc's ends carry it).
    lever_mm = 1000 * math.hypot(w[3], w[4]) / -w[2]
    assert 0.6 * io.r < lever_mm < 1.05 * io.r
    assert w[4] > 0                               # rim at +x carries the push
    assert io.true_depth_mm() < 0.01


def test_arm_and_geometry_are_parameters():
    g = HoleGeometry(hole_d_mm=10.05, peg_d_mm=10.0, chamfer_w_mm=0.5, chamfer_h_mm=0.5)
    io = QuasiStaticPegHole(g, ArmCompliance(axial_n_mm=50.0), offset_mm=(2.0, 0.0))
    push(io, 1.1)
    assert -io.wrench()[2] == pytest.approx(50.0 * 0.1, rel=0.25)
