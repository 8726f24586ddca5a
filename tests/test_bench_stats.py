"""The bench's statistics, by hand-worked cases."""
import math

import pytest

from runtime.bench import (BenchReport, TrialOutcome, draw_trials, format_report, percentile,
                           summarise, wilson_interval)


def test_wilson_by_hand():
    # p = 1/2, n = 10, z = 1.96: centre (0.5 + 0.19208)/1.38415 = 0.5,
    # half = 1.96·sqrt(0.025 + 0.0096040)/1.38415 = 0.26340.
    lo, hi = wilson_interval(5, 10)
    assert (lo, hi) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    # All failures: lower bound 0, upper z²/(n + z²) = 3.84146/13.84146.
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    # All successes, n = 100: the lower bound is 100/(100 + z²) = 0.96301.
    lo, hi = wilson_interval(100, 100)
    assert lo == pytest.approx(0.96301, abs=1e-5) and hi == 1.0
    # 98 of 100, the bench's target: (0.92995, 0.99450).
    assert wilson_interval(98, 100) == pytest.approx((0.92996, 0.99450), abs=1e-4)


def test_wilson_edge_cases():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(11, 10)


def test_percentile_by_hand():
    assert percentile([4, 1, 3, 2], 50) == 2.5
    # p95 of 1..20: rank 0.95·19 = 18.05 -> 19 + 0.05·(20 - 19)
    assert percentile(list(range(1, 21)), 95) == pytest.approx(19.05)
    # p99 of 0..100 is 99; of a single value, that value
    assert percentile(list(range(101)), 99) == pytest.approx(99.0)
    assert percentile([7.0], 99) == 7.0
    assert math.isnan(percentile([], 50))


def outcome(i, ok, t, f, failure=None, wall=0.5):
    return TrialOutcome("s", i, ok, None if ok else failure, t, 20.0, f, 0.0, wall)


def test_summary_by_hand():
    outs = [outcome(0, True, 2.0, 5.0), outcome(1, True, 4.0, 7.0), outcome(2, True, 3.0, 6.0),
            outcome(3, False, 30.0, 40.0, "timeout"), outcome(4, False, 0.5, 9.0, "lost_hole"),
            outcome(5, False, 30.0, 8.0, "timeout")]
    s = summarise("s", outs)
    assert (s.trials, s.successes, s.success_rate) == (6, 3, 0.5)
    assert (s.ci_low, s.ci_high) == pytest.approx(wilson_interval(3, 6))
    assert s.median_time_s == 3.0                       # successes only: 2, 3, 4
    assert s.p95_time_s == pytest.approx(3.9)           # 3 + 0.9·(4 - 3)
    # peaks 5 6 7 8 9 40: rank 0.99·5 = 4.95 -> 9 + 0.95·31
    assert s.p99_peak_force_n == pytest.approx(38.45)
    assert s.failures == {"lost_hole": 1, "timeout": 2}
    assert s.sim_s == pytest.approx(69.5) and s.wall_s == pytest.approx(3.0)
    assert s.real_time_factor == pytest.approx(69.5 / 3.0)


def test_no_success_has_no_times():
    s = summarise("s", [outcome(0, False, 30.0, 1.0, "jam")])
    assert s.success_rate == 0.0 and math.isnan(s.median_time_s)


def test_draws_are_seeded_uniform_and_within_bounds():
    a = draw_trials(500, seed=7, lateral_mm=1.0, tilt_deg=0.5)
    assert a == draw_trials(500, seed=7, lateral_mm=1.0, tilt_deg=0.5)
    assert a != draw_trials(500, seed=8, lateral_mm=1.0, tilt_deg=0.5)
    xs = [t.offset_mm[0] for t in a]
    tilts = [abs(v) for t in a for v in t.tilt_deg]
    assert max(abs(v) for t in a for v in t.offset_mm) <= 1.0
    assert max(tilts) <= 0.5 and max(tilts) > 0.45
    assert abs(sum(xs) / len(xs)) < 0.1                 # centred
    # uniform on ±1: a quarter of the draws beyond ±0.5, give or take
    assert 0.4 < sum(abs(x) > 0.5 for x in xs) / len(xs) < 0.6
    assert [t.index for t in a] == list(range(500))


def test_report_table_names_every_strategy_and_failure():
    s = summarise("thesis", [outcome(0, True, 2.0, 5.0), outcome(1, False, 30, 9.0, "wedge")])
    rep = BenchReport(1, 2, 1.0, 1.0, 1, {}, (s,), (), 1.0)
    text = format_report(rep)
    assert "thesis" in text and "50.0%" in text and "wedge 1" in text
    assert rep.by_strategy("thesis") is s
