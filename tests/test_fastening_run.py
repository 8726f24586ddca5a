"""SCREW, FORCE_FIT, PEG_RETAIN and PUSH_TWIST run physically in the simulated cell: each one's
signature against an independent formula, and each way it goes wrong ending MATFAIL with its kind,
the part left safe. The runs start at the task's position pose with the part held
(tests/fastening_util.py); the example programs run whole with `tal run` in the slow suite."""
import math

import numpy as np
import pytest

from runtime import plan as P
from runtime.cellmodel import load_cell
from runtime.sim.contacts.press import press_from_cell
from runtime.sim.contacts.snap import snap_from_cell
from runtime.sim.contacts.thread import thread_from_cell
from tal.compiler import compile_text
from tests.fastening_util import THESIS, cell_with, run_task

FIT = "FORCE_FIT DOWEL1 DOWEL1_SIDE1 FIT BLOCKS_SIDE8 GUARDED DEPTH.EQ. 12 mm"
SHORT_BOLT = ("thread_length = 30.0", "thread_length = 3.0")


def _safe(run):
    """After a failure: the recovery left nothing pushed and the arm free."""
    assert run.recovery is not None and run.recovery.force_n < 2.0, run.recovery


# ------------------------------------------------------------------ FORCE_FIT

def test_force_fit_seats_at_its_shoulder_with_lames_slope(tmp_path):
    run = run_task(tmp_path, FIT + " FORCETHR.EQ. 35 N", ["DOWEL1"])
    assert run.result.ok, run.result.detail
    cell = load_cell(str(THESIS))
    ps = press_from_cell(cell.objects["DOWEL1"], cell.sides["DOWEL1_SIDE1"], cell.sides["BLOCKS_SIDE8"])
    cyc = run.cycles("press_fit")
    z = np.array([c["depth_mm"] for c in cyc])
    f = np.array([c["axial_n"] for c in cyc])
    on = (z > ps.chamfer_mm + 1.0) & (z < ps.seat_mm - 1.0)
    slope = np.polyfit(z[on], f[on], 1)[0]
    # Lamé (Shigley §3-16) by hand: a 6.012 mm steel pin in a 6.000 / 8 mm PE-HD bush, μ 0.2
    d, D, delta = 6.0, 8.0, 0.012
    p = delta / (d * (((D**2 + d**2) / (D**2 - d**2) + 0.4) / 1000.0 + (1 - 0.3) / 210000.0))
    assert slope == pytest.approx(0.2 * p * math.pi * d, rel=0.10)        # dF/dL = μ·p·π·d
    assert 0.2 * p * math.pi * d == pytest.approx(1.90, abs=0.01)
    # the jump at the shoulder: from the fit's ~22 N to FORCETHR within half a millimetre
    seated = next(c for c in cyc if c["model"]["seated"])
    assert seated["axial_n"] < 0.8 * 35 and f[-1] >= 35 and z[-1] - seated["depth_mm"] < 0.8
    assert run.cycles("press_fit")[-1]["model"]["advance_mm"] == pytest.approx(ps.seat_mm, abs=0.02)


def test_force_fit_with_forcethr_below_the_fits_force_stops_at_force_limit(tmp_path):
    run = run_task(tmp_path, FIT + " FORCETHR.EQ. 10 N SPEED.EQ. 10 mm/s", ["DOWEL1"])
    r = run.result
    assert (r.robstate, r.failure) == ("MATFAIL", "force_limit"), r.detail
    cell = load_cell(str(THESIS))
    ps = press_from_cell(cell.objects["DOWEL1"], cell.sides["DOWEL1_SIDE1"], cell.sides["BLOCKS_SIDE8"])
    # stopped where the fit's force is FORCETHR, never pushed on through
    assert r.depth_mm == pytest.approx(ps.chamfer_mm + 10 / ps.slope_n_mm, abs=1.0)
    assert r.peak_force_n <= 10 * 1.1
    assert not any(c["model"]["seated"] for c in run.cycles())
    _safe(run)


def test_the_checker_warns_of_a_forcethr_below_the_fits_force_and_refuses_one_beyond_the_cell():
    cell = load_cell(str(THESIS))
    low = compile_text(FIT + " FORCETHR.EQ. 10 N\n", "t.tal", cell=cell)
    assert low.ok and any(d.severity == "warning" and "MATFAIL force_limit" in d.message for d in low.diagnostics)
    # a steel bush: Lamé's force is kilonewtons, beyond the 100 N force_limit
    steel = compile_text(FIT + " FORCETHR.EQ. 90 N\n", "t.tal",
                         cell=_edited(cell, "BLOCKS_SIDE8", youngs_modulus=210000.0, poisson=0.3))
    assert not steel.ok and "beyond what the cell can press" in steel.report()


def _edited(cell, side, **params):
    import dataclasses
    s = cell.sides[side]
    contact = tuple((k, params.get(k, v)) for k, v in s.contact)
    new = dataclasses.replace(s, contact=contact)
    sides = dict(cell.sides, **{side: new})
    o = cell.objects[s.obj]
    objects = dict(cell.objects, **{s.obj: dataclasses.replace(o, sides=dict(o.sides, **{side: new}))})
    return dataclasses.replace(cell, sides=sides, objects=objects)


# ------------------------------------------------------------------ SCREW

def test_screw_runs_down_in_strokes_and_tightens_to_iso_16047(tmp_path):
    cell = cell_with(tmp_path, SHORT_BOLT)
    run = run_task(tmp_path, "SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. 0.8 Nm DEPTH.EQ. 3 mm",
                   ["BOLT"], plan_cell=cell)
    assert run.result.ok, run.result.detail
    ts = thread_from_cell(cell.objects["BOLT"], cell.sides["BOLT_SIDE1"], cell.sides["BLOCKS_SIDE6"], 1e9)
    last = run.cycles("screw")[-1]
    # ISO 16047 / VDI 2230 with the clamp force of the joint (its stiffness times its compression)
    assert last["axis_torque_nm"] == pytest.approx(ts.torque_nm(last["model"]["clamp_n"]), rel=0.10)
    assert last["model"]["advance_mm"] == pytest.approx(3.0, abs=0.05)           # the head seated
    strokes = run.events("stroke")
    assert len(strokes) >= 2 and len([e for e in run.records if e.get("why") == "turn_back"]) == len(strokes) - 1
    # each stroke within the SIR-1's ±175° roll
    assert all(abs(c["joints_deg"][4]) <= 175.0 for c in run.cycles())
    run_down = [c for c in run.cycles("screw") if 0.5 < c["model"]["advance_mm"] < 2.5]
    lead = np.polyfit([c["model"]["turns"] for c in run_down], [c["model"]["advance_mm"] for c in run_down], 1)[0]
    assert lead == pytest.approx(1.5, rel=0.02)


def _short_screw_in_a_real_cell(tmp_path, *real_edits: tuple[str, str]):
    """SCREW of the 3 mm thread planned on the thesis cell, run in a real cell that differs by `real_edits`."""
    plan_cell = cell_with(tmp_path, SHORT_BOLT)
    (tmp_path / "real").mkdir()
    real = cell_with(tmp_path / "real", SHORT_BOLT, *real_edits)
    return run_task(tmp_path, "SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. 0.8 Nm DEPTH.EQ. 3 mm",
                    ["BOLT"], plan_cell=plan_cell, run_cell=real)


def test_screw_with_a_wrong_pitch_in_the_cell_spins_without_engaging(tmp_path):
    run = _short_screw_in_a_real_cell(tmp_path, ("thread_pitch = 1.5\njoint_stiffness",
                                                 "thread_pitch = 1.25\njoint_stiffness"))
    r = run.result
    assert (r.robstate, r.failure) == ("MATFAIL", "no_engagement"), r.detail
    assert not any(c["model"].get("engaged") for c in run.cycles())
    assert max(abs(c["axis_torque_nm"]) for c in run.cycles("screw")) < 0.1
    _safe(run)
    # regrasped in the assembly (the third stroke): let go where it rests on the mouth, turned back
    assert "BOLT" in run.recovery.released or "BOLT" in run.recovery.left


def test_a_bolt_gripped_askew_cross_threads_and_stops_short_of_its_depth(tmp_path):
    # 3° off the hole's axis in the fingers (the thread tolerates ~2°, thread.py): the flanks gall, the
    # torque reaches TORQTHR before the depth window; the tilt is the one the bolt really has at the mouth
    run = run_task(tmp_path, "SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. 0.8 Nm DEPTH.EQ. 3 mm",
                   ["BOLT"], plan_cell=cell_with(tmp_path, SHORT_BOLT), grasp_tilt_deg=3.0)
    r = run.result
    assert (r.robstate, r.failure) == ("MATFAIL", "cross_thread"), r.detail
    assert any(c["model"]["engaged"] for c in run.cycles("screw"))          # it caught, then jammed
    assert run.cycles("screw")[-1]["model"]["advance_mm"] < 3.0 - 0.5       # short of the seat
    assert max(abs(c["axis_torque_nm"]) for c in run.cycles("screw")) <= 0.8 * 1.15   # never beyond TORQTHR
    _safe(run)


def _paced_s() -> float:
    """The thesis cell's control cycle over its serial lines (tal bench's default conditions)."""
    from runtime.bench import SimTrialFactory
    return 1.0 / SimTrialFactory(cell_path=str(THESIS), peg="BOLT_SIDE1", hole_side="BLOCKS_SIDE6").conditions()["rate_hz"]


def test_screw_at_the_paced_rate_stops_within_one_percent_of_torqthr(tmp_path):
    # at the paced ~18.6 Hz loop a cycle at 60°/s turns 3.2°, which past seating (~0.016 N·m/°) would carry
    # the torque ~0.05 N·m past TORQTHR: the last turns are cut to land within 1 %
    run = run_task(tmp_path, "SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. 0.8 Nm DEPTH.EQ. 3 mm",
                   ["BOLT"], plan_cell=cell_with(tmp_path, SHORT_BOLT), cycle_s=_paced_s())
    r = run.result
    assert r.ok, r.detail
    assert run.cycles("screw")[-1]["model"]["advance_mm"] == pytest.approx(3.0, abs=0.05)    # the head seated
    torques = [c["axis_torque_nm"] for c in run.cycles("screw")]
    assert 0.8 <= torques[-1] <= max(torques) <= 0.8 * 1.01 + 0.002         # + the sensor's resolution


def test_a_bolt_held_high_in_the_fingers_tightens_with_its_depth_counted_from_the_catch(tmp_path):
    # held 0.6 mm higher than believed (beyond the thesis cell's ±0.5 mm grasp error along the axis): a good
    # joint, the head seated and tightened, whose encoders' depth is as much past DEPTH, beyond the ±0.5 mm
    # window: the window about the encoders' depth called it seated_deep (bench trials 1, 3, 11 at seed 1,
    # held 0.48-0.49 mm high, read 30.65 mm). Counted from where the thread caught, the grasp's error is out.
    run = run_task(tmp_path, "SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. 0.8 Nm DEPTH.EQ. 3 mm",
                   ["BOLT"], plan_cell=cell_with(tmp_path, SHORT_BOLT), axial_mm=-0.6, cycle_s=_paced_s())
    r = run.result
    assert r.ok, r.detail
    assert run.realised["axial_mm"] == pytest.approx(-0.6, abs=0.02)
    assert run.cycles("screw")[-1]["model"]["advance_mm"] == pytest.approx(3.0, abs=0.05)    # the head seated
    done = run.events("tightened")[0]
    assert done["encoders_mm"] > 3.5                                  # the old window's reading
    assert done["mouth_mm"] == pytest.approx(0.6, abs=0.05)           # the catch, where the grasp put it
    assert r.depth_mm == pytest.approx(3.0, abs=0.3)


@pytest.mark.parametrize("length,kind", [("2.0", "seated_high"), ("3.8", "seated_deep")])
def test_a_bolt_of_another_length_seats_outside_the_window(tmp_path, length, kind):
    # planned with the 3 mm thread; the real bolt is 2 (3.8) mm: its head seats short of (past) the window,
    # and the torque rises there as at a seat, within degrees: not a jam's rise over turns (the plan's
    # strokes turn DEPTH/pitch + 1: a 4 mm bolt runs out of them first, no_torque)
    run = _short_screw_in_a_real_cell(tmp_path, ("thread_length = 3.0", f"thread_length = {length}"))
    r = run.result
    assert (r.robstate, r.failure) == ("MATFAIL", kind), r.detail
    screw = run.cycles("screw")
    assert screw[-1]["model"]["advance_mm"] == pytest.approx(float(length), abs=0.05)        # seated there
    assert r.depth_mm == pytest.approx(float(length), abs=0.3)
    assert max(c["axis_torque_nm"] for c in screw) <= 0.8 * 1.01 + 0.002
    _safe(run)


def test_a_torque_limit_below_torqthr_in_the_real_cell_stops_before_passing_it(tmp_path):
    # planned for the 2 N·m torque_limit; the real cell stops |M| at the sensor at 0.8 N·m (the 5 N push
    # 68 mm off the sensor's axis adds ~0.34 N·m to the bolt's torque there; at the paced loop the guarded
    # contact alone reaches ~0.74 N·m): over-torque, never beyond it
    run = _short_screw_in_a_real_cell(tmp_path, ("torque_limit = 2.0", "torque_limit = 0.8"),
                                      ("screw_torque = 1.0", "screw_torque = 0.5"))
    r = run.result
    assert (r.robstate, r.failure) == ("MATFAIL", "torque_limit"), r.detail
    assert "a further turn would pass" in r.detail                  # the verb stopped, not the safety stop
    assert max(math.hypot(*c["wrench"][3:]) for c in run.cycles()) <= 0.8
    assert max(c["axis_torque_nm"] for c in run.cycles("screw")) < 0.8
    _safe(run)


def test_a_grasp_that_cannot_carry_torqthr_is_a_check_error(tmp_path):
    cell = cell_with(tmp_path, ("grip_force = 350.0", "grip_force = 100.0"))
    comp = compile_text("SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. 0.8 Nm DEPTH.EQ. 30 mm\n",
                        "t.tal", cell=cell)
    assert not comp.ok and "2·μ·F_grip·r = 0.500 N·m (μ 0.5 of the pads" in comp.report()   # 2·0.5·100 N·5 mm
    assert compile_text("SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED\n", "t.tal", cell=load_cell(str(THESIS))).ok   # 1 N·m default


def test_the_planner_keeps_every_stroke_within_the_roll_range():
    cell = load_cell(str(THESIS))
    comp = compile_text("SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. 0.8 Nm DEPTH.EQ. 30 mm\n",
                        "t.tal", cell=cell)
    screws = [p for p in comp.plan.primitives if type(p) is P.Screw]
    backs = [p for p in comp.plan.primitives if type(p) is P.MoveFree and p.why == "turn_back"]
    assert len(backs) == len(screws) - 1 and screws[-1].stroke == screws[-1].strokes == len(screws)
    assert sum(p.turns for p in screws) == pytest.approx(30 / 1.5 + 1.0, abs=0.01)
    assert max(p.turns for p in screws) * 360 <= 350.0 - 2 * 5.0 + 1e-6
    q = cell.robot.nearest(P.pose_matrix(backs[0].pose), cell.robot.home_joints_deg).joints_deg
    assert abs(abs(q[4]) - 170.0) < 1.0          # turned back to the far end of θ5's range, less the margin


# ------------------------------------------------------------------ PEG_RETAIN

RETAIN = "PEG_RETAIN CLIP1 CLIP1_SIDE1 FIT PEG1_SIDE2 GUARDED"
PEG1_HOME = ("PEG1", "BLOCKS_SIDE5", 40.0)       # on the hole's floor, where the inserted PEG1 ends up


def test_peg_retain_snaps_on_and_holds(tmp_path):
    run = run_task(tmp_path, RETAIN + " FORCETHR.EQ. 40 N", ["CLIP1", "PEG1"], host=PEG1_HOME)
    assert run.result.ok, run.result.detail
    cell = load_cell(str(THESIS))
    ss = snap_from_cell(cell.objects["CLIP1"], cell.sides["CLIP1_SIDE1"], cell.sides["PEG1_SIDE2"])
    cyc = run.cycles("retain")
    z = np.array([c["depth_mm"] for c in cyc])
    f = np.array([c["axial_n"] for c in cyc])
    k = int(np.argmax(f[: len(f) - 5]))
    assert f[k] == pytest.approx(ss.mating_force_n, rel=0.15)            # Bayer's W
    after = (z > z[k]) & (z < z[k] + 1.0)
    assert f[after].min() < 0.5 * f[k]                                   # the drop: more than half within 1 mm
    assert run.cycles()[-1]["model"]["snapped"]                         # latched by geometry
    assert run.events("retained")


def test_peg_retain_whose_force_limit_is_below_the_snap_force_ends_no_snap(tmp_path):
    run = run_task(tmp_path, RETAIN + " FORCETHR.EQ. 12 N", ["CLIP1", "PEG1"], host=PEG1_HOME)
    r = run.result
    assert (r.robstate, r.failure) == ("MATFAIL", "no_snap"), r.detail
    assert r.peak_force_n <= 12 * 1.15
    assert not any(c["model"]["snapped"] for c in run.cycles())
    _safe(run)


# ------------------------------------------------------------------ PUSH_TWIST

TWIST = "PUSH_TWIST CAP1 CAP1_SIDE1 FIT BLOCKS_SIDE10 GUARDED FORCETHR.EQ. 10 N TORQTHR.EQ. 0.5 Nm"


def test_push_twist_locks_and_holds_against_the_pull_check(tmp_path):
    run = run_task(tmp_path, TWIST + " ANGLE.EQ. 30 deg", ["CAP1"])
    assert run.result.ok, run.result.detail
    assert run.cycles()[-1]["model"]["locked"]
    locked = run.events("locked")[0]
    assert locked["pull_n"] >= 5.0 and locked["turn_back_nm"] >= 0.1
    push = run.cycles("push")
    spring = [c for c in push if 5.3 < c["model"]["advance_mm"] < 7.7]
    rate = np.polyfit([c["model"]["advance_mm"] for c in spring], [c["axial_n"] for c in spring], 1)[0]
    assert rate == pytest.approx(2.0, rel=0.15)                          # the cell model's spring
    stop = next(c for c in run.cycles("twist") if c["axis_torque_nm"] < -0.2)
    assert 25.0 < stop["model"]["angle_deg"] < 35.0                      # the end wall at the slot's 30°


def test_push_twist_with_the_wrong_angle_ends_early_stop(tmp_path):
    run = run_task(tmp_path, TWIST + " ANGLE.EQ. 60 deg", ["CAP1"])
    r = run.result
    assert (r.robstate, r.failure) == ("MATFAIL", "early_stop"), r.detail
    assert r.peak_torque_nm <= 0.5 * 1.2                                 # never forced past TORQTHR
    _safe(run)


def test_same_seed_same_result(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a = run_task(tmp_path / "a", FIT + " FORCETHR.EQ. 10 N SPEED.EQ. 10 mm/s", ["DOWEL1"], seed=7).result
    b = run_task(tmp_path / "b", FIT + " FORCETHR.EQ. 10 N SPEED.EQ. 10 mm/s", ["DOWEL1"], seed=7).result
    assert (a.depth_mm, a.peak_force_n, a.time_s) == (b.depth_mm, b.peak_force_n, b.time_s)
    assert math.isfinite(a.depth_mm)


def test_a_grasp_weaker_in_the_real_cell_slips_and_ends_grasp_slip(tmp_path):
    # planned for the 350 N gripper; the real one closes with 100 N: it carries 0.5 N·m, not 0.8
    run = _short_screw_in_a_real_cell(tmp_path, ("grip_force = 350.0", "grip_force = 100.0"))
    r = run.result
    assert (r.robstate, r.failure) == ("MATFAIL", "grasp_slip"), r.detail
    # about the bolt's axis: what the fingers carry (2·μ·F·r with the pads' μ 0.5: 0.5 N·m), never TORQTHR
    # (the result's peak torque is also |M| at the sensor, where the 5 N push 68 mm off its axis makes 0.39 N·m)
    assert max(abs(c["axis_torque_nm"]) for c in run.cycles("screw")) < 0.5 * 1.1
    # the part lagged the wrist (0 without a slip; the 20° window also winds up the roll servo and the clamp)
    assert run.cycles()[-1]["model"]["slip_deg"] > 2.0
    _safe(run)
