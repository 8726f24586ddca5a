"""The fastening verbs on the UR5e cell (programs/cells/thesis_ur5e.toml): no FS6-120A under the
fixture, the UR5e's own sensor at the flange. The contact models hang from the table the fixed
parts stand on, FasteningIO turns the flange reading into the side's frame, and the checker
warns of thresholds within 3σ of that sensor's noise (3.5 N, 0.2 N·m).

push_twist.tal's own thresholds (FORCETHR 10 N, TORQTHR 0.5 N·m, within 3σ of one reading: the check
warns) lock on the UR5e too: its early_stop at ~2° was the spring (9 N at the slot's floor) lifting
the lugs back up the entry leg when the twist let the push off to half at once (the UR5e's 500 Hz
admittance let it off within a few degrees); the twist now keeps the seat's push until the lugs are
under the horizontal leg's roof (runtime/verbs/push_twist.py)."""
import numpy as np
import pytest

from runtime import plan as P
from runtime.cellmodel import load_cell
from runtime.sim.contacts.snap import snap_from_cell
from tal.compiler import compile_text
from runtime.fastening_task import run_fastening
from tests.fastening_util import ROOT, THESIS, plan_task, run_task

UR5E = ROOT / "programs" / "cells" / "thesis_ur5e.toml"
SCREW = "SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. 0.8 Nm DEPTH.EQ. 30 mm\n"


def test_peg_retain_snaps_on_with_the_flange_sensor(tmp_path):
    cell = load_cell(str(UR5E))
    run = run_task(tmp_path, "PEG_RETAIN CLIP1 CLIP1_SIDE1 FIT PEG1_SIDE2 GUARDED FORCETHR.EQ. 40 N",
                   ["CLIP1", "PEG1"], plan_cell=cell, host=("PEG1", "BLOCKS_SIDE5", 40.0))
    assert run.result.ok, run.result.detail
    assert run.cycles()[-1]["model"]["snapped"] and run.events("retained")
    # the flange's reading, turned into the groove's frame, is the push on the clip: Bayer's W
    ss = snap_from_cell(cell.objects["CLIP1"], cell.sides["CLIP1_SIDE1"], cell.sides["PEG1_SIDE2"])
    f = np.array([c["axial_n"] for c in run.cycles("retain")])
    assert f[: len(f) - 5].max() == pytest.approx(ss.mating_force_n, rel=0.15)


def test_the_ur5e_screws_in_fewer_strokes_whose_turn_backs_go_by_waypoints():
    def plan(path):
        comp = compile_text(SCREW, "t.tal", cell=load_cell(str(path)))
        assert comp.ok, comp.report()
        return comp.plan.primitives
    sir1, ur5e = plan(THESIS), plan(UR5E)
    strokes = [[p for p in prims if type(p) is P.Screw] for prims in (sir1, ur5e)]
    assert len(strokes[1]) < len(strokes[0])                     # ±360° against ±175°
    assert max(p.turns for p in strokes[1]) * 360 > 700.0        # 720° less twice the margin
    groups, yaws = [], None           # each turn back's waypoints (between two strokes)
    for p in ur5e:
        if type(p) is P.MoveFree and p.why == "turn_back":
            yaws = [] if yaws is None else yaws
            yaws.append(p.pose[5])
        elif type(p) is P.Screw and yaws is not None:
            groups.append(yaws)
            yaws = None
    assert len(groups) == len(strokes[1]) - 1
    for g in groups:                  # each waypoint nearer than the other roll solution
        assert len(g) > 1 and np.abs((np.diff(g) + 180.0) % 360.0 - 180.0).max() <= 90.0


def test_thresholds_within_the_flange_sensors_noise_are_a_check_warning():
    comp = compile_text("PUSH_TWIST CAP1 CAP1_SIDE1 FIT BLOCKS_SIDE10 GUARDED FORCETHR.EQ. 10 N "
                        "ANGLE.EQ. 30 deg TORQTHR.EQ. 0.5 Nm\n", "t.tal", cell=load_cell(str(UR5E)))
    assert comp.ok
    assert "TORQTHR 0.5 N·m" in comp.report() and "within 3σ of the ur5e-ft sensor's noise" in comp.report()
    quiet = compile_text("PUSH_TWIST CAP1 CAP1_SIDE1 FIT BLOCKS_SIDE10 GUARDED FORCETHR.EQ. 10 N "
                         "ANGLE.EQ. 30 deg TORQTHR.EQ. 0.5 Nm\n", "t.tal", cell=load_cell(str(THESIS)))
    assert "sensor's noise" not in quiet.report()


def test_push_twist_tal_locks_with_its_own_thresholds(tmp_path):
    run = run_task(tmp_path, "PUSH_TWIST CAP1 CAP1_SIDE1 FIT BLOCKS_SIDE10 GUARDED FORCETHR.EQ. 10 N "
                   "ANGLE.EQ. 30 deg TORQTHR.EQ. 0.5 Nm", ["CAP1"], plan_cell=load_cell(str(UR5E)))
    assert run.result.ok, run.result.detail
    assert run.cycles()[-1]["model"]["locked"]
    twisted = run.events("twisted")[0]
    assert 27.0 < twisted["angle_deg"] < 36.0 and twisted["torque_nm"] >= 0.5     # at the end wall, not at ~2°


def test_push_twist_locks_with_thresholds_above_the_noise(tmp_path):
    run = run_task(tmp_path, "PUSH_TWIST CAP1 CAP1_SIDE1 FIT BLOCKS_SIDE10 GUARDED FORCETHR.EQ. 12 N "
                   "ANGLE.EQ. 30 deg TORQTHR.EQ. 0.7 Nm", ["CAP1"], plan_cell=load_cell(str(UR5E)))
    assert run.result.ok, run.result.detail
    assert run.cycles()[-1]["model"]["locked"]
    assert run.events("locked")[0]["pull_n"] >= 5.0          # held against the pull check


def _short_bolt_ur5e(tmp_path):
    text = UR5E.read_text()
    assert "thread_length = 30.0" in text
    path = tmp_path / "ur5e.toml"
    path.write_text(text.replace("thread_length = 30.0", "thread_length = 3.0"))
    return load_cell(str(path))


def test_screw_on_the_ur5e_holds_its_push_through_the_sensors_lag_and_noise(tmp_path):
    # the UR5e's host reads the mean of 25 readings (26 ms behind, 13 of its 2 ms cycles): the feed's gain
    # per cycle, tuned where the reading is one cycle old, rang there (the bolt lifted 1 mm off the mouth
    # and came back at 75 mm/s: 125 N, beyond the sensor's 50 N range); and its 0.04 N·m noise (σ) took
    # the slip rule's 0.08 N·m plateau before the thread caught: grasp_slip with the grasp's inf N·m
    cell = _short_bolt_ur5e(tmp_path)
    _, step, sides = plan_task(tmp_path, SCREW.replace("30 mm", "3 mm").strip(), cell)
    run = run_fastening(cell, step, sides, ["BOLT"], tmp_path / "trace.jsonl", sensor_noise_counts=1.0)
    assert run.result.ok, run.result.detail
    screw = run.cycles("screw")
    assert screw[-1]["model"]["advance_mm"] == pytest.approx(3.0, abs=0.05)       # the head seated
    starts = [e["t"] for e in run.events("stroke")]      # each stroke's push builds again from the regrasp
    push = [c["axial_n"] for c in screw if c["model"]["engaged"] and all(not 0 <= c["t"] - t < 0.1 for t in starts)]
    # F_d = 15 N (the contact force) ± 5 N: the reading's σ of 0.7 N and the feed's lag (it rang 0.5-25 N)
    assert 10.0 < min(push) and max(push) < 20.0, (min(push), max(push))
    assert 0.8 <= screw[-1]["axis_torque_nm"] <= 0.8 + 3 * 0.04
