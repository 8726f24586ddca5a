"""The simulated SIR-1: the same kinematics as the robot model, limits, compliance."""
import numpy as np
import pytest

from runtime.robots.sir1 import default_model
from runtime.sim import SimCell, scenes

import mujoco  # noqa: E402  (after runtime.sim, which guards MUJOCO_GL)


@pytest.fixture(scope="module")
def small(thesis_cell):
    return SimCell.from_cell(thesis_cell, seed=2, objects=["PEG3"], holes=["BLOCKS_SIDE4"])


def test_mujoco_chain_is_the_dh_model(small):
    """Body frames built from Table 4.1 give Sir1Model.fk's wrist frame."""
    rm = default_model()
    m, d = small.model, small.data
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(-150, 150, 5)
        d.qpos[small.arm_qpos_slots()] = np.radians(q)
        for j in small._arm.backlash:
            d.qpos[m.joint(j).qposadr[0]] = 0.0
        mujoco.mj_kinematics(m, d)
        want = np.asarray(rm.fk(q).matrix)
        got = small.hand_pose()
        assert np.allclose(got[:3, :3], want[:3, :3], atol=1e-9)
        assert np.allclose(got[:3, 3], want[:3, 3], atol=1e-6)
    small.reset()


def test_commands_are_clipped_inside_every_motor_range(small):
    rm = small.sir1
    q = small.command_joints_deg([200.0, 50.0, -40.0, 300.0, -400.0])
    assert not rm.joint_violations(q)
    nu = rm.coupling @ q
    for motor, v in zip(rm.motors, nu):
        assert motor.range_deg[0] <= v <= motor.range_deg[1]
    small.reset()


def test_servos_hold_the_commanded_pose_against_gravity(small):
    small.reset()
    q = small.sir1.ik(330.0, 0.0, -100.0, 0.0, 180.0)
    small.move_joints_deg(q, duration_s=1.0, settle_s=0.5)
    assert np.allclose(small.arm_joints_deg(), q, atol=0.01)
    assert small.warnings() == {}
    small.reset()


def _grip_shift(sim, force):
    """Grip point displacement (mm) under a steady force (N) at the grip point."""
    m, d = sim.model, sim.data
    sid, wb = m.site("grip").id, sim.flange_body()
    sim.advance(0.2)
    p0 = d.site_xpos[sid].copy()
    d.xfrc_applied[wb, :3] = force
    d.xfrc_applied[wb, 3:] = np.cross(d.site_xpos[sid] - d.xipos[wb], force)
    sim.advance(0.4)
    shift = (d.site_xpos[sid] - p0) * 1000.0
    d.xfrc_applied[wb] = 0.0
    return shift


def test_stiffness_at_the_hole_and_the_base_backlash(thesis_cell):
    """x and z meet the servos (tens of N/mm); y, across the arm, has the base
    joint's dead band first (§5.4.2), so it gives more than the servo alone."""
    sim = SimCell.from_cell(thesis_cell, seed=2, objects=["PEG3"], holes=["BLOCKS_SIDE4"])
    scenes.peg_over_hole(sim, "PEG3", "BLOCKS_SIDE4", height_mm=10.0)
    kx = 10.0 / _grip_shift(sim, np.array([10.0, 0, 0]))[0]
    kz = 10.0 / _grip_shift(sim, np.array([0, 0, 10.0]))[2]
    assert 10.0 < kx < 100.0 and 10.0 < kz < 100.0
    # y: from one stop of the dead band to the other and beyond
    _grip_shift(sim, np.array([0, -10.0, 0]))
    dy = _grip_shift(sim, np.array([0, 10.0, 0]))[1]
    play = 2 * np.radians(0.1) * 350.0             # the dead band at 350 mm from the base axis
    servo_only = 10.0 / (2000.0 / 0.35 ** 2) * 1e3
    assert dy > 0.8 * play + servo_only
    assert sim.warnings() == {}
