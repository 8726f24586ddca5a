"""The simulated FS6-120A on its own: resolution, range, bias, frame change, rate."""
import numpy as np
import pytest

from runtime.sim.fs6 import FS6


def fresh(**kw):
    s = FS6(**kw)
    s.sample(np.zeros(6), 0.0)
    return s


def test_reading_is_resolved_to_a_tenth_of_a_newton_and_two_mNm():
    s = fresh()
    s.sample([1.234, -0.06, 0.04, 0.0031, -0.0049, 0.0009], 0.01)
    assert np.allclose(s.reading(), [1.2, -0.1, 0.0, 0.004, -0.004, 0.0])
    # every output is a whole number of counts
    counts = s.reading() / np.array([0.1] * 3 + [0.002] * 3)
    assert np.allclose(counts, np.round(counts))


def test_load_beyond_the_range_saturates_and_is_flagged():
    s = fresh()
    s.sample([250.0, -10.0, 0.0, 0.0, 5.0, 0.0], 0.01)
    assert s.over_range
    assert s.reading()[0] == pytest.approx(200.0)
    assert s.reading()[4] == pytest.approx(4.0)
    assert s.reading()[1] == pytest.approx(-10.0)
    s.sample([199.0, 0, 0, 0, 3.9, 0], 0.02)
    assert not s.over_range


def test_bias_reset_zeroes_the_fixture_weight_and_keeps_what_comes_after():
    s = FS6()
    weight = np.array([0.0, 0.0, -19.62, 0.01, -0.02, 0.0])
    s.sample(weight, 0.0)
    assert s.reading()[2] == pytest.approx(-19.6)
    s.reset_bias()
    assert np.allclose(s.reading(), 0.0)
    s.sample(weight + [0, 0, -8.0, 0, 0, 0], 0.01)
    assert s.reading()[2] == pytest.approx(-8.0)


def test_saturation_happens_before_the_bias_is_taken_off():
    # The gauges saturate on the whole load: a 19.6 N fixture leaves 180.4 N of range.
    s = FS6()
    s.sample([0, 0, -19.6, 0, 0, 0], 0.0)
    s.reset_bias()
    s.sample([0, 0, -19.6 - 190.0, 0, 0, 0], 0.01)
    assert s.over_range
    assert s.reading()[2] == pytest.approx(-180.4)


def test_change_frame_takes_moments_about_the_new_point():
    s = fresh()
    s.change_frame((0.0, 0.0, 100.0))          # 100 mm up the z axis
    s.sample([2.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.01)   # 2 N along x through the origin
    # about (0, 0, 0.1 m): M = -p × F = -(0.1 ẑ × 2 x̂) = -0.2 ŷ
    assert np.allclose(s.reading(), [2.0, 0, 0, 0, -0.2, 0])
    s.reset_frame()
    assert np.allclose(s.reading(), [2.0, 0, 0, 0, 0, 0])


def test_samples_come_at_the_data_rate_on_average():
    s = FS6(rate_hz=240.0)
    n = 0
    for i in range(2000):                     # one second of 0.5 ms steps
        t = i * 0.0005
        if s.due(t):
            s.sample(np.zeros(6), t)
            n += 1
    assert n == 240


def test_rate_outside_the_programmable_range_is_refused():
    with pytest.raises(ValueError):
        FS6(rate_hz=500.0)
