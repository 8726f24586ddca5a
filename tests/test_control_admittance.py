"""The admittance strategy's control laws against scripted cells."""
import math

import numpy as np
import pytest

from runtime.control import get_strategy
from runtime.control.admittance import AdmittanceGains, AdmittanceInsert
from runtime.control.params import InsertParams
from runtime.control.scripted import ScriptedIO

P = InsertParams(depth_mm=5.0, speed_mm_s=10.0, timeout_s=20.0, strategy="admittance")
F_D = AdmittanceGains().push_ratio * P.fz_th1_n     # the push it tracks


def run(script, params=P, gains=AdmittanceGains(), **io_kw):
    io = ScriptedIO(script, **io_kw)
    samples = []
    r = AdmittanceInsert(gains).run(io, params, samples.append)
    return io, r, samples


def floor(k_n_mm, at_mm, extra=(0, 0, 0, 0, 0)):
    """An unyielding floor at depth `at_mm` behind a spring of k N/mm."""
    def script(io):
        push = k_n_mm * max(0.0, io.depth_mm() - at_mm)
        if push == 0.0:
            return np.zeros(6)
        return np.array([extra[0], extra[1], -push, extra[3], extra[4], 0.0])
    return script


def test_free_insertion_at_the_plan_speed():
    io, r, _ = run(lambda io: np.zeros(6))
    assert r.ok and r.depth_mm == pytest.approx(5.0)
    dz = -np.array(io.moves)[:, 2]
    assert np.max(dz) <= 10.0 / 240 + 1e-12
    assert [s.name for s in r.phases] == ["approach"]


@pytest.mark.parametrize("k", [15.0, 50.0, 100.0])
def test_axial_push_settles_on_the_set_force_without_ringing(k):
    io, r, samples = run(floor(k, 3.0), InsertParams(depth_mm=5, timeout_s=0.25 + 4 / 10))
    pushes = np.array([-s.wrench[2] for s in samples if s.phase == "compliant_insertion"])
    settled = pushes[len(pushes) // 2:]
    assert abs(np.mean(settled) - F_D) < 0.5
    assert np.ptp(settled) < 1.0                     # no limit cycle
    assert np.max(pushes) < F_D + 0.5 * k * 10 / 240 + 1.0   # overshoot: about a cycle's travel


def test_an_unyielding_wedge_ends_in_wedge_after_the_reliefs():
    io, r, samples = run(floor(30.0, 3.0))
    assert r.failure == "wedge"
    assert r.corrections.wedge_recovery == AdmittanceGains().max_reliefs
    assert r.peak_force_n < 2 * F_D                  # it never forces its way
    # each relief backs off (moves up) with the push relieved
    assert any(s.phase == "wedge_recovery" for s in samples)
    assert r.time_s < P.timeout_s


def test_a_stuck_peg_with_lateral_load_is_a_jam():
    io, r, _ = run(floor(30.0, 3.0, extra=(3.0, 0, 0, 0, 0)))
    assert r.failure == "jam"


def test_lateral_force_moves_the_peg_along_the_force_on_it():
    # Reading +Fx: the peg pushes the hole towards +x, so it is moved towards -x.
    def script(io):
        if io.depth_mm() < 2.0:
            return np.zeros(6)
        return np.array([2.0 if io.pose[0] > -0.5 else 0.0, -2.0 if io.pose[1] < 0.5 else 0.0,
                         -3.0, 0, 0, 0])
    io, r, _ = run(script)
    assert r.ok
    # it stops where the force goes, give or take the low-pass filter's lag:
    # 1/filter_weight cycles of its 2 N step
    g = AdmittanceGains()
    lag = 2.0 * g.loop_gain / g.k_lateral_max_n_mm / g.filter_weight
    assert -0.5 - lag <= io.pose[0] <= -0.5 + 0.03
    assert 0.5 - 0.03 <= io.pose[1] <= 0.5 + lag
    dxy = np.abs(np.array(io.moves)[:, :2])
    assert np.max(dxy) <= AdmittanceGains().lateral_speed_mm_s / 240 + 1e-12


def test_moment_in_the_bore_turns_the_peg_along_the_moment_on_it():
    # Reading +My (peg pushes the hole about +y) -> turn about -y, until it stops.
    def script(io):
        if io.depth_mm() < 3.0:
            return np.zeros(6)
        return np.array([0, 0, -3.0, -0.05 if io.pose[3] < 0.5 else 0.0,
                         0.05 if io.pose[4] > -0.5 else 0.0, 0])
    io, r, _ = run(script)
    assert r.ok
    # it stops where the moment goes away (plus the low-pass filter's lag)
    assert io.pose[4] == pytest.approx(-0.5, abs=0.06)
    assert io.pose[3] == pytest.approx(0.5, abs=0.06)
    assert np.max(np.abs(np.array(io.moves)[:, 3:])) <= AdmittanceGains().tilt_speed_deg_s / 240 + 1e-12


def test_tilt_alignment_is_bounded():
    g = AdmittanceGains()
    script = lambda io: (np.array([0, 0, -3.0, 0, 0.05, 0]) if io.depth_mm() >= 3.0
                         else np.zeros(6))
    io, r, _ = run(script, InsertParams(depth_mm=5, timeout_s=3.0))
    assert np.min(np.cumsum(np.array(io.moves)[:, 4])) >= -g.max_tilt_deg - 1e-9


def test_rim_on_the_chamfer_is_not_mistaken_for_tilt():
    # At the entrance the push sits on the rim (lever r): the moment about the
    # tip is r × F and carries no tilt information, so the peg must not turn.
    # A 1 mm 45° chamfer, the peg 0.6 mm off towards +x.
    r_mm = P.peg_d_mm / 2
    def script(io):
        e = 0.6 + io.pose[0]                       # offset left
        push = 20.0 * max(0.0, io.depth_mm() - (1.0 - e)) if e > 0 else 0.0
        if push == 0.0:
            return np.zeros(6)
        # the chamfer pushes the peg towards -x; the rim at +x carries the push
        return np.array([push / 3, 0.0, -push, 0.0, r_mm * push / 1000.0, 0.0])
    io, r, _ = run(script)
    assert r.ok
    assert np.max(np.abs(np.array(io.moves)[:, 3:])) < 1e-9
    assert io.pose[0] <= -0.6 + 1e-9                  # it followed the chamfer instead


def test_peg_on_the_face_searches_towards_the_hole():
    # The rim rests on the top face at +x (moment from r × F); the chamfer
    # begins 1.2 mm towards -x.
    r_mm = P.peg_d_mm / 2
    def script(io):
        if io.pose[0] <= -1.2:
            return np.zeros(6)                         # over the hole: free
        push = 20.0 * max(0.0, io.depth_mm())
        return np.array([0, 0, -push, 0, r_mm * push / 1000.0, 0]) if push else np.zeros(6)
    io, r, samples = run(script)
    assert r.ok
    assert r.corrections.search == 1
    assert io.pose[0] <= -1.2 and abs(io.pose[1]) < 0.05     # straight there
    assert "search" in [s.name for s in r.phases]
    searching = [s for s in samples if s.phase == "search"]
    assert max(-s.wrench[2] for s in searching) < F_D        # a light push while sliding


def test_no_hole_anywhere_is_lost_hole():
    def script(io):
        push = 20.0 * max(0.0, io.depth_mm())
        return np.array([0, 0, -push, 0, 0.002 * push, 0]) if push else np.zeros(6)
    io, r, _ = run(script, InsertParams(depth_mm=5, timeout_s=60))
    assert r.failure == "lost_hole"
    xy = np.cumsum(np.array(io.moves)[:, :2], axis=0)
    assert np.max(np.hypot(xy[:, 0], xy[:, 1])) <= AdmittanceGains().search_radius_mm + 0.05


def test_search_leg_stops_when_blocked():
    # Lateral force beyond search_block_n stops a leg instead of pushing on.
    r_mm = P.peg_d_mm / 2
    def script(io):
        push = 20.0 * max(0.0, io.depth_mm())
        if not push:
            return np.zeros(6)
        fx = 10.0 * max(0.0, -0.3 - io.pose[0])         # a wall at x = -0.3
        return np.array([-fx, 0, -push, 0, r_mm * push / 1000.0, 0])
    io, r, samples = run(script, InsertParams(depth_mm=5, timeout_s=60))
    assert r.failure == "lost_hole"
    assert max(np.hypot(s.wrench[0], s.wrench[1]) for s in samples) < 4.5


def test_registry_default():
    assert isinstance(get_strategy("admittance"), AdmittanceInsert)
    assert isinstance(get_strategy("auto"), AdmittanceInsert)


def test_search_goes_on_round_a_wall_that_blocked_its_first_leg():
    # The moment points the first leg at a wall (x = -0.3); the hole is 1.2 mm
    # towards +y.  The leg gives up against the wall, the spiral finds it.
    r_mm = P.peg_d_mm / 2
    def script(io):
        if io.pose[1] >= 1.2:
            return np.zeros(6)
        push = 20.0 * max(0.0, io.depth_mm())
        if not push:
            return np.zeros(6)
        fx = 10.0 * max(0.0, -0.3 - io.pose[0])
        return np.array([-fx, 0, -push, 0, r_mm * push / 1000.0, 0])
    io, r, samples = run(script, InsertParams(depth_mm=5, timeout_s=60))
    assert r.ok and r.corrections.search == 1
    assert io.pose[1] >= 1.2
    assert max(np.hypot(s.wrench[0], s.wrench[1]) for s in samples) < 4.5


class FiveAxisIO(ScriptedIO):
    """A scripted cell whose arm cannot turn the part about {H} x, the part
    pivoting in the fingers 32.5 mm above its tip (what SimMatingIO says)."""
    turns_about = ("y",)
    grip_lever_mm = 32.5


def test_a_moment_about_the_axis_the_arm_cannot_turn_shifts_the_hand_to_pivot_the_part():
    # Reading -Mx (the peg pushes the hole about -x): the moment on the peg is +x,
    # and turning it +dθ about x means shifting the hand by -L·dθ along y.
    def script(io):
        if io.depth_mm() < 3.0:
            return np.zeros(6)
        return np.array([0.4, 0, -3.0, -0.05 if io.pose[1] > -0.3 else 0.0, 0, 0])
    io = FiveAxisIO(script)
    r = AdmittanceInsert().run(io, P)
    assert r.ok
    # it stops where the moment went, past it by the low-passed moment's decay
    # below the deadband at the speed cap across the axis
    g = AdmittanceGains()
    lag = math.log(g.moment_deadband_nm / 0.05) / math.log(1 - g.filter_weight) * g.lateral_speed_mm_s / 240
    assert -0.3 - lag - 0.01 <= io.pose[1] <= -0.3
    assert io.pose[0] < 0.0                                # the lateral loop ran beside it
    dxy = np.hypot(*np.array(io.moves)[:, :2].T)
    assert dxy.max() <= g.lateral_speed_mm_s / 240 + 1e-12       # the shift keeps to SPEED
    io6 = ScriptedIO(script)                               # a six-axis arm turns, it does not shift
    assert AdmittanceInsert().run(io6, P).ok and abs(io6.pose[1]) < 1e-9 and io6.pose[3] > 0.1


@pytest.mark.parametrize("moment_nm, speed_share", [(0.006, 1.0), (0.01 + 0.1, 0.5)])
def test_the_descent_slows_for_the_moment_above_the_sensors_floor_only(moment_nm, speed_share):
    """A light push in the bore with the moment the sensor reads with nothing to align (its
    noise and drift at the tip, under moment_floor_nm) descends at SPEED; a moment of
    moment_ref_nm above the floor halves the descent."""
    def bore(io):
        if io.depth_mm() < 1.0:
            return np.zeros(6)
        return np.array([0.0, 0.0, -1.5, moment_nm, 0.0, 0.0])
    io, r, samples = run(bore)
    assert r.ok
    phases = [s.phase for s in samples]
    dz = -np.array(io.moves)[:, 2]
    in_bore = [d for d, ph in zip(dz, phases) if ph == "compliant_insertion"]
    assert len(in_bore) > 50
    assert np.median(in_bore) == pytest.approx(speed_share * P.speed_mm_s / 240, rel=1e-6)
