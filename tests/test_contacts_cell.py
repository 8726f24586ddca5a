"""The contact models built from the thesis cell's parts: what each predicts, and that it runs as predicted."""
from pathlib import Path

import mujoco
import pytest

from runtime.cellmodel import load_cell
from runtime.sim.contacts.bayonet import Bayonet, bayonet_from_cell, push_twist
from runtime.sim.contacts.press import PressFit, press, press_from_cell
from runtime.sim.contacts.scene import standalone_spec, warnings
from runtime.sim.contacts.snap import Snap, snap_from_cell, snap_on
from runtime.sim.contacts.thread import ScrewThread, run_down, thread_from_cell

CELL = load_cell(Path(__file__).resolve().parent.parent / "programs" / "cells" / "thesis.toml")
O, S = CELL.objects, CELL.sides
LIMIT = CELL.defaults.force_limit_n


def _scene(add):
    spec = standalone_spec()
    handle = add(spec, spec.worldbody.add_body(name="mouth"))
    m = spec.compile()
    return m, mujoco.MjData(m), handle.bind(m)


def test_dowel1_presses_under_force_fit_tal_s_35_n_and_seats():
    ps = press_from_cell(O["DOWEL1"], S["DOWEL1_SIDE1"], S["BLOCKS_SIDE8"])
    assert ps.interference_mm == pytest.approx(0.012)
    assert 15.0 < ps.force_n(ps.shoulder_mm) < 35.0 < LIMIT       # Lamé: ~22 N in the 8 mm PE-HD bush
    m, d, fit = _scene(lambda spec, b: PressFit.add(spec, b, ps))
    rec = press(m, d, fit, 35.0, 12.0)                             # programs/examples/force_fit.tal
    assert rec.outcome == "ok" and warnings(d) == {}


def test_clip1_snaps_onto_peg1_under_peg_retain_tal_s_40_n():
    ss = snap_from_cell(O["CLIP1"], S["CLIP1_SIDE1"], S["PEG1_SIDE2"])
    assert ss.undercut_mm == pytest.approx(0.5) and ss.strain < ss.permissible_strain
    assert ss.mating_force_n < 40.0
    m, d, snap = _scene(lambda spec, b: Snap.add(spec, b, ss))
    assert snap_on(m, d, snap, 40.0).outcome == "ok" and warnings(d) == {}


def test_cap1_locks_in_blocks_side10_as_push_twist_tal_asks():
    bs = bayonet_from_cell(O["CAP1"], S["CAP1_SIDE1"], S["BLOCKS_SIDE10"])
    assert bs.spring_force_at_depth_n < 10.0 and bs.twist_deg == 30.0
    m, d, bay = _scene(lambda spec, b: Bayonet.add(spec, b, bs))
    rec = push_twist(m, d, bay, 10.0, 30.0, 0.5)
    assert rec.outcome == "ok" and rec.final.locked and warnings(d) == {}


def test_bolt_seats_its_head_in_blocks_side6():
    ts = thread_from_cell(O["BOLT"], S["BOLT_SIDE1"], S["BLOCKS_SIDE6"], slip_torque_nm=2.0)
    assert ts.thread_length_mm < ts.hole_depth_mm                  # the head seats before the tip bottoms
    m, d, th = _scene(lambda spec, b: ScrewThread.add(spec, b, ts, start_mm=25.0))
    d.qpos[th.ids["qs"]] = 25.0e-3
    rec = run_down(m, d, th, 0.8, ts.seat_mm, push_n=5.0, speed_dps=720.0, floor_mm=ts.hole_depth_mm)
    assert rec.outcome == "ok" and rec.final.seated and warnings(d) == {}
    assert rec.final.torque_nm == pytest.approx(ts.torque_nm(rec.final.clamp_n), rel=0.10)
