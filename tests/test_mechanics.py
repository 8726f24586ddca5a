"""Whitney's conditions (eq. 3.2–3.4) against numbers worked by hand."""
import math

import pytest

from runtime import mechanics as m


def test_clearance_ratio_of_the_thesis_parts():
    assert m.clearance_ratio(25.460, 25.427) == pytest.approx(0.033 / 25.460)
    assert m.clearance_ratio(25.460, 25.410) == pytest.approx(0.050 / 25.460)


def test_wedging_angle_c_0001_mu_05_is_0115_deg():
    # §5.2 says 0.22° here; C/μ = 0.001/0.5 = 0.002 rad = 0.1146°. 0.22° is C = 0.002.
    assert m.wedging_angle_rad(0.001, 0.5) == pytest.approx(0.002)
    assert math.degrees(m.wedging_angle_rad(0.001, 0.5)) == pytest.approx(0.1146, abs=1e-4)
    assert math.degrees(m.wedging_angle_rad(0.002, 0.5)) == pytest.approx(0.229, abs=1e-3)


def test_lambda_and_limits_by_hand():
    # l = 12.7 mm, r = 12.7 mm, μ = 0.5: λ = 12.7 / (2·12.7·0.5) = 1
    assert m.lam(12.7, 12.7, 0.5) == pytest.approx(1.0)
    # Fx/Fz < λ/(μ(1+λ)) = 1/(0.5·2) = 1, and eq. 3.4: < 1/μ = 2 → 1
    assert m.force_ratio_limit(12.7, 12.7, 0.5) == pytest.approx(1.0)
    # deep in the hole eq. 3.4 (1/μ) binds: λ = 10 → 10/(0.5·11) = 1.818 < 2
    assert m.force_ratio_limit(127.0, 12.7, 0.5) == pytest.approx(10 / 5.5)
    assert m.moment_ratio_limit(12.7, 12.7, 0.5) == pytest.approx(1.0)


def test_jamming_condition():
    # λ = 1: M/(r Fz) + 0.5·2·Fx/Fz < 1
    assert not m.jams(fx=0.4, fz=10, m=0.0, engaged_mm=12.7, peg_r_mm=12.7, mu=0.5)
    assert m.jams(fx=12, fz=10, m=0.0, engaged_mm=12.7, peg_r_mm=12.7, mu=0.5)
    assert m.jams(fx=0, fz=10, m=127.0 * 1.1, engaged_mm=12.7, peg_r_mm=12.7, mu=0.5)   # M/(rFz) = 1.1 > λ
    assert m.jams(fx=0, fz=0, m=0, engaged_mm=12.7, peg_r_mm=12.7, mu=0.5)


def test_two_point_depth():
    # D - d = 0.033 mm over 1° = 0.017453 rad → 1.891 mm
    assert m.two_point_depth_mm(25.460, 25.427, 1.0) == pytest.approx(0.033 / math.radians(1.0))


def test_thresholds_reproduce_the_thesis_2n():
    th = m.insertion_thresholds(25.460, 25.427, 0.5, 8.0, 1.0, 20.0)
    assert th.fz_th1_n == 8.0 and th.fz_th2_n == 4.0
    # λ = 1.891/12.7135 = 0.1487; Fx/Fz < λ/(μ(1+λ)) = 0.2589 → 2.07 N (Appendix G used 2 N)
    lam = 1.8908 / (2 * 12.7135 * 0.5)
    assert th.fx_th_n == pytest.approx(8 * lam / (0.5 * (1 + lam)), rel=1e-3)
    assert th.fx_th_n == pytest.approx(2.07, abs=0.01)
    # M/(r Fz) < λ → M = 0.1487 · 0.0127135 m · 8 N = 0.0151 N·m
    assert th.mx_th_nm == pytest.approx(lam * 0.0127135 * 8, rel=1e-3)
