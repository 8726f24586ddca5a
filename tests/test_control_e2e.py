"""Both strategies end to end on the quasi-static peg-in-hole (C = 0.0013,
μ = 0.5, 1 mm chamfer), 5 mm deep to stay quick."""
import pytest

from runtime.control import get_strategy
from runtime.control.params import InsertParams
from runtime.control.quasistatic import QuasiStaticPegHole

# Moment thresholds from eq. 3.3 for these parts (what the planner computes).
P = InsertParams(depth_mm=5.0, mx_th_nm=0.015, my_th_nm=0.015, timeout_s=10.0)


def insert(name, params=P, **errors):
    io = QuasiStaticPegHole(**errors)
    phases = []
    r = get_strategy(name).run(io, params, lambda s: phases.append(s.phase))
    return io, r, phases


@pytest.mark.parametrize("name", ["thesis", "admittance"])
@pytest.mark.parametrize("errors", [{}, {"offset_mm": (0.0, 0.6)}, {"tilt_deg": (0.0, 1.0)}],
                         ids=["aligned", "offset", "tilted"])
def test_small_errors_insert(name, errors):
    io, r, phases = insert(name, **errors)
    assert r.ok, r.detail
    assert io.true_depth_mm() > 4.5                   # really in, not just commanded
    assert r.peak_force_n < 25.0
    assert phases[-1] == "done"


def test_thesis_corrects_the_tilt_with_angular_steps():
    _, r, phases = insert("thesis", tilt_deg=(0.0, 1.0))
    assert r.corrections.angular >= 1
    assert "angular_correction" in phases


def test_two_degrees_wedges_the_thesis_but_not_the_admittance_strategy():
    # θ = 2° ≫ C/μ: the thesis pulls back and shakes, comes down on the same
    # wedge, and loops until TOUT; the tilt alignment turns the peg straight.
    _, thesis, _ = insert("thesis", InsertParams(depth_mm=5.0, mx_th_nm=2.0, my_th_nm=2.0,
                                                 timeout_s=2.0), tilt_deg=(0.0, 2.0))
    assert thesis.failure == "timeout"
    assert thesis.corrections.wedge_recovery >= 3
    io, adm, _ = insert("admittance", tilt_deg=(0.0, 2.0))
    assert adm.ok and io.true_depth_mm() > 4.5
    assert adm.peak_force_n < 25.0


# Slow: 55 CPU s, the quasi-static model's force balance iterating ~580 times a cycle while the rim
# slides on the face (runtime/control/quasistatic.py _balance). The search itself is in the default
# suite: test_control_admittance.py::test_peg_on_the_face_searches_towards_the_hole.
@pytest.mark.slow
def test_peg_beside_the_chamfer():
    # 1.2 mm off: the rim lands on the top face.  The thesis finds no lateral
    # force, takes it for a wedge and pulls out: lost hole.  The admittance
    # strategy reads where the rim touches and slides the other way.
    _, thesis, _ = insert("thesis", offset_mm=(1.2, 0.0))
    assert thesis.failure == "lost_hole"
    io, adm, phases = insert("admittance", offset_mm=(1.2, 0.0))
    assert adm.ok and adm.corrections.search == 1 and "search" in phases
    assert io.true_depth_mm() > 4.5


def test_it_is_the_tilt_alignment_that_gets_the_two_degree_peg_in():
    from runtime.control.admittance import AdmittanceGains, AdmittanceInsert
    io = QuasiStaticPegHole(tilt_deg=(0.0, 2.0))
    r = AdmittanceInsert(AdmittanceGains(max_tilt_deg=0.0)).run(io, P)
    # without it the peg stays out; it gives up as wedged after 40 reliefs without progress, so the
    # plan's timeout may end it first
    assert not r.ok and r.failure in ("wedge", "timeout") and io.true_depth_mm() < 3.0
