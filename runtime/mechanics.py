"""Peg-in-hole mechanics after Whitney (thesis §3.3, eq. 3.2–3.4).

    C = (R - r) / R                  clearance ratio
    θ2 < C / μ                       no wedging (eq. 3.2), radians
    M/(r Fz) + μ(1+λ) Fx/Fz < λ       no jamming (eq. 3.3), λ = l / (2 r μ)
    Fx / Fz < 1/μ                    no jamming (eq. 3.4)

with r the peg radius, R the hole radius, μ the friction coefficient and l
the engaged length. §5.2 of the thesis quotes 0.22° for C = 0.001, μ = 0.5;
C/μ is 0.002 rad = 0.115° there — 0.22° is the C = 0.002 case.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


def clearance_ratio(hole_d_mm: float, peg_d_mm: float) -> float:
    """C = (R - r)/R."""
    return (hole_d_mm - peg_d_mm) / hole_d_mm


def wedging_angle_rad(c: float, mu: float) -> float:
    """The largest tilt at two-point contact that cannot wedge (eq. 3.2)."""
    return c / mu


def lam(engaged_mm: float, peg_r_mm: float, mu: float) -> float:
    """Whitney's λ = l / (2 r μ)."""
    return engaged_mm / (2.0 * peg_r_mm * mu)


def jams(fx: float, fz: float, m: float, engaged_mm: float, peg_r_mm: float, mu: float) -> bool:
    """True when (Fx, Fz, M) violates eq. 3.3 or 3.4 (forces N, moment N·mm, lengths mm)."""
    if fz <= 0:
        return True
    lm = lam(engaged_mm, peg_r_mm, mu)
    return not (m / (peg_r_mm * fz) + mu * (1 + lm) * fx / fz < lm and fx / fz < 1.0 / mu)


def force_ratio_limit(engaged_mm: float, peg_r_mm: float, mu: float) -> float:
    """Largest Fx/Fz without jamming when M = 0 (eq. 3.3 and 3.4 together)."""
    lm = lam(engaged_mm, peg_r_mm, mu)
    return min(lm / (mu * (1 + lm)), 1.0 / mu)


def moment_ratio_limit(engaged_mm: float, peg_r_mm: float, mu: float) -> float:
    """Largest M/(r Fz) without jamming when Fx = 0 (eq. 3.3): λ."""
    return lam(engaged_mm, peg_r_mm, mu)


def two_point_depth_mm(hole_d_mm: float, peg_d_mm: float, tilt_deg: float) -> float:
    """Engaged length at which a peg tilted by `tilt_deg` first touches both sides.

    Small-angle geometry: the tilted peg spans the diametral clearance D - d
    over l·θ, so two-point contact starts at l = (D - d) / θ.
    """
    return (hole_d_mm - peg_d_mm) / math.radians(tilt_deg)


@dataclass(frozen=True)
class Thresholds:
    fz_th1_n: float
    fz_th2_n: float
    fx_th_n: float
    fy_th_n: float
    mx_th_nm: float
    my_th_nm: float
    engaged_mm: float       # the l at which eq. 3.3–3.4 were evaluated
    clearance_ratio: float
    wedging_deg: float


def insertion_thresholds(hole_d_mm: float, peg_d_mm: float, mu: float, fz_th1_n: float,
                         tilt_deg: float, depth_mm: float) -> Thresholds:
    """The force thresholds of the insertion algorithm (§5.3.3) from eq. 3.3–3.4.

    The jamming boundary is tightest at the shallowest two-point contact,
    which for the expected angular error `tilt_deg` happens at
    l = (D - d)/θ (capped at the insertion depth). There Fx/Fz and M/(r Fz)
    may not exceed the limits of eq. 3.3–3.4; the lateral and angular
    thresholds are those limits at Fz = Fz_th1. Fz_th2 = Fz_th1 / 2 keeps the
    ratio of the thesis's own program (Appendix G: 8 N and 4 N). For the
    thesis parts (D = 25.460, d = 25.427, μ = 0.5, 1°) this gives
    Fx_th ≈ 2.1 N — the 2 N that Appendix G used.
    """
    r = peg_d_mm / 2.0
    c = clearance_ratio(hole_d_mm, peg_d_mm)
    engaged = min(two_point_depth_mm(hole_d_mm, peg_d_mm, tilt_deg), depth_mm) if hole_d_mm > peg_d_mm else depth_mm
    engaged = max(engaged, 1e-3)
    fx = force_ratio_limit(engaged, r, mu) * fz_th1_n
    m_nm = moment_ratio_limit(engaged, r, mu) * (r / 1000.0) * fz_th1_n
    return Thresholds(fz_th1_n, fz_th1_n / 2.0, fx, fx, m_nm, m_nm, engaged, c,
                      math.degrees(wedging_angle_rad(c, mu)) if c > 0 else 0.0)
