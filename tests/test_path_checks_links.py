"""The checker's sweep of the UR5e's links along the joint paths between planned poses, against
what stands in the cell (tal/link_sweep.py, called by tal/path_checks.py)."""
from pathlib import Path

import numpy as np
import pytest

from runtime import plan as P
from runtime.cellmodel import load_cell
from tal import link_sweep
from tal.path_checks import path_diagnostics

ROOT = Path(__file__).resolve().parent.parent
UR5E = ROOT / "programs" / "cells" / "thesis_ur5e.toml"
# reaching out past BLOCKS' far edge with the wrist low: the forearm crosses the block
# (the same joints tests/test_sim_collision_ur5e.py drives the simulated arm to)
ACROSS_THE_BLOCK = (0.0, -35.0, 80.0, -150.0, -90.0, 0.0)


@pytest.fixture(scope="module")
def cell():
    return load_cell(UR5E)


def _plan(cell, *joints):
    prims = tuple(P.MoveFree(line=2, pose=tuple(P.pose_of(cell.robot.forward(np.array(q, float)))),
                             speed_mm_s=100.0, why=why) for q, why in joints)
    return P.Plan("thesis_ur5e", "", steps=(P.Step(line=2, source="test", primitives=prims),))


def test_a_joint_path_that_lowers_the_forearm_onto_the_block_is_an_error_naming_both(cell):
    home = tuple(cell.robot.home_joints_deg)
    diags = path_diagnostics(cell, _plan(cell, (home, "transfer"), (ACROSS_THE_BLOCK, "position")), [])
    assert len(diags) == 1 and diags[0].severity == "error", [d.message for d in diags]
    msg = diags[0].message
    assert "UR5e's joint path from the transfer pose to the position pose runs into BLOCKS" in msg, msg
    assert "its forearm would be" in msg, msg


def test_the_same_reach_with_the_arm_raised_is_clean(cell):
    home = tuple(cell.robot.home_joints_deg)
    raised = (0.0, -60.0, 80.0, -110.0, -90.0, 0.0)
    assert path_diagnostics(cell, _plan(cell, (home, "transfer"), (raised, "position")), []) == []


def test_the_sweep_stops_at_the_first_touch_and_a_roll_moves_no_solid(cell):
    robot = cell.robot
    world = {"BLOCKS": cell.object_in_base("BLOCKS")}
    qa, qb = np.asarray(robot.home_joints_deg, float), np.array(ACROSS_THE_BLOCK)
    link, part, depth, q = link_sweep.sweep_hit(robot, world, cell, qa, qb)
    assert (link, part) == ("forearm", "BLOCKS") and 1.0 < depth < 20.0
    # the wrist 3's own roll turns its cylinder about its axis: nothing to sample
    rolled = qa + np.array([0, 0, 0, 0, 0, 170.0])
    assert link_sweep._sweep_bound_mm(robot, qa, rolled) == pytest.approx(0.0, abs=1e-9)


def test_the_shipped_examples_pass_the_links_sweep_on_the_ur5e_cell():
    from tal.compiler import compile_file
    for f in sorted((ROOT / "programs").glob("**/*.tal")):
        comp = compile_file(str(f), str(UR5E))
        assert not [d.message for d in comp.diagnostics if "joint path" in d.message], f


def test_the_check_follows_the_flip_station_where_the_plain_nearest_solution_hit_locpin1(monkeypatch):
    # flip_over.tal on the UR5e cell: the joints go on from the station's moves (runtime/flip.py,
    # the part landing where planned), the arm keeping its branches as the executor does: clean
    from tal.compiler import compile_file
    from runtime.robots.ur5e import Ur5e
    comp = compile_file(str(ROOT / "programs" / "examples" / "flip_over.tal"), str(UR5E))
    assert not [d.message for d in comp.diagnostics if "joint path" in d.message]
    lift = next(p for p in comp.plan.steps[0].primitives if getattr(p, "why", "") == "lift")
    moves = link_sweep.flip_moves(load_cell(UR5E), "WASHER10", P.pose_matrix(lift.pose))
    assert [why for why, _ in moves] == ["flip_over", "flip_turn", "flip_stand", "flip_back_off", "flip_over",
                                         "flip_approach", "flip_grasp", "flip_lift"]
    # with the plain nearest solution (the rule before move_joints) the check sees what the
    # simulator stopped on: after the regrasp the other shoulder branch, the elbow on LOCPIN1
    monkeypatch.setattr(Ur5e, "move_joints", Ur5e.nearest)
    msgs = [d.message for d in path_diagnostics(load_cell(UR5E), comp.plan, [])]
    assert any("from the flip_lift pose to the transfer pose runs into LOCPIN1" in m and "its elbow" in m
               for m in msgs), msgs
