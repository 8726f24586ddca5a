"""SIR-1 kinematic model: FK against the A-matrices, IK round trips, steps, limits."""
import math
from importlib import resources

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

from runtime.robots.sir1 import (JOINT_NAMES, RobotDataError, Sir1Model, Unreachable,
                                 default_model, dh_matrix, load_sir1)

M = default_model()


def rz(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def ry(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def angle_diff(a, b):
    return abs((a - b + 180.0) % 360.0 - 180.0)


def motor_range(name):
    return M.motors[JOINT_NAMES.index(name)].range_deg


@st.composite
def reachable_joints(draw):
    """Joint vectors inside every limit, elbow up, away from the singularities
    (arm straight or folded, wrist on the base axis or behind it)."""
    t1 = draw(st.floats(*motor_range("BASE")))
    t2 = draw(st.floats(*motor_range("SHOULDER")))
    forearm = draw(st.floats(*motor_range("ELBOW")))        # θ2 + θ3, the four-bar
    t3 = forearm - t2
    assume(1.0 <= t3 <= 179.0)
    t4 = draw(st.floats(*motor_range("WRIST PITCH")))
    t5 = draw(st.floats(*motor_range("WRIST ROLL")))
    rho = M.a2 * math.cos(math.radians(t2)) + M.a3 * math.cos(math.radians(forearm))
    assume(rho > 5.0)
    return np.array([t1, t2, t3, t4, t5])


any_angle = st.floats(-360.0, 360.0)


# ---------------------------------------------------------------- data
def test_data_follows_table_4_1_not_the_listing():
    assert (M.a2, M.a3) == (250.0, 204.0)          # the C listing swaps them
    assert [l[0] for l in M.links] == [-90.0, 0.0, 0.0, 90.0, 0.0]
    assert [m.step_deg for m in M.motors] == [0.24, 0.03, 0.023, 0.18, 0.9]
    assert M.reach_mm == 454.0
    assert M.max_tip_speed_mm_s == 460.0


def test_step_limits_are_the_ranges_in_steps_and_appendix_d_is_kept():
    assert M.listing_step_limits == ((-600, 600), (-910, 1200), (-810, 1270), (-280, 630), (-280, 490))
    for motor, (lo, hi) in zip(M.motors, M.step_limits):
        nu0 = motor.nu_at_zero_steps_deg
        assert abs(lo * motor.step_deg + nu0 - motor.range_deg[0]) <= motor.step_deg / 2
        assert abs(hi * motor.step_deg + nu0 - motor.range_deg[1]) <= motor.step_deg / 2


def test_soft_home_is_zero_steps():
    q = M.steps_to_joints((0, 0, 0, 0, 0))
    np.testing.assert_allclose(q, [0, -90, 90, 90, 0], atol=1e-12)
    np.testing.assert_allclose(M.home_joints_deg, q, atol=1e-12)
    pose = M.fk(q)   # upper arm up, forearm and hand forward
    np.testing.assert_allclose(pose.xyz_mm, [204, 0, 250], atol=1e-9)
    np.testing.assert_allclose(pose.rotation[:, 2], [1, 0, 0], atol=1e-12)
    assert pose.pitch_deg == pytest.approx(90.0)
    assert pose.roll_deg == pytest.approx(0.0)


def test_steps_follow_appendix_c_with_the_four_bar_coupling():
    s = (100, 200, 300, 40, -50)
    q = M.steps_to_joints(s)
    assert q[0] == pytest.approx(0.24 * 100)
    assert q[1] == pytest.approx(0.03 * 200 - 90)            # O2 = step·0.03 − π/2
    assert q[1] + q[2] == pytest.approx(0.023 * 300)         # O3 = step·0.023 − O2
    assert q[3] == pytest.approx(0.18 * 40 + 90)             # hand along the forearm at 0
    assert q[4] == pytest.approx(0.9 * -50)


def test_every_range_contains_soft_home():
    M.check_joints(M.home_joints_deg)
    M.check_steps((0, 0, 0, 0, 0))


# ------------------------------------------------------------------ FK
@settings(max_examples=300, deadline=None)
@given(st.lists(any_angle, min_size=5, max_size=5))
def test_fk_equals_the_product_of_the_a_matrices(q):
    pose = M.fk(q)
    product = np.eye(4)
    for i, (alpha, a, d) in enumerate(M.links):
        product = product @ dh_matrix(q[i], d, a, alpha)
    np.testing.assert_allclose(pose.matrix, product, atol=1e-9)
    np.testing.assert_allclose(M.dh_product(q), product, atol=1e-12)
    np.testing.assert_allclose(pose.matrix[:3, :3], pose.rotation)
    np.testing.assert_allclose(pose.rotation @ pose.rotation.T, np.eye(3), atol=1e-12)


def test_dh_matrix_is_eq_4_6():
    # A1 of §4.5 with θ1 = 30°: [[C1, 0, −S1, 0], [S1, 0, C1, 0], [0, −1, 0, 0]]
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    np.testing.assert_allclose(dh_matrix(30, 0, 0, -90),
                               [[c, 0, -s, 0], [s, 0, c, 0], [0, -1, 0, 0], [0, 0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(dh_matrix(30, 0, 250, 0)[:2, 3], [250 * c, 250 * s])


def test_printed_eq_4_8_is_a_typo():
    q = [30.0, -20.0, 70.0, 100.0, 40.0]
    s1, c5, s5 = math.sin(math.radians(30)), math.cos(math.radians(40)), math.sin(math.radians(40))
    c1, c234 = math.cos(math.radians(30)), math.cos(math.radians(150))
    n_y = M.fk(q).rotation[1, 0]
    assert n_y == pytest.approx(s1 * c234 * c5 + c1 * s5)            # derived
    assert n_y != pytest.approx(s1 * c234 * c5 + s1 * s5, abs=1e-3)  # as printed


def test_straight_arm_reaches_a2_plus_a3():
    pose = M.fk([0, 0, 0, 0, 0])
    np.testing.assert_allclose(pose.xyz_mm, [454, 0, 0], atol=1e-9)
    pose = M.fk([90, -90, 0, 0, 0])
    np.testing.assert_allclose(pose.xyz_mm, [0, 0, 454], atol=1e-9)


@pytest.mark.parametrize("roll", [-170.0, -45.0, 0.0, 30.0, 90.0, 179.0])
def test_hand_down_is_the_rpy_rotation_of_eq_4_30(roll):
    q = M.ik(330, 40, -150, roll, 180)
    pose = M.fk(q)
    np.testing.assert_allclose(pose.rotation, rz(roll) @ ry(180), atol=1e-12)
    # eq. 4.31–4.32 read it back
    n, o, a = pose.rotation.T
    assert angle_diff(math.degrees(math.atan2(-o[0], o[1])), roll) < 1e-9
    assert angle_diff(math.degrees(math.atan2(-n[2], a[2])), 180) < 1e-9
    assert angle_diff(pose.roll_deg, roll) < 1e-9
    assert pose.pitch_deg == pytest.approx(180.0)


def test_with_theta5_zero_roll_is_the_base_angle():
    q = [40.0, -30.0, 80.0, 60.0, 0.0]
    pose = M.fk(q)
    np.testing.assert_allclose(pose.rotation, rz(40) @ ry(110), atol=1e-12)
    assert pose.roll_deg == pytest.approx(40.0)
    assert pose.pitch_deg == pytest.approx(110.0)


# ------------------------------------------------------------------ IK
@settings(max_examples=2000, deadline=None)
@given(reachable_joints())
def test_fk_of_ik_reproduces_the_pose(q):
    pose = M.fk(q)
    again = M.fk(M.ik(*pose.xyz_mm, pose.roll_deg, pose.pitch_deg))
    np.testing.assert_allclose(again.xyz_mm, pose.xyz_mm, atol=1e-6)
    assert angle_diff(again.roll_deg, pose.roll_deg) < 1e-6
    assert angle_diff(again.pitch_deg, pose.pitch_deg) < 1e-6
    np.testing.assert_allclose(again.rotation, pose.rotation, atol=1e-9)


@settings(max_examples=2000, deadline=None)
@given(reachable_joints())
def test_ik_of_fk_returns_the_joints(q):
    pose = M.fk(q)
    np.testing.assert_allclose(M.ik(*pose.xyz_mm, pose.roll_deg, pose.pitch_deg), q, atol=1e-6)
    np.testing.assert_allclose(M.ik_matrix(pose.matrix), q, atol=1e-6)
    M.check_joints(q)


@settings(max_examples=500, deadline=None)
@given(reachable_joints())
def test_ik_is_elbow_up(q):
    pose = M.fk(q)
    assert 0.0 <= M.ik(*pose.xyz_mm, pose.roll_deg, pose.pitch_deg)[2] <= 180.0


def test_ik_of_a_hand_down_pose_in_front_of_the_robot():
    # the table case: worked by hand with eq. 4.26–4.29 (a2 = 250, a3 = 204)
    q = M.ik(350, 0, -150, 0, 180)
    w2 = 350 ** 2 + 150 ** 2
    t3 = math.degrees(math.acos((w2 - 250 ** 2 - 204 ** 2) / (2 * 250 * 204)))
    t2 = math.degrees(math.atan2(150, 350) - math.atan2(204 * math.sin(math.radians(t3)),
                                                         250 + 204 * math.cos(math.radians(t3))))
    np.testing.assert_allclose(q, [0, t2, t3, 180 - t2 - t3, 0], atol=1e-9)
    reach = M.reach(350, 0, -150, 0, 180)
    assert reach.steps == M.joints_to_steps(q)


def test_pitch_minus_180_is_pitch_180():
    np.testing.assert_allclose(M.ik(350, 0, -150, 0, -180), M.ik(350, 0, -150, 0, 180), atol=1e-9)


def test_points_behind_the_base_axis_turn_the_base():
    q = M.ik(-300, 0, -100, 0, 180)
    assert abs(q[0]) == pytest.approx(180.0)
    np.testing.assert_allclose(M.fk(q).xyz_mm, [-300, 0, -100], atol=1e-9)


def test_ik_matrix_refuses_a_sideways_tilt():
    t = np.array(M.fk(M.ik(350, 0, -150, 0, 180)).matrix)
    t[:3, :3] = t[:3, :3] @ np.array([[1, 0, 0], [0, math.cos(0.1), -math.sin(0.1)],
                                      [0, math.sin(0.1), math.cos(0.1)]])
    with pytest.raises(Unreachable, match="sideways"):
        M.ik_matrix(t)


# -------------------------------------------------------------- reach
def test_too_far_says_how_far():
    with pytest.raises(Unreachable) as info:
        M.ik(500, 0, -150, 0, 180)
    assert str(info.value) == "the point is 522.0 mm from the shoulder; the arm reaches 454.0 mm"
    assert info.value.joint is None


def test_too_close_says_how_close():
    with pytest.raises(Unreachable, match="cannot fold closer than 46.0 mm"):
        M.ik(10, 0, 10, 0, 180)


@pytest.mark.parametrize("pose, joint", [
    ((-300, -10, -150, math.degrees(math.atan2(-10, -300)), 180), "BASE"),   # roll keeps θ5 = 0
    ((400, 0, -210, 0, 180), "SHOULDER"),
    ((200, 0, -150, 0, 180), "ELBOW"),
    ((350, 0, -150, 0, 250), "WRIST PITCH"),
    ((350, 0, -150, 178, 180), "WRIST ROLL"),
])
def test_unreachable_names_the_joint(pose, joint):
    with pytest.raises(Unreachable) as info:
        M.reach(*pose)
    assert info.value.joint == joint
    assert [v.joint for v in info.value.violations] == [joint]
    assert str(info.value).startswith(f"{joint} needs ")
    assert not M.reachable(*pose)


def test_unreachable_message_gives_value_and_range():
    with pytest.raises(Unreachable) as info:
        M.reach(200, 0, -150, 0, 180)
    v = info.value.violations[0]
    assert str(info.value).startswith(f"ELBOW needs {v.value:.1f}° but its range is -5°..85°")
    assert v.value == pytest.approx(sum(M.ik(200, 0, -150, 0, 180)[1:3]))   # θ2 + θ3
    assert v.value > 85


def test_elbow_down_is_refused_even_when_the_motor_angle_is_in_range():
    with pytest.raises(Unreachable) as info:
        M.check_joints([0, 10, -5, 90, 0])
    assert info.value.joint == "ELBOW"
    assert "θ3" in str(info.value)


def test_all_violations_are_listed():
    with pytest.raises(Unreachable) as info:
        M.check_joints([170, -100, 195, 200, 0])
    assert [v.joint for v in info.value.violations] == ["BASE", "ELBOW", "ELBOW", "WRIST PITCH"]


def test_check_steps_names_the_motor():
    lo, hi = M.step_limits[2]
    M.check_steps((0, 0, hi, 0, 0))
    with pytest.raises(Unreachable) as info:
        M.check_steps((0, 0, hi + 1, 0, 0))
    assert info.value.joint == "ELBOW"
    assert str(info.value).startswith(f"ELBOW needs {hi + 1} steps but its range is {lo}..{hi} steps")


def test_hand_down_over_a_table_in_front_is_reachable():
    for z in (-100, -150, -200):
        for r in (300, 340, 370):
            for base in (-60, 0, 45):
                x, y = r * math.cos(math.radians(base)), r * math.sin(math.radians(base))
                reach = M.reach(x, y, z, 0, 180)
                np.testing.assert_allclose(M.fk(reach.joints_deg).xyz_mm, [x, y, z], atol=1e-9)


def test_radial_reach_edges_are_the_limits():
    for z in (-100, -200, 100):
        intervals = M.radial_reach(z)
        assert intervals
        for lo, hi in intervals:
            assert M.reachable(lo + 0.05, 0, z, 0, 180) and M.reachable(hi - 0.05, 0, z, 0, 180)
            assert not M.reachable(lo - 0.05, 0, z, 0, 180)
            assert not M.reachable(hi + 0.05, 0, z, 0, 180)
            for r in np.linspace(lo + 0.05, hi - 0.05, 7):
                assert M.reachable(r, 0, z, 0, 180)
    narrow = M.radial_reach(-150, margin_deg=10)[0]
    wide = M.radial_reach(-150)[0]
    assert wide[0] < narrow[0] and narrow[1] <= wide[1]


# -------------------------------------------------------------- steps
@settings(max_examples=500, deadline=None)
@given(reachable_joints())
def test_steps_round_to_the_nearest_step(q):
    steps = M.joints_to_steps(q)
    assert np.all(np.abs(M.steps_exact(q) - steps) <= 0.5 + 1e-9)
    back = M.motor_angles(M.steps_to_joints(steps))
    assert np.all(np.abs(back - M.motor_angles(q)) <= np.array([m.step_deg for m in M.motors]) / 2 + 1e-9)


@settings(max_examples=500, deadline=None)
@given(st.tuples(*(st.integers(lo, hi) for lo, hi in M.step_limits)))
def test_whole_steps_round_trip(steps):
    assert M.joints_to_steps(M.steps_to_joints(steps)) == steps


def test_jacobian_matches_finite_differences():
    q = np.array([20.0, -10.0, 80.0, 100.0, 30.0])

    def vec(q):
        p = M.fk(q)
        return np.concatenate([p.xyz_mm, [p.roll_deg, p.pitch_deg]])

    h = 1e-5
    numeric = np.column_stack([(vec(q + h * e) - vec(q - h * e)) / (2 * h) for e in np.eye(5)])
    np.testing.assert_allclose(M.jacobian(q), numeric, atol=1e-6)


# --------------------------------------------------------------- load
def _packaged_toml():
    return resources.files("runtime.robots").joinpath("sir1.toml").read_text(encoding="utf-8")


def test_default_model_is_loaded_once():
    assert default_model() is default_model()
    assert isinstance(load_sir1(), Sir1Model)


def test_a_changed_length_is_used(tmp_path):
    path = tmp_path / "long.toml"
    path.write_text(_packaged_toml().replace("a_mm = 204.0", "a_mm = 300.0"), encoding="utf-8")
    model = load_sir1(path)
    assert model.fk([0, 0, 0, 0, 0]).xyz_mm[0] == pytest.approx(550.0)


def test_a_changed_structure_is_refused(tmp_path):
    path = tmp_path / "twisted.toml"
    path.write_text(_packaged_toml().replace("alpha_deg = 90.0", "alpha_deg = -90.0"), encoding="utf-8")
    with pytest.raises(RobotDataError, match="structure"):
        load_sir1(path)


def test_missing_or_broken_files_are_robot_data_errors(tmp_path):
    with pytest.raises(RobotDataError):
        load_sir1(tmp_path / "none.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("links = [", encoding="utf-8")
    with pytest.raises(RobotDataError):
        load_sir1(broken)
    partial = tmp_path / "partial.toml"
    partial.write_text("name = 'x'\n", encoding="utf-8")
    with pytest.raises(RobotDataError):
        load_sir1(partial)


def test_non_finite_input_is_a_value_error_not_unreachable():
    with pytest.raises(ValueError) as info:
        M.ik(float("nan"), 0, 0, 0, 180)
    assert not isinstance(info.value, Unreachable)
    with pytest.raises(ValueError):
        M.fk([0, 0, 0, 0])


def test_module_step_limits_for_the_device_layer():
    from runtime.robots import sir1
    assert sir1.STEP_LIMITS == {"B": M.step_limits[0], "S": M.step_limits[1], "E": M.step_limits[2],
                                "P": M.step_limits[3], "R": M.step_limits[4], "G": None}
    assert sir1.LISTING_STEP_LIMITS["S"] == (-910, 1200)
    steps = M.reach(350, 0, -150, 0, 180).steps   # the fixture pose is inside them
    assert all(lo <= s <= hi for s, (lo, hi) in zip(steps, sir1.STEP_LIMITS.values()))
    with pytest.raises(AttributeError):
        sir1.NO_SUCH_THING


def test_point_velocity_matches_finite_differences_of_fk():
    q = np.array([20.0, -10.0, 80.0, 100.0, 30.0])
    rates = np.array([5.0, -3.0, 7.0, 2.0, -11.0])     # deg/s
    tip = np.array([10.0, -5.0, 60.0])                 # a point in {W}, mm
    h = 1e-6

    def point(t):
        p = M.fk(q + rates * t)
        return p.xyz_mm + p.rotation @ tip

    numeric = (point(h) - point(-h)) / (2 * h)
    np.testing.assert_allclose(M.point_velocity_mm_s(q, rates, tip), numeric, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(M.point_velocity_mm_s(q, rates), M.jacobian(q)[:3] @ rates, atol=1e-9)
