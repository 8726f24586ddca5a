"""The UR5e in the simulator: its arm built from its own data, the force sensor at its flange,
the same plans as the SIR-1 run on it, the joints from its own IK."""
from pathlib import Path

import numpy as np
import pytest

from runtime import plan as P
from runtime.cellmodel import load_cell
from runtime.executor import ASMFREE, Executor
from runtime.sim.fs6 import FS6, UR5eFT
from tal.compiler import compile_text

ROOT = Path(__file__).resolve().parent.parent
UR5E_CELL = ROOT / "programs" / "cells" / "thesis_ur5e.toml"
SIR1_CELL = ROOT / "programs" / "cells" / "thesis.toml"
PEG3 = "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0"


def test_the_ur5e_sensor_reads_floats_with_its_precision_as_noise():
    rng = np.random.default_rng(3)
    ft = UR5eFT(noise=1.0, rng=rng)
    load = np.array([1.234567, -2.0, 3.0, 0.012345, 0.0, 0.0])
    rows = []
    for k in range(4000):
        ft.sample(load, k / 500.0)
        rows.append(ft.reading())
    rows = np.array(rows)
    assert rows.std(axis=0) == pytest.approx([3.5] * 3 + [0.2] * 3, rel=0.05)    # the datasheet's precision, 1σ
    assert rows.mean(axis=0)[:3] == pytest.approx(load[:3], abs=0.2)
    quiet = UR5eFT(rng=rng)
    quiet.sample(load, 0.0)
    assert np.array_equal(quiet.reading(), load)              # no resolution: nothing rounded
    fs6 = FS6(rng=rng)
    fs6.sample(load, 0.0)
    assert fs6.reading()[0] == pytest.approx(1.2)             # the FS6-120A still resolves to 0.1 N
    with pytest.raises(ValueError, match="1..500 Hz"):
        UR5eFT(rate_hz=1000.0)


def test_the_executor_hands_the_backend_the_plans_full_pose():
    """A yawed pose reaches the cell as it is planned (no 5-value SIR-1 hand pose on the way)."""
    from runtime.fake_backend import FakeBackend
    cell = load_cell(SIR1_CELL)
    fake = FakeBackend(cell)
    ex = Executor(cell, fake)
    pose = (100.0, 50.0, 200.0, 10.0, 20.0, 30.0)
    ex.run_step(P.Step(1, "move", (P.MoveFree(line=1, pose=pose, speed_mm_s=50.0),)))
    assert fake.moves == [pytest.approx(pose)]
    assert np.allclose(fake.flange(), P.pose_matrix(pose), atol=1e-9)


def test_thresholds_below_the_ur5e_sensors_noise_are_a_warning():
    """Whitney's moment thresholds for PEG3 (0.015 N·m) are under the UR5e sensor's 0.2 N·m of noise
    even as the host's mean of 25 readings (0.04 N·m), its force thresholds (2.07 N) are not (0.7 N);
    under the FS6-120A's 0.1 N resolution they are fine. The UR5e cell's own strategy (its [defaults]
    strategy, wrist) takes its deadbands from the noise and uses none of them: no warning there."""
    for cell, strategy, warned in (("thesis_ur5e", " STRATEGY.EQ. ADMITTANCE", True),
                                   ("thesis_ur5e", " STRATEGY.EQ. THESIS", True),
                                   ("thesis_ur5e", "", False), ("thesis", "", False)):
        comp = compile_text(f'CELL "cells/{cell}.toml"\n{PEG3}{strategy}\n', str(ROOT / "programs" / "x.tal"))
        assert comp.ok
        noise = [d for d in comp.diagnostics if "below the ur5e-ft sensor's precision" in d.message]
        assert bool(noise) == warned, [d.message for d in comp.diagnostics]
        if warned:
            assert noise[0].severity == "warning" and "Mx 0.015 N·m" in noise[0].message and "Fx" not in noise[0].message and noise[0].span.line == 2


@pytest.fixture(scope="module")
def peg3_ur5e():
    pytest.importorskip("mujoco")
    from runtime.sim.backend import SimBackend
    from runtime.sim.cell import SimCell
    comp = compile_text(f'CELL "cells/thesis_ur5e.toml"\n{PEG3}\n', str(ROOT / "programs" / "ur5e_peg3.tal"))
    assert comp.ok, comp.report()
    sim = SimCell.from_cell(comp.cell, seed=0, objects=["PEG3"], holes=["BLOCKS_SIDE4"])
    return comp, SimBackend(comp.cell, sim=sim)


def test_the_ur5e_cell_builds_its_own_arm_and_a_flange_sensor(peg3_ur5e):
    comp, backend = peg3_ur5e
    sim = backend.sim
    assert sim.robot.kind == "ur5e" and sim.sir1 is None and sim.flange_sensor
    assert len(sim.arm_joints_deg()) == 6 and sim.sensor.rate_hz == 500.0 and backend.cycle_s == 1 / 500
    assert np.allclose(sim.arm_joints_deg(), sim.robot.home_joints_deg, atol=1e-9)
    # the MuJoCo flange is where the UR5e's own FK puts it
    assert np.allclose(sim.hand_pose(), sim.robot.forward(sim.arm_joints_deg()), atol=1e-6)
    assert "fs6_120a" not in [sim.model.body(b).name for b in range(sim.model.nbody)]


def test_a_plans_pose_gets_its_joints_from_the_cells_robot(peg3_ur5e):
    """The same kind of plan on both cells: each backend asks its own robot for the joints."""
    comp, backend = peg3_ur5e
    move = next(p for p in comp.plan.primitives if isinstance(p, P.MoveFree))
    backend.sim.reset()
    backend.move_flange(P.pose_matrix(move.pose), move.speed_mm_s, 48.0)
    q = backend.sim.joint_targets_deg()
    assert len(q) == 6
    assert np.allclose(backend.flange(), P.pose_matrix(move.pose), atol=1e-6)      # the UR5e's FK of its IK
    assert np.allclose(q, backend.sim.robot.nearest(P.pose_matrix(move.pose), q).joints_deg, atol=1e-9)
    assert backend.snapshot()["steps"] is None                                    # no motor steps on a UR5e
    backend.sim.reset()


def test_pressing_down_reads_negative_fz_at_the_flange_as_under_the_fixture(peg3_ur5e):
    """The flange sensor reads the load the gripper puts on the flange; the mating IO turns it
    into the wrench the peg exerts on the hole's part, as the fixture sensor reads it."""
    from runtime.sim import scenes
    _, backend = peg3_ur5e
    sim = backend.sim
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", "BLOCKS_SIDE4", height_mm=0.5, offset_mm=(4.0, 0.0))
    for _ in range(600):                  # down at 2.5 mm/s onto the chamfer and the block's top
        io.move(0.0, 0.0, -0.005)
        if io.wrench()[2] < -10.0:
            break
    for _ in range(50):                   # hold there: the period's mean is the load now
        io.move(0.0, 0.0, 0.0)
    w = io.wrench()
    assert w[2] < -5.0, w
    assert w[4] > 0.0, w                  # the contact is on the tip's +x side: My about the tip > 0, as on the SIR-1
    assert float(np.linalg.norm(w[:3])) == pytest.approx(sim.contact_force_n(), rel=0.1, abs=0.5)
    assert sim.sensor_wrench("BLOCKS_SIDE4")[:3] == pytest.approx(w[:3], abs=1e-6)  # one rotation, one sign
    sim.reset()


def _plans_insertion(comp, backend, depth_mm, strategy=None):
    """The plan's guarded contact and INSERT (to depth_mm), from PEG3 held 0.3 mm off the hole's axis;
    by the cell's own strategy (its [defaults] strategy: wrist) unless `strategy` names one."""
    import dataclasses
    from runtime.sim import scenes
    sim = backend.sim
    sim.reset(seed=0)
    step = comp.plan.steps[0]
    i = next(k for k, p in enumerate(step.primitives) if isinstance(p, P.MoveGuarded))
    mating = tuple(dataclasses.replace(p, depth_mm=depth_mm) if isinstance(p, P.Insert) else p
                   for p in step.primitives[i:] if isinstance(p, (P.MoveGuarded, P.Insert)))
    scenes.peg_over_hole(sim, "PEG3_SIDE1", "BLOCKS_SIDE4", height_mm=3.0, offset_mm=(0.3, 0.0))
    r = Executor(comp.cell, backend, strategy=strategy).run_step(P.Step(step.line, step.source, mating))
    assert r.robstate == ASMFREE, (r.failure, r.detail)
    assert r.depth_mm == pytest.approx(depth_mm, abs=0.05) and r.strategy == (strategy or "wrist")
    assert sim.peg_depth_mm("PEG3_SIDE1", "BLOCKS_SIDE4") > depth_mm - 1.0       # really in the hole
    assert len(backend.snapshot()["joints_deg"]) == 6
    sim.reset()
    return r


def test_the_plans_insertion_runs_on_the_ur5e(peg3_ur5e):
    """8 mm of it (the whole program is tests/test_examples_run.py's, on both cells)."""
    r = _plans_insertion(*peg3_ur5e, depth_mm=8.0)
    assert 0.5 < r.peak_force_n < 10.0


@pytest.mark.slow
def test_the_ur5e_insertion_does_not_chatter_at_500_hz(peg3_ur5e):
    """The 500 Hz loop keeps the admittance gain per second of 240 Hz: with 240 Hz's gain per
    cycle the readings lag the command by more than a cycle, and this took 40 s and 22 N."""
    r = _plans_insertion(*peg3_ur5e, depth_mm=20.0, strategy="admittance")
    assert r.peak_force_n < 10.0 and r.time_s < 8.0            # 20 mm at 5 mm/s
