"""The moving conveyor (thesis §2.2, §6): the cell model's [conveyor], GNT with velocity and timestamp,
the belt in the simulator (seeded arrivals, riding, falling off or recirculating, capacity, the end
stop) and the tracking grasp (predict, servo to intercept, guarded close)."""
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from runtime import geometry as G
from runtime.cellmodel import CellModelError, loads_cell
from runtime.conveyor import Grant, belt_direction
from runtime.sim.backend import SimBackend
from runtime.sim.cell import GRASP_CAPTURE_MM, SimCell
from runtime.sim.tracking import lateral_error_mm

PEG = "PEG3"


def belt_of(cell, **kw):
    return dataclasses.replace(cell, conveyor=dataclasses.replace(cell.conveyor, **kw))


def backend(cell, seed=0):
    sim = SimCell.from_cell(cell, seed=seed, objects=[PEG, "PEG1"], holes=[])    # no hole: faster steps
    return SimBackend(cell, sim=sim)


def fast(cell, **kw):
    """The thesis belt at 100 mm/s, fed at once: the same events, a third of the waiting."""
    return belt_of(cell, speed_mm_s=100.0, feed_interval_s=0.05, **kw)


def grasp_pose(cell, b, obj=PEG):
    """The flange over the granted pose as the executor computes it (the plan's grasp, corrected by GNT)."""
    from tal.compiler import compile_text
    from runtime import plan as P
    comp = compile_text(f'CELL "{cell.path}"\nSIMP_PEG_IN_HOLE {obj} {obj}_SIDE1 FIT BLOCKS_SIDE4 GUARDED\n', "t.tal")
    moves = [p for p in comp.plan.primitives if isinstance(p, P.MoveFree) and p.grant == obj]
    grant = b.request(obj)
    out = []
    for m in moves[:2]:                      # approach, grasp
        t = grant @ G.inverse(cell.object_in_base(obj)) @ P.pose_matrix(m.pose)
        out.append(t)
    return out


# ------------------------------------------------------------------ the cell model


def test_the_thesis_cell_has_a_moving_belt(thesis_cell):
    c = thesis_cell.conveyor
    assert c.given and c.moving and c.mode == "track"
    assert (c.speed_mm_s, c.length_mm, c.sense_at_mm, c.capacity, c.on_miss) == (30.0, 300.0, 250.0, 1, "fall_off")
    assert c.velocity_noise_mm_s == 0.05        # at 0.2 temp_support.tal's support was missed (README)


def _text(thesis_cell, table: str) -> str:
    text = open(thesis_cell.path).read()
    start, end = text.index("[conveyor]"), text.index("[defaults]")
    return text[:start] + table + "\n" + text[end:]


def test_without_a_conveyor_table_parts_are_presented_at_once(thesis_cell):
    cell = loads_cell(_text(thesis_cell, ""), "c.toml")
    assert not cell.conveyor.given and not cell.conveyor.moving
    assert not hasattr(SimBackend(cell, sim=SimCell.from_cell(cell, objects=[PEG], holes=[])), "x") \
        and SimBackend(cell, sim=SimCell.from_cell(cell, objects=[PEG], holes=[])).belt is None


@pytest.mark.parametrize("table, key, words", [
    ('[conveyor]\nmode = "crawl"', "conveyor.mode", "is not one of track, stop_at_end"),
    ("[conveyor]\nspeed = 0", "conveyor.speed", "greater than zero"),
    ("[conveyor]\nlength = 100\nsense_at = 150", "conveyor.sense_at", "must stand on the belt"),
    ("[conveyor]\ncapacity = 1.5", "conveyor.capacity", "whole"),
    ("[conveyor]\nbelt_speed = 3", "conveyor.belt_speed", "unknown key"),
    ('[conveyor]\non_miss = "vanish"', "conveyor.on_miss", "fall_off, recirculate"),
])
def test_bad_conveyor_values_are_errors_with_their_line(thesis_cell, table, key, words):
    text = _text(thesis_cell, table)
    with pytest.raises(CellModelError) as e:
        loads_cell(text, "c.toml")
    p = next(p for p in e.value.problems if p.key == key)
    assert words in p.message and p.line == text.splitlines().index(table.splitlines()[-1]) + 1


def test_a_grant_predicts_the_moving_part():
    pose = G.transform((0.0, 580.0, -227.5), np.eye(3))
    g = Grant(PEG, pose, (0.0, -30.0, 0.0), 10.0)
    assert g.moving and g.speed_mm_s == 30.0
    assert np.allclose(g.at(12.0)[:3, 3], (0.0, 520.0, -227.5))
    at, t = g.at_pick((5.0, 330.0, -227.5))        # 250 mm downstream, the sideways offset does not count
    assert t == pytest.approx(10.0 + 250 / 30) and np.allclose(at[:3, 3], (0.0, 330.0, -227.5))
    still = Grant(PEG, pose)
    assert not still.moving and still.time_at((0, 0, 0)) == 0.0 and np.allclose(still.at(99.0), pose)


# ------------------------------------------------------------------ the belt in the simulator


def test_a_requested_part_is_fed_conveyed_and_located_with_velocity_and_timestamp(thesis_cell):
    b = backend(thesis_cell)
    c = thesis_cell.conveyor
    b.request(PEG)
    g = b.grants[PEG]
    fed = next(e["t"] for e in b.belt.events if e["event"] == "fed")
    # the presence sensor 250 mm before the pick point, 50 mm from the feeder at 30 mm/s; GNT 0.5 s later
    t_img = fed + (c.length_mm - c.sense_at_mm) / c.speed_mm_s
    assert abs(g.t_s - t_img) <= c.time_noise_s + b.cycle_s
    assert b.time_s() == pytest.approx(t_img + c.locate_time_s, abs=2 * b.cycle_s)
    v_true = c.speed_mm_s * belt_direction(thesis_cell.T_C_B.matrix())
    assert np.linalg.norm(np.asarray(g.velocity_mm_s) - v_true) <= c.velocity_noise_mm_s + 1e-9
    # the position within the part's noise of where it truly was at the image
    truth = b.belt.pose(PEG)[:3, 3] - v_true * (b.time_s() - t_img)
    noise = thesis_cell.objects[PEG].location.noise_mm
    assert np.linalg.norm(g.pose[:3, 3] - truth) <= noise + c.speed_mm_s * (c.time_noise_s + b.cycle_s) + 0.01
    info = b.grant_info(PEG)
    assert info["velocity_mm_s"] == pytest.approx(list(g.velocity_mm_s), abs=1e-3) and "t_pick" in info


def test_arrivals_and_poses_are_seeded(thesis_cell):
    def arrival(seed):
        b = backend(thesis_cell, seed)
        b.request(PEG)
        return b.grants[PEG].t_s, tuple(np.round(b.grants[PEG].pose[:3, 3], 6))
    assert arrival(3) == arrival(3) and arrival(3) != arrival(4)


def test_a_part_nobody_grasps_falls_off_the_end_and_is_fed_again(thesis_cell):
    cell = fast(thesis_cell)
    b = backend(cell)
    c = cell.conveyor
    b.request(PEG)
    t_pick = b.grant_info(PEG)["t_pick"]
    b.wait(t_pick + c.run_out_mm / c.speed_mm_s - b.time_s() - 0.1)
    assert PEG in b.belt.riders                      # still on the run-out
    b.wait(0.2)
    assert PEG not in b.belt.riders and b.sim.sim_object(PEG).state == "parked"
    assert [e["event"] for e in b.belt.events] == ["fed", "fell_off"] and b.belt.scrapped == 1
    b.request(PEG)                                    # the feeder has another
    assert [e["event"] for e in b.belt.events] == ["fed", "fell_off", "fed"]


def test_a_recirculated_part_comes_back_after_a_lap(thesis_cell):
    cell = fast(thesis_cell, on_miss="recirculate")
    b = backend(cell)
    c = cell.conveyor
    b.request(PEG)
    b.wait(b.grant_info(PEG)["t_pick"] + c.run_out_mm / c.speed_mm_s + 0.1 - b.time_s())
    assert b.belt.events[-1]["event"] == "recirculated" and b.belt.scrapped == 0
    back = b.belt.back_at[PEG]
    b.request(PEG)
    fed = [e["t"] for e in b.belt.events if e["event"] == "fed"]
    assert fed[1] >= back                            # not fed again before it is back at the feeder


def test_a_scene_reset_empties_the_belt(thesis_cell):
    """The changeover between products resets the scene (and MuJoCo's clock): nothing is left riding
    or coming round on a clock that went back."""
    cell = fast(thesis_cell, on_miss="recirculate")
    b = backend(cell)
    b.request(PEG)
    b.wait(b.grant_info(PEG)["t_pick"] + 1.0 - b.time_s())       # gone round: back at the feeder later
    assert PEG in b.belt.back_at
    b.request("PEG1")
    b.sim.reset()
    b.wait(0.1)
    assert not b.belt.riders and not b.belt.back_at
    t0 = b.time_s()
    b.request(PEG)                                   # fed at once, not after the old lap's end
    assert b.time_s() - t0 < 5.0


def test_the_belt_capacity_holds_back_the_next_feed(thesis_cell):
    cell = fast(thesis_cell)                         # capacity 1
    b = backend(cell)
    c = cell.conveyor
    b.request(PEG)
    t_gone = b.grant_info(PEG)["t_pick"] + c.run_out_mm / c.speed_mm_s
    b.request("PEG1")
    fed = [e for e in b.belt.events if e["event"] == "fed"]
    assert fed[1]["obj"] == "PEG1" and fed[1]["t"] >= t_gone - b.cycle_s
    b2 = backend(fast(thesis_cell, capacity=2))
    b2.request(PEG)
    b2.request("PEG1")
    fed = [e for e in b2.belt.events if e["event"] == "fed"]
    assert fed[1]["obj"] == "PEG1" and fed[1]["t"] < b2.grant_info(PEG)["t_pick"]
    assert len(b2.belt.riders) == 2


def test_stop_at_end_presents_the_part_stopped_at_the_end_of_the_belt(thesis_cell):
    cell = fast(thesis_cell, mode="stop_at_end")
    b = backend(cell)
    c = cell.conveyor
    pose = b.request(PEG)
    g = b.grants[PEG]
    fed = b.belt.events[0]["t"]
    assert not g.moving and b.time_s() == pytest.approx(fed + c.length_mm / c.speed_mm_s + c.locate_time_s,
                                                       abs=3 * b.cycle_s)
    # at the end stop (the scatter of before), and it stays there
    assert np.linalg.norm(pose[:3, 3] - cell.object_in_base(PEG)[:3, 3]) < 3.0
    where = b.sim.object_pose(PEG)[:3, 3]
    b.wait(2.0)
    assert np.linalg.norm(b.sim.object_pose(PEG)[:3, 3] - where) < 0.5 and PEG in b.belt.waiting


# ------------------------------------------------------------------ tracking and grasping


def test_the_arm_tracks_and_grasps_the_moving_part(thesis_cell):
    b = backend(thesis_cell)
    approach, grasp = grasp_pose(thesis_cell, b)
    b.move_flange(approach, 100.0, 100.0)
    b.move_flange(grasp, 100.0, 100.0)
    t_pick = b.grant_info(PEG)["t_pick"]
    assert b.time_s() < t_pick                       # the hand waits over the pick point
    assert b.grasp(PEG)
    info = b.tracked[-1]
    assert info["outcome"] == "grasped" and info["hand_early_s"] > 0
    assert info["close_start_s"] >= t_pick           # it closed once it moved with the part
    assert lateral_error_mm(b, PEG) < GRASP_CAPTURE_MM
    assert b.sim.held() == PEG and PEG not in b.belt.riders


def test_a_late_hand_catches_the_part_up(thesis_cell):
    b = backend(thesis_cell)
    approach, grasp = grasp_pose(thesis_cell, b)
    b.move_flange(approach, 100.0, 100.0)
    b.wait(b.grant_info(PEG)["t_pick"] - b.time_s() + 0.6)    # 18 mm past the pick point already
    b.move_flange(grasp, 100.0, 100.0)
    assert b.grasp(PEG) and b.tracked[-1]["hand_early_s"] < 0


def test_a_hand_beside_the_part_misses_it_objfail_and_the_part_falls_off(thesis_cell):
    b = backend(thesis_cell)
    approach, grasp = grasp_pose(thesis_cell, b)
    off = grasp.copy()
    off[0, 3] += 6.0                                                   # 6 mm across the belt
    b.move_flange(off, 100.0, 100.0)
    assert not b.grasp(PEG)
    assert "not between the jaws" in b.tracked[-1]["outcome"]
    b.wait(4.0)
    assert b.belt.events[-1]["event"] == "fell_off"


def test_a_hand_that_never_comes_sees_the_part_fall_off(thesis_cell):
    b = backend(thesis_cell)
    approach, grasp = grasp_pose(thesis_cell, b)
    b.move_flange(approach, 100.0, 100.0)
    b.wait(b.grant_info(PEG)["t_pick"] - b.time_s() + 2.5)    # 75 of the 80 mm run-out gone
    b.move_flange(grasp, 100.0, 100.0)
    assert not b.grasp(PEG)                          # OBJFAIL: gone while the hand came down, or as it chased
    assert b.belt.events[-1]["event"] == "fell_off" and b.sim.held() is None


@pytest.mark.slow
def test_a_matfail_puts_the_part_back_on_the_belt_which_carries_it_off_and_the_retry_gets_another(tmp_path, capsys):
    import json
    from cli_util import run_cli
    from runtime.trace import read_trace
    trace = tmp_path / "t.jsonl"
    peg = str(Path(__file__).resolve().parent.parent / "programs" / "peg_in_hole.tal")
    code, out, err = run_cli(["run", peg, "--inject", "5:matfail@100", "--json",
                              "--trace", str(trace)], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["ok"] and d["counts"]["tries"] == 2
    assert d["tries"][0]["recovery"]["returned"] == ["PEG3"]          # put back on the belt
    grants = [r for r in read_trace(trace) if r["event"] == "grant"]
    assert len(grants) == 2 and all(abs(g["velocity_mm_s"][1] + 30.0) < 1.0 for g in grants)
    # the put-back peg rode off the end before the feeder brought it again
    assert [e["event"] for e in grants[1]["belt"]] == ["fell_off", "fed"]


def test_the_presenter_waits_as_long_as_the_belt_takes(thesis_cell, still_cell):
    from runtime.conveyor import presentation_bound_s
    c = thesis_cell.conveyor
    # the worst REQ: a part riding off first (the capacity), the feeder's long tail, the whole ride
    assert presentation_bound_s(c) > 10 * c.feed_interval_s + (c.length_mm + c.run_out_mm) / c.speed_mm_s
    assert presentation_bound_s(still_cell.conveyor) == 10.0
