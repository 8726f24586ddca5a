"""The fine-motion look-up table (§5.3.2): rows checked through FK, and Table 5.1."""
import math
from importlib import resources

import numpy as np
import pytest

from runtime.robots.sir1 import FINE_DIRECTIONS, default_model, fine_motion_table, load_sir1

M = default_model()
SENSOR_POSE = M.ik(350, 0, -150, 0, 180)       # hand down over the fixture
AXIS = {"X": 0, "Y": 1, "Z": 2, "roll": 3, "pitch": 4}


def measured(model, joints, steps, axes=np.eye(3)):
    """The change (x, y, z in `axes`, roll, pitch) that `steps` make from the pose at whole steps."""
    base = np.array(model.joints_to_steps(joints))

    def vec(s):
        p = model.fk(model.steps_to_joints(s))
        return np.concatenate([axes.T @ p.xyz_mm, [p.roll_deg, p.pitch_deg]])

    d = vec(base + np.array(steps)) - vec(base)
    d[3:] = (d[3:] + 180) % 360 - 180
    return d


def check_row(model, joints, row, axes=np.eye(3)):
    index = AXIS[row.direction[1:]]
    sign = 1 if row.direction[0] == "+" else -1
    d = measured(model, joints, row.steps, axes)
    assert d[index] == pytest.approx(row.size, abs=1e-9)
    assert np.sign(d[index]) == sign
    np.testing.assert_allclose(d, row.delta, atol=1e-9)
    rest = np.delete(d, index)
    assert np.linalg.norm(rest) <= row.error * abs(row.size) + 1e-9
    return d, index


def test_rows_in_table_5_1_order():
    rows = fine_motion_table(SENSOR_POSE)
    assert tuple(r.direction for r in rows) == FINE_DIRECTIONS


def test_gcd_rows_are_the_10mm_moves_divided_by_their_gcd():
    for row in M.fine_motion_table(SENSOR_POSE, method="gcd"):
        assert math.gcd(*row.full_steps) == row.divisor
        assert tuple(v * row.divisor for v in row.steps) == row.full_steps
        assert math.gcd(*row.steps) == 1
        check_row(M, SENSOR_POSE, row)


def test_the_full_increments_make_the_10mm_and_10deg_moves():
    for row in M.fine_motion_table(SENSOR_POSE):
        d = measured(M, SENSOR_POSE, row.full_steps)
        index = AXIS[row.direction[1:]]
        want = 10.0 * (1 if row.direction[0] == "+" else -1)     # 10 mm or 10°
        # rounding to whole steps: a fraction of a millimetre / degree
        assert d[index] == pytest.approx(want, abs=0.3 if index < 3 else 0.6)
        assert np.linalg.norm(np.delete(d, index)) < 0.3


def test_rotations_move_only_their_own_motor_by_one_step():
    rows = {r.direction: r for r in M.fine_motion_table(SENSOR_POSE)}
    assert rows["+pitch"].steps == (0, 0, 0, 1, 0)
    assert rows["-pitch"].steps == (0, 0, 0, -1, 0)
    assert rows["+pitch"].size == pytest.approx(0.18)
    assert rows["+roll"].steps == (0, 0, 0, 0, -1)         # roll α = θ1 − θ5
    assert rows["+roll"].size == pytest.approx(0.9)


@pytest.mark.parametrize("tolerance", [0.05, 0.1, 0.2])
def test_smallest_rows_stay_within_tolerance_and_are_no_bigger(tolerance):
    gcd_rows = M.fine_motion_table(SENSOR_POSE, method="gcd")
    for row, big in zip(M.fine_motion_table(SENSOR_POSE, method="smallest", tolerance=tolerance), gcd_rows):
        check_row(M, SENSOR_POSE, row)
        assert row.error <= tolerance
        assert max(map(abs, row.steps)) <= max(map(abs, big.steps))


def test_smallest_translation_rows_are_fine():
    for row in M.fine_motion_table(SENSOR_POSE, method="smallest"):
        if row.unit == "mm":
            assert 0.1 < abs(row.size) < 5.0


def test_table_in_the_sensor_frame_flips_x_and_y():
    base = {r.direction: r for r in M.fine_motion_table(SENSOR_POSE)}
    sensor_axes = np.diag([-1.0, -1.0, 1.0])
    for row in M.fine_motion_table(SENSOR_POSE, frame=sensor_axes):
        check_row(M, SENSOR_POSE, row, sensor_axes)
        twin = {"-X": "+X", "+X": "-X", "-Y": "+Y", "+Y": "-Y"}.get(row.direction, row.direction)
        assert row.steps == base[twin].steps


def swapped_lengths_model(tmp_path):
    text = resources.files("runtime.robots").joinpath("sir1.toml").read_text(encoding="utf-8")
    text = text.replace("a_mm = 250.0", "a_mm = @").replace("a_mm = 204.0", "a_mm = 250.0").replace("a_mm = @", "a_mm = 204.0")
    path = tmp_path / "listing.toml"
    path.write_text(text, encoding="utf-8")
    return load_sir1(path)


def test_table_5_1_comes_back_with_the_listings_lengths_above_the_shoulder(tmp_path):
    # The comparison in sir1.py: the thesis's lengths (a2 = 204, a3 = 250),
    # hand down at (282, 0, +144) mm with θ5 = 180°, axes of the hand frame.
    model = swapped_lengths_model(tmp_path)
    assert (model.a2, model.a3) == (204.0, 250.0)
    q = model.ik(282, 0, 144, 180, 180)
    hand_axes = model.fk(q).rotation
    np.testing.assert_allclose(hand_axes, np.diag([1.0, -1.0, -1.0]), atol=1e-12)
    rows = {r.direction: r for r in model.fine_motion_table(q, method="smallest", tolerance=0.15, frame=hand_axes)}
    for row in rows.values():
        check_row(model, q, row, hand_axes)
    # Table 5.1: −ΔX (0 −3 1 0 0) −0.3 mm, ΔX (0 3 −1 0 0); −ΔZ (0 −1 −5 0 0) −0.5 mm, ΔZ (0 1 5 0 0)
    assert rows["-X"].steps[:3] == (0, -3, 1) and rows["+X"].steps[:3] == (0, 3, -1)
    assert rows["-Z"].steps[:3] == (0, -1, -5) and rows["+Z"].steps[:3] == (0, 1, 5)
    assert abs(rows["-X"].size) == pytest.approx(0.3, abs=0.05)
    assert abs(rows["-Z"].size) == pytest.approx(0.5, abs=0.05)
    # −ΔY: base +1; −Δα: roll +1 (same signs)
    assert rows["-Y"].steps[0] > 0 and rows["+Y"].steps[0] < 0
    assert rows["-roll"].steps == (0, 0, 0, 0, 1)


def test_unknown_method_is_refused():
    with pytest.raises(ValueError, match="method"):
        M.fine_motion_table(SENSOR_POSE, method="magic")
