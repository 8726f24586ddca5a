"""FORCE_FIT's interference model in a standalone scene: force against depth per Lamé, the seat, the faults."""
import dataclasses
import math

import mujoco
import numpy as np
import pytest

from runtime.sim.contacts.press import PressFit, PressFitSpec, press
from runtime.sim.contacts.scene import standalone_spec, warnings

# DOWEL1 (steel, 6.012 mm) into BLOCKS_SIDE8's PE-HD bush (6.000 mm bore, 8 mm outside), shoulder at 12 mm.
DOWEL = PressFitSpec(d_mm=6.0, interference_mm=0.012, hub_outer_mm=8.0, e_pin_mpa=210000.0, nu_pin=0.3,
                     e_hub_mpa=1000.0, nu_hub=0.4, mu=0.2, shoulder_mm=12.0, hole_depth_mm=15.0, chamfer_mm=0.5)
STOP = 35.0                  # programs/examples/force_fit.tal


def scene(ps=DOWEL):
    spec = standalone_spec()
    fit = PressFit.add(spec, spec.worldbody.add_body(name="mouth"), ps)
    m = spec.compile()
    return m, mujoco.MjData(m), fit.bind(m)


@pytest.fixture(scope="module")
def full_press():
    m, d, fit = scene()
    return m, d, fit, press(m, d, fit, STOP, DOWEL.shoulder_mm)


def test_lame_pressure_for_equal_materials_is_the_textbook_form():
    steel = dataclasses.replace(DOWEL, e_hub_mpa=210000.0, nu_hub=0.3)
    d, D, E, delta = 6.0, 8.0, 210000.0, 0.012
    assert steel.pressure_mpa == pytest.approx(E * delta / (2 * d) * (1 - (d / D) ** 2), rel=1e-9)


def test_force_rises_linearly_with_depth_at_mu_p_pi_d(full_press):
    _, d, _, rec = full_press
    z, f = np.array(rec.depth_mm), np.array(rec.force_n)
    run = (z > DOWEL.chamfer_mm + 1.0) & (z < DOWEL.shoulder_mm - 1.0)
    slope = np.polyfit(z[run], f[run], 1)[0]
    expected = DOWEL.mu * DOWEL.pressure_mpa * math.pi * DOWEL.d_mm      # N/mm, independent of the model
    assert slope == pytest.approx(expected, rel=0.10)
    mid = np.argmin(abs(z - 8.0))
    assert f[mid] == pytest.approx(expected * (8.0 - DOWEL.chamfer_mm), rel=0.20)
    assert warnings(d) == {}


def test_the_shoulder_seats_with_a_jump_to_the_stop(full_press):
    _, _, _, rec = full_press
    z, f = np.array(rec.depth_mm), np.array(rec.force_n)
    assert rec.outcome == "ok" and rec.final.seated
    before = f[z < DOWEL.shoulder_mm - 0.05].max()
    assert before == pytest.approx(DOWEL.force_n(DOWEL.shoulder_mm), rel=0.10)
    assert f[-1] >= STOP and (f[-1] - before) > 10.0                        # the jump: 22 N to 35 N
    assert z.max() < DOWEL.shoulder_mm + 0.02                                 # the shoulder holds


def test_pin_stays_where_the_press_leaves_it(full_press):
    m, d, fit, rec = full_press
    m.actuator_gainprm[fit.ids["act"], 0] = 0.0
    m.actuator_biasprm[fit.ids["act"], :] = 0.0
    for _ in range(500):
        fit.update(m, d)
        mujoco.mj_step(m, d)
    assert fit.read(m, d).depth_mm == pytest.approx(rec.final.depth_mm, abs=0.01)


@pytest.mark.parametrize("change, stop, outcome", [
    (dict(), 15.0, "force_limit"),                  # FORCETHR below the 22 N the fit needs
    (dict(e_hub_mpa=2800.0, nu_hub=0.35), STOP, "force_limit"),   # a POM bush: 61 N
    (dict(tilt_deg=10.0), STOP, "cocked"),
    (dict(hole_depth_mm=10.0), STOP, "bottomed"),
])
def test_failure_modes_are_detected(change, stop, outcome):
    ps = dataclasses.replace(DOWEL, **change)
    m, d, fit = scene(ps)
    rec = press(m, d, fit, stop, ps.shoulder_mm, floor_mm=ps.hole_depth_mm)
    assert rec.outcome == outcome
    assert max(rec.force_n) < stop * 1.1                                      # nothing forced past the limit
    if outcome == "force_limit":
        assert rec.final.depth_mm < ps.shoulder_mm - 1.0
        assert ps.force_n(rec.final.depth_mm) == pytest.approx(stop, rel=0.1)
    assert warnings(d) == {}
