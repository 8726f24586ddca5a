"""MULT_PEG_IN_HOLE in the simulator: the FORK's two pins into BLOCKS_SIDE7's two holes, with a
yaw about the hole axis sensed from Mz and the lateral force pair (runtime/control/yaw.py)."""
import numpy as np
import pytest

from runtime import plan as P
from runtime.control.params import InsertParams
from runtime.control.yaw import YawRule


class _IO:
    pin_lever_mm = 15.0


def _fork_insert(root):
    from tal.compiler import compile_file
    comp = compile_file(str(root / "programs" / "examples" / "mult_peg_in_hole.tal"))
    return next(p for p in comp.plan.primitives if isinstance(p, P.Insert))


def test_the_yaw_rule_turns_against_the_moment_and_only_for_a_pin_pattern(root):
    ins = _fork_insert(root)
    assert ins.pins == 2
    rule = YawRule.of(_IO(), ins)
    assert rule.mz_th_nm == pytest.approx(max(ins.mx_th_nm, ins.my_th_nm))
    w = np.zeros(6)
    w[5] = rule.mz_th_nm * 0.9
    assert rule.step(w) == 0.0                            # below the threshold: no turn
    w[5] = rule.mz_th_nm * 1.1                            # the part pushes the block's holes +z: turn it -z
    assert rule.step(w) == pytest.approx(-0.18)
    w[5] = -0.05
    assert rule.step(w) == pytest.approx(0.18)
    assert rule.pair_force_n(w) == pytest.approx(-0.05 / 0.03)      # each pin's share at 15 mm
    assert YawRule.of(_IO(), InsertParams()) is None                # one peg has no yaw
    one = type("One", (), {"pin_lever_mm": 0.0})()
    assert YawRule.of(one, ins) is None


def test_the_admittance_yaw_loop_is_bounded_per_cycle_and_in_all(root):
    rule = YawRule.of(_IO(), _fork_insert(root))
    w = np.zeros(6)
    w[5] = 1.0                                              # a huge moment
    d = rule.comply(w, 1 / 240)
    assert d == pytest.approx(-5.0 / 240)                   # the speed cap
    for _ in range(1000):
        rule.comply(w, 1 / 240)
    assert rule.turned_deg == pytest.approx(-2.5)           # never more than 2.5° in all


@pytest.mark.slow
@pytest.mark.parametrize("strategy", ["admittance", pytest.param("thesis", marks=pytest.mark.xfail(
    strict=True, reason="this draw ends MATFAIL lost_hole: the thesis's wedge recovery pulls the FORK out "
                        "(its bench figure, 13/16, has the same failure; the admittance is the strategy for two pins)"))])
def test_both_pins_go_in_with_a_yaw_error_within_5_um_in_each_hole(root, thesis_cell, strategy):
    from runtime.control import get_strategy
    from runtime.sim import scenes
    from runtime.sim.cell import SimCell
    ins = _fork_insert(root)
    sim = SimCell.from_cell(thesis_cell, seed=3, objects=["FORK"], holes=["BLOCKS_SIDE7"], sensor_noise_counts=0.5)
    m = sim.model
    pins = {m.geom(f"part_FORK_pin{k}").id for k in range(2)}
    holes = [{g for g in range(m.ngeom) if (m.geom(g).name or "").startswith(f"BLOCKS_SIDE7_{k}_")} for k in range(2)]
    worst, touched = [0.0, 0.0], [False, False]

    def hook(sample):
        d = sim.data
        for i in range(d.ncon):
            c = d.contact[i]
            if c.geom1 in pins or c.geom2 in pins:
                for k in range(2):
                    if c.geom1 in holes[k] or c.geom2 in holes[k]:
                        touched[k] = True
                        worst[k] = max(worst[k], -c.dist * 1e6)

    sim.reset(5)
    io = scenes.peg_over_hole(sim, "FORK_SIDE1", "BLOCKS_SIDE7", height_mm=1.0, offset_mm=(0.3, -0.2),
                              tilt_deg=(0.0, 0.5), grasp_yaw_deg=1.0)
    assert scenes.realised_error(io, 1.0)["yaw_deg"] == pytest.approx(-1.0, abs=0.05)
    r = get_strategy(strategy).run(io, ins, hook)
    assert r.ok, (r.failure, r.detail)
    assert sim.peg_depth_mm("FORK_SIDE1", "BLOCKS_SIDE7") == pytest.approx(ins.depth_mm, abs=0.3)
    assert all(touched) and max(worst) <= 5.0, worst            # both bores met, neither sunk into
    assert abs(scenes.realised_error(io, 1.0)["yaw_deg"]) < 0.1   # the yaw taken out
    assert r.corrections.yaw >= 1


def test_a_pin_on_the_face_is_found_by_turning_about_the_axis(root, thesis_cell):
    """A 0.69 mm lateral error and a 0.9° yaw (a draw of the ±0.5 mm / ±1° bench): one pin stands
    0.46 + 15·sin 0.9° = 0.70 mm across the pattern off its hole, beyond the 0.5 mm chamfer, and
    lands on the face. The one-peg slide and spiral lost the hole here (lost_hole after 12 s);
    the turn about the hole axis (admittance._pin_sweeps) finds the mouth and both pins go in."""
    from runtime.control import get_strategy
    from runtime.sim import scenes
    from runtime.sim.cell import SimCell
    ins = _fork_insert(root)
    sim = SimCell.from_cell(thesis_cell, seed=3, objects=["FORK"], holes=["BLOCKS_SIDE7"])
    sim.reset(7)
    io = scenes.peg_over_hole(sim, "FORK_SIDE1", "BLOCKS_SIDE7", height_mm=1.0, offset_mm=(0.52, 0.46),
                              tilt_deg=(0.0, 0.08), grasp_tilt_deg=(0.45, 0.0), grasp_yaw_deg=-0.9,
                              grasp_error_mm=(0.0, 0.0, 0.21))
    assert io.pin_pattern_mm == ((-15.0, 0.0), (15.0, 0.0))
    r = get_strategy("admittance").run(io, ins)
    assert r.ok, (r.failure, r.detail)
    assert r.corrections.search >= 1 and r.time_in("yaw_correction") > 0.0   # on the face, found by a turn
    assert sim.peg_depth_mm("FORK_SIDE1", "BLOCKS_SIDE7") == pytest.approx(ins.depth_mm, abs=0.3)
