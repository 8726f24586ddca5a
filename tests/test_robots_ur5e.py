"""UR5e kinematics: FK against an independent product of exponentials, IK round
trips on random poses, the eight branches and their aliases, singularities,
limits and the nearest reachable pose."""
import math

import numpy as np
import pytest

from runtime.robots.base import RobotDataError, Unreachable
from runtime.robots.bench import measure, ur_product_of_exponentials
from runtime.robots.pose import pose_error
from runtime.robots.ur5e import default_robot, load_ur5e

R = default_robot()
LOW, HIGH = np.array(R.joint_limits_deg).T

# UR's published dimensions (mm), written out here rather than read from ur5e.toml
D1, A2, A3, D4, D5, D6 = 162.5, -425.0, -392.2, 133.3, 99.7, 99.6


def poe_fk(q_deg):
    """The UR5e's flange by the product of exponentials (runtime.robots.bench:
    joint axes and zero pose from the arm's geometry, not a D-H chain), with
    UR's published numbers rather than the TOML's."""
    return ur_product_of_exponentials(q_deg, D1, A2, A3, D4, D5, D6)


def branches(solutions):
    """The distinct solutions once the ±360° aliases are folded together: a
    rounded key for each, with one of the solutions themselves."""
    keys = np.round((np.array(solutions) + 180.0) % 360.0 - 180.0, 5)
    return dict(zip(map(tuple, keys.tolist()), solutions))


def random_joints(rng, n):
    return np.column_stack([rng.uniform(-360, 360, (n, 1)), rng.uniform(-360, 360, (n, 1)),
                            rng.uniform(-180, 180, (n, 1)), rng.uniform(-360, 360, (n, 3))])


def away_from_singularities(q):
    t2, t3, t4, t5 = np.radians(q[1:5])
    shoulder = A2 * math.cos(t2) + A3 * math.cos(t2 + t3) + D5 * math.sin(t2 + t3 + t4)
    return abs(math.sin(t5)) > 0.05 and abs(math.sin(t3)) > 0.05 and abs(shoulder) > 10.0


def test_zero_pose_is_the_published_one():
    t = R.forward(np.zeros(6))
    np.testing.assert_allclose(t[:3, 3], [-817.2, -232.9, 62.8], atol=1e-9)
    np.testing.assert_allclose(t[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)


def test_fk_matches_the_product_of_exponentials():
    rng = np.random.default_rng(5)
    for q in random_joints(rng, 500):
        got, want = R.forward(q), poe_fk(q)
        assert np.max(np.abs(got[:3, 3] - want[:3, 3])) < 1e-9
        assert np.max(np.abs(got[:3, :3] - want[:3, :3])) < 1e-12


def test_the_zero_pose_of_the_reference_is_the_published_one():
    np.testing.assert_allclose(poe_fk(np.zeros(6))[:3, 3], [-817.2, -232.9, 62.8], atol=1e-12)


def test_the_benchmark_measures_within_the_figures():
    figures = measure(R, 50, seed=1)
    assert figures.poses == 50 and figures.ik_solutions_checked >= 100
    assert figures.ok(), figures


def test_ik_round_trip_on_random_poses():
    rng = np.random.default_rng(7)
    tested, counts = 0, []
    for q in random_joints(rng, 400):
        if not away_from_singularities(q):
            continue
        tested += 1
        target = R.forward(q)
        found = R.inverse(target)
        assert found.warnings == ()
        every = np.array(found.all)
        assert np.all((every >= LOW - 1e-9) & (every <= HIGH + 1e-9))
        for sol in branches(found.all).values():          # an alias differs by whole turns: same pose
            mm, deg = pose_error(target, R.forward(sol))
            assert mm < 1e-6 and math.radians(deg) < 1e-6
        # the joints the pose came from are one of the solutions, alias and all
        assert np.min(np.max(np.abs(every - q), axis=1)) < 1e-6
        # up to 8 branches: the other shoulder can put the wrist out of the elbow's reach
        counts.append(len(branches(found.all)))
        assert counts[-1] <= 8
        assert np.allclose(R.nearest(target, q).joints_deg, q, atol=1e-6)
    assert tested > 250
    assert counts.count(8) > tested / 4


def test_every_branch_has_each_alias_within_limits():
    q = np.array([30.0, -70.0, 100.0, -120.0, 60.0, 45.0])
    found = R.inverse(R.forward(q)).all
    # no joint is at 0°, so every ±360° joint has 2 values and the elbow 1: 8 × 2⁵
    assert len(found) == 256
    assert len({tuple(np.round(s, 6)) for s in found}) == 256
    assert all(abs(s[2]) <= 180.0 for s in found)          # the elbow has no alias
    assert any(np.allclose(s, q - [0, 0, 0, 0, 0, 360]) for s in found)


def test_nearest_picks_the_alias_nearest_the_current_joints():
    q = np.array([300.0, -70.0, 100.0, -420.0 + 120.0, 60.0, -315.0])
    target = R.forward(q)
    assert np.allclose(R.nearest(target, q + 3.0).joints_deg, q, atol=1e-6)
    # from the other side of the turn, the other alias
    other = q - [360, 0, 0, -360, 0, -360]
    assert np.allclose(R.nearest(target, other - 3.0).joints_deg, other, atol=1e-6)


def test_nearest_goes_to_another_branch_when_it_is_nearer():
    q = np.array([10.0, -80.0, 90.0, -100.0, -80.0, 20.0])
    target = R.forward(q)
    flipped = [s for s in R.inverse(target).all if abs(s[2] + q[2]) < 1e-6][0]   # elbow the other way
    assert np.allclose(R.nearest(target, flipped + 1.0).joints_deg, flipped, atol=1e-6)


def test_the_configuration_is_the_closed_forms_shoulder_and_elbow_branch():
    # the shoulder from the joints alone against the branch the closed form's θ1 = ψ ± φ + 90° puts it on
    rng = np.random.default_rng(11)
    for q in random_joints(rng, 300):
        if not away_from_singularities(q):
            continue
        t = R.forward(q)
        p5 = t[:3, 3] - D6 * t[:3, 2]
        side = (math.radians(q[0]) - math.atan2(p5[1], p5[0]) - math.pi / 2 + math.pi) % (2 * math.pi) - math.pi
        assert R.configuration(q) == (1 if side > 0 else -1, 1 if math.sin(math.radians(q[2])) > 0 else -1)
    assert R.configuration(R.home_joints_deg) == (1, 1)
    assert R.configuration([0.0, -90.0, 0.0, -90.0, -90.0, 0.0])[1] == 0        # stretched: both elbows


# After flip_over.tal's regrasp at the UR5e cell's flip station, the transfer to BLOCKS_SIDE1
# (flange poses of the run's trace): the nearest solution is the other shoulder branch, half the
# arm swung over the base, because the wrist 3 has half a turn to go on the arm's own branch.
FLIP_LIFT = np.array([-110.7, -90.5, 104.8, -104.3, -90.0, -109.2])
TRANSFER = (-445.0, 30.0, 291.0, 180.0, 0.0, 0.0)


def test_a_move_keeps_the_shoulder_and_elbow_where_the_nearest_solution_leaves_them():
    from runtime.plan import pose_matrix
    target = pose_matrix(TRANSFER)
    jumped = R.nearest(target, FLIP_LIFT).joints_deg
    assert R.configuration(jumped)[0] == -R.configuration(FLIP_LIFT)[0]
    kept = R.move_joints(target, FLIP_LIFT).joints_deg
    assert R.configuration(kept) == R.configuration(FLIP_LIFT) == (1, 1)
    mm, deg = pose_error(target, R.forward(kept))
    assert mm < 1e-6 and deg < 1e-6
    # the wrist branch is free: the nearest of the two on the arm's branches
    same_arm = [q for q in R.inverse(target).all if R.configuration(q) == (1, 1)]
    assert np.allclose(kept, min(same_arm, key=lambda q: float(np.sum((q - FLIP_LIFT) ** 2))), atol=1e-9)
    # where the nearest solution is on the arm's branches, the move is the nearest solution
    rng = np.random.default_rng(3)
    for q in random_joints(rng, 100):
        if away_from_singularities(q):
            near = R.nearest(R.forward(q), q + 2.0).joints_deg
            assert np.allclose(R.move_joints(R.forward(q), q + 2.0).joints_deg, near, atol=1e-9)


def test_a_pose_only_the_other_shoulder_reaches_is_refused_with_the_branch_it_needs():
    rng = np.random.default_rng(4)
    for q in random_joints(rng, 2000):
        if not away_from_singularities(q):
            continue
        target = R.forward(q)
        if {R.configuration(s)[0] for s in R.inverse(target).all} == {R.configuration(q)[0]}:
            break
    else:
        pytest.fail("no pose reached by one shoulder branch only")
    # any joints on the other shoulder branch
    other = next(p for p in random_joints(rng, 100)
                 if away_from_singularities(p) and R.configuration(p)[0] != R.configuration(q)[0])
    with pytest.raises(Unreachable, match="needs the other shoulder branch .*keeps its shoulder and elbow"):
        R.move_joints(target, other)
    assert np.allclose(R.forward(R.nearest(target, other).joints_deg), target, atol=1e-6)


@pytest.mark.parametrize("t5", [0.0, 180.0])
def test_wrist_singularity_one_solution_per_branch_and_a_warning(t5):
    q = np.array([20.0, -60.0, 80.0, -110.0, t5, 40.0])
    target = R.forward(q)
    found = R.inverse(target)
    assert any(w.startswith("wrist singularity") and "θ6 = 0° was chosen" in w for w in found.warnings)
    # the shoulder branch of q has θ5 = 0 (180°): its two wrists are one, 2 elbows;
    # the other shoulder sees the flange axis elsewhere: 2 wrists × 2 elbows
    got = branches(found.all)
    assert len(got) == 6
    assert len([b for b in got if abs(b[0] - q[0]) < 1e-6]) == 2
    for s in found.all:
        assert np.all(np.isfinite(s))
        mm, deg = pose_error(target, R.forward(s))
        assert mm < 1e-6 and deg < 1e-6
    # nearest() leaves θ6 where it is and solves the rest for it
    current = q + [0.5, 0.5, 0.5, 10.0, 0.0, -30.0]
    sol = R.nearest(target, current)
    assert any("θ6 = 10° was chosen" in w for w in sol.warnings)
    assert sol.joints_deg[5] == pytest.approx(current[5])
    mm, deg = pose_error(target, R.forward(sol.joints_deg))
    assert mm < 1e-6 and deg < 1e-6


def _shoulder_singular_joints():
    t2, t3 = -90.0, 10.0
    reach = A2 * math.cos(math.radians(t2)) + A3 * math.cos(math.radians(t2 + t3))
    t234 = math.degrees(math.asin(-reach / D5))          # a2 c2 + a3 c23 + d5 s234 = 0
    return np.array([15.0, t2, t3, t234 - t2 - t3, 50.0, 10.0])


def test_shoulder_singularity_merges_the_shoulder_branches():
    q = _shoulder_singular_joints()
    target = R.forward(q)
    wrist = target[:3, 3] - D6 * target[:3, 2]
    assert math.hypot(wrist[0], wrist[1]) == pytest.approx(D4, abs=1e-9)
    found = R.inverse(target)
    assert any(w.startswith("shoulder singularity") for w in found.warnings)
    assert len(branches(found.all)) == 4                                   # one shoulder × 2 wrists × 2 elbows
    for s in found.all:
        mm, deg = pose_error(target, R.forward(s))
        assert mm < 1e-6 and deg < 1e-6


def test_elbow_singularity_merges_elbow_up_and_down():
    q = np.array([15.0, -40.0, 0.0, -60.0, 50.0, 10.0])
    found = R.inverse(R.forward(q))
    assert any(w.startswith("elbow singularity") for w in found.warnings)
    assert all(abs(s[2]) < 1e-3 for s in found.all)


def test_no_pose_gives_a_nan():
    rng = np.random.default_rng(11)
    for _ in range(300):
        rot = R.forward(rng.uniform(-180, 180, 6))[:3, :3]
        t = np.eye(4)
        t[:3, :3] = rot
        t[:3, 3] = rng.uniform(-1100, 1100, 3)
        try:
            found = R.inverse(t).all
        except Unreachable:
            continue
        assert all(np.all(np.isfinite(s)) for s in found)


def test_out_of_reach_is_unreachable_with_the_distance():
    t = R.forward(R.home_joints_deg)
    t[:3, 3] = [1500.0, 0.0, 200.0]
    with pytest.raises(Unreachable, match="forearm reach 817.2 mm"):
        R.inverse(t)
    t[:3, 3] = [0.0, 0.0, 400.0]          # the wrist centre on the base axis
    with pytest.raises(Unreachable, match="closer than d4 = 133.3 mm"):
        R.inverse(t)


def test_closest_reachable_reports_the_residual():
    home = R.home_joints_deg
    t = R.forward(home)
    exact = R.closest_reachable(t, home)
    assert exact.reached and exact.residual_mm < 1e-9
    far = t.copy()
    far[:3, 3] = [-1400.0, -133.3, 162.5]
    approach = R.closest_reachable(far, home)
    assert not approach.reached and approach.warnings
    # the wrist centre can get at most 817.2 mm from the shoulder: the flange ≥ ~480 mm short
    assert 400.0 < approach.residual_mm < 600.0
    assert not R.joint_violations(approach.joints_deg)
    assert np.allclose(approach.pose, R.forward(approach.joints_deg))


def test_limits_narrowed_in_the_toml_are_enforced(tmp_path):
    text = _packaged().replace("range_deg = [-360.0, 360.0]", "range_deg = [-10.0, 10.0]", 1)  # BASE
    narrow = load_ur5e(_write(tmp_path, "narrow.toml", text))
    q = [5, -80, 50, -100, -80, 20]
    inside = narrow.inverse(narrow.forward(q)).all
    assert inside and all(-10.0 <= s[0] <= 10.0 for s in inside)
    assert len(branches(inside)) < len(branches(R.inverse(R.forward(q)).all))
    with pytest.raises(Unreachable) as info:               # θ1 = 90° or −59.6°: both beyond
        narrow.inverse(narrow.forward([90, -80, 50, -100, -80, 20]))
    assert info.value.joint == "BASE"
    assert "BASE needs" in str(info.value) and "-10°..10°" in str(info.value)


def test_a_changed_structure_is_refused(tmp_path):
    text = _packaged().replace("alpha_deg = -90.0", "alpha_deg = 90.0")
    with pytest.raises(RobotDataError, match="structure"):
        load_ur5e(_write(tmp_path, "twisted.toml", text))
    with pytest.raises(RobotDataError, match="missing key"):
        load_ur5e(_write(tmp_path, "partial.toml", "name = 'x'\n"))


def test_data_says_what_is_assumed():
    assert R.joint_limits_deg[2] == (-180.0, 180.0)
    assert all(lim == (-360.0, 360.0) for i, lim in enumerate(R.joint_limits_deg) if i != 2)
    assert R.joint_speed_limits_deg_s.values == (180.0,) * 6
    assert R.body.servo_stiffness_nm_rad.assumed
    assert not R.body.masses_kg.assumed and sum(R.body.masses_kg.values) == pytest.approx(17.7, abs=0.1)
    assert not R.joint_violations(R.home_joints_deg)


def _packaged():
    from importlib import resources
    return resources.files("runtime.robots").joinpath("ur5e.toml").read_text(encoding="utf-8")


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_a_pose_that_is_not_rigid_is_a_value_error_not_unreachable():
    t = R.forward(R.home_joints_deg)
    sheared = t.copy()
    sheared[0, 1] += 0.01
    for bad in (sheared, t @ np.diag([1.0, 1.0, -1.0, 1.0]), np.full((4, 4), np.nan), np.eye(3)):
        with pytest.raises(ValueError) as info:
            R.inverse(bad)
        assert not isinstance(info.value, Unreachable)
