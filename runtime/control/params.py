"""The parameters a strategy reads from the plan's ``Insert`` primitive.

Strategies read these attribute names from any object (runtime.plan.Insert or
this dataclass), so the plan stays the one source of truth; InsertParams is
the stand-in for tests and the bench.
"""
from __future__ import annotations

from dataclasses import dataclass

# The attribute names of the plan's Insert primitive that strategies read.
INSERT_FIELDS = (
    "obj", "peg_side", "hole_side", "depth_mm", "speed_mm_s", "fz_th1_n",
    "fz_th2_n", "fx_th_n", "fy_th_n", "mx_th_nm", "my_th_nm", "max_rep",
    "timeout_s", "force_limit_n", "torque_limit_nm", "moment_stop_nm", "strategy", "line",
)


@dataclass(frozen=True)
class InsertParams:
    """Defaults are the Appendix G listing's: thr = 8 N (Fz_th1), 4 N (Fz_th2),
    th = 2 N (Fx, Fy), 2.0 for the moments, j >= 3 repetitions; 20 mm depth
    from §5.4.1."""
    obj: str = "PEG1"
    peg_side: str = "PEG1_SIDE1"
    hole_side: str = "BLOCKS_SIDE4"
    depth_mm: float = 20.0
    speed_mm_s: float = 10.0
    fz_th1_n: float = 8.0
    fz_th2_n: float = 4.0
    fx_th_n: float = 2.0
    fy_th_n: float = 2.0
    # The listing compares Mx(), My() with 2.0; with a tip frame this is far
    # above what a 25 mm peg can build at 8 N (eq. 3.3 gives ~0.02 N·m): the
    # planner's Insert carries thresholds from eq. 3.3 (runtime/mechanics.py).
    mx_th_nm: float = 2.0
    my_th_nm: float = 2.0
    max_rep: int = 3
    timeout_s: float = 30.0
    force_limit_n: float = 60.0
    torque_limit_nm: float = 3.0
    moment_stop_nm: float = 0.0        # the instruction's TORQTHR (0: none)
    strategy: str = "thesis"
    line: int = 0
    # Geometry the admittance strategy scales with; the plan's Insert carries
    # the parts' own. Here: the thesis's operation 2, 1 mm chamfer.
    peg_d_mm: float = 25.427
    hole_d_mm: float = 25.460
    chamfer_mm: float = 1.0


# Used when a parameter object has no geometry, or 0 for it (a plan made without the parts' sizes).
GEOMETRY_DEFAULTS = {"peg_d_mm": 25.427, "hole_d_mm": 25.460, "chamfer_mm": 1.0}


def geometry(p, name: str) -> float:
    """A geometry field of the parameters, or its default."""
    value = getattr(p, name, None)
    # None or 0 (a plan made without the geometry) fall back to the thesis parts
    return float(GEOMETRY_DEFAULTS[name] if not value or value <= 0 else value)


def check_params(p) -> None:
    """Raise ValueError for parameters no strategy can work with."""
    missing = [n for n in INSERT_FIELDS if not hasattr(p, n)]
    if missing:
        raise ValueError(f"insert parameters lack {', '.join(missing)}")
    if p.depth_mm <= 0 or p.speed_mm_s <= 0 or p.timeout_s <= 0:
        raise ValueError("depth, speed and timeout must be positive")
    if not 0 < p.fz_th2_n <= p.fz_th1_n:
        raise ValueError("need 0 < Fz_th2 <= Fz_th1")
    if p.fz_th1_n >= p.force_limit_n:
        raise ValueError("Fz_th1 must be below the force limit")
    if p.max_rep < 1:
        raise ValueError("max_rep must be at least 1")
