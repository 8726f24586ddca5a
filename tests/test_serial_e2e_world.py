"""The MuJoCo world behind the emulators (runtime.emulators.sim_world), stepped
directly in simulated time: the arm follows the controller's counters, the
gripper stalls on a part or closes on nothing, the conveyor presents parts
and carries off what is left on it, the sensor's bias and frame are the
emulator's alone."""
import numpy as np
import pytest

from runtime import geometry as G
from runtime.emulators.cell import EmulatedCell
from runtime.emulators.sim_world import SimWorld
from runtime.emulators.world import WORLDS, make_world

OPEN = 250


@pytest.fixture(scope="module")
def cell(still_cell):
    """Parts lie still at the end of the belt, presented at once (the moving belt: its own tests below)."""
    return still_cell


def drive(world, steps, level=7, settle_s=0.3):
    """MOVE to absolute counters and run the world until the arm has settled."""
    now = world.arm_steps()
    delta = tuple(int(s) - n for s, n in zip(steps, now))
    world.command_move(delta, (level,) * 6)
    t = world.sim.time
    while world.arm_moving():
        t += 0.05
        world.run_until(t)
    world.run_until(t + settle_s)


def arm_steps_for(world, wrist_matrix):
    roll, pitch, _ = G.hand_roll_pitch(wrist_matrix[:3, :3])
    return world.robot.reach(*wrist_matrix[:3, 3], roll, pitch).steps


def test_registered_by_module_path_and_built_from_a_cell_path(cell):
    assert WORLDS["sim"] == "runtime.emulators.sim_world:SimWorld"
    w = make_world("sim", cell=cell.path, seed=2)
    assert isinstance(w, SimWorld) and w.tick_s > 0
    w.step_to(1.0)
    assert w.sim.time == pytest.approx(0.025, abs=w.sim.timestep)   # a bounded step: the lines never wait long
    assert w.arm_steps() == (0,) * 6              # soft home, gripper closed
    with pytest.raises(ValueError):
        SimWorld()


def test_the_simulated_arm_follows_the_counters(cell):
    w = SimWorld(cell, seed=1)
    target = (20, 300, 400, -30, 10, 0)
    drive(w, target)
    assert w.arm_steps() == target and not w.arm_moving()
    q = w.robot.steps_to_joints(target[:5])
    assert w.sim.joint_targets_deg() == pytest.approx(w.sim.clip_joints_deg(q), abs=1e-9)
    assert w.sim.arm_joints_deg() == pytest.approx(q, abs=0.05)     # the servos got there


def test_the_fixture_load_reaches_the_emulator_unbiased(cell):
    w = SimWorld(cell, seed=1)
    w.run_until(0.2)
    load = np.array(w.wrench())
    assert load == pytest.approx(w.sim.true_load(), abs=0.06)        # BLOCKS' weight, before any RB
    assert load[2] == pytest.approx(-cell.objects["BLOCKS"].mass_kg * 9.81, abs=0.2)
    assert np.all(w.sim.sensor.frame_point_m == 0)                         # CF is the emulator's, not the sim's


def test_the_conveyor_presents_and_refuses(cell):
    w = SimWorld(cell, seed=4)
    pose = w.present("PEG3")
    nominal = cell.object_in_base("PEG3")[:3, 3]
    assert len(pose) == 6 and np.linalg.norm(np.array(pose[:3]) - nominal) < 3.0
    assert w.sim.sim_object("PEG3").state == "placed"
    with pytest.raises(ValueError, match="not presented"):
        w.present("BLOCKS")


def test_the_gripper_stalls_on_the_part_and_closes_fully_on_nothing(cell):
    w = SimWorld(cell, seed=4)
    drive(w, (0, 0, 0, 0, 0, OPEN))                                 # griper.exe 250
    w.present("PEG3")
    obj = cell.objects["PEG3"]
    wrist = w.sim.object_pose("PEG3") @ obj.grasp.matrix() @ G.inverse(cell.tool.matrix())
    grasp = arm_steps_for(w, wrist)
    above = arm_steps_for(w, G.translate(0, 0, 45.0) @ wrist)
    drive(w, tuple(above) + (OPEN,))
    drive(w, tuple(grasp) + (OPEN,))
    drive(w, tuple(grasp) + (0,))                                   # close
    assert w.sim.held() == "PEG3" and w.grasps == ["PEG3"]
    assert w.arm_steps()[5] == pytest.approx(obj.diameter_mm / 0.3, abs=1.5)   # stalled on 25.4 mm
    drive(w, tuple(above) + (w.arm_steps()[5],))
    assert np.linalg.norm(w.sim.object_pose("PEG3")[:3, 3] - w.sim.hand_pose()[:3, 3]) < 80.0   # it came along
    drive(w, tuple(above) + (OPEN,), settle_s=0.6)                  # let go over the belt
    assert w.sim.held() is None
    assert w.sim.sim_object("PEG3").state == "parked"                  # the belt carried it off
    drive(w, tuple(above) + (0,))                                   # nothing between the fingers
    assert w.arm_steps()[5] == 0 and w.sim.held() is None


def test_the_world_serves_the_three_lines(cell):
    from runtime.devices.presenter import PresenterDriver
    from runtime.devices.sir1 import Sir1Driver
    with EmulatedCell(world=SimWorld(cell, seed=4), byte_timing=False) as emu:
        assert set(emu.devices) == {"arm", "sensor", "presenter"} and emu.tick_s > 0
        with PresenterDriver(emu.presenter_url, timeout_s=2.0) as pres, Sir1Driver(emu.arm_url) as arm:
            pose = pres.request("PEG3")
            assert np.linalg.norm(np.array(pose[:3]) - cell.object_in_base("PEG3")[:3, 3]) < 3.0
            assert arm.enter_host_mode().arm_ok and arm.read_steps() == (0,) * 6
        assert emu.errors() == []


def fast_belt(cell, **kw):
    import dataclasses
    return dataclasses.replace(cell, conveyor=dataclasses.replace(cell.conveyor, speed_mm_s=300.0,
                                                                  feed_interval_s=0.05, locate_time_s=0.1, **kw))


def test_the_world_presents_on_its_moving_belt_as_time_passes(thesis_cell):
    belt = fast_belt(thesis_cell)
    w = SimWorld(belt, seed=4)
    assert w.present("PEG3") is None                   # the belt takes time
    t, grant = 0.0, None
    while grant is None and t < 5.0:
        t += 0.05
        w.run_until(t)
        grant = w.grant("PEG3")
    assert len(grant) == 10
    v, age = np.array(grant[6:9]), grant[9]
    assert abs(np.linalg.norm(v) - 300.0) <= belt.conveyor.velocity_noise_mm_s + 1e-9
    assert belt.conveyor.locate_time_s - 0.06 <= age <= belt.conveyor.locate_time_s + 0.06
    # a host that cannot track: stopped at the end, the short GNT
    assert w.present("PEG1", stop=True) is None
    grant = None
    while grant is None and t < 10.0:
        t += 0.05
        w.run_until(t)
        grant = w.grant("PEG1")
    assert len(grant) == 6
    assert np.linalg.norm(np.array(grant[:3]) - thesis_cell.object_in_base("PEG1")[:3, 3]) < 3.0


def test_the_presenter_line_serves_the_moving_belt(thesis_cell):
    from runtime.devices.presenter import PresenterDriver
    belt = fast_belt(thesis_cell)
    with EmulatedCell(world=SimWorld(belt, seed=4), byte_timing=False) as emu:
        with PresenterDriver(emu.presenter_url, timeout_s=20.0) as pres:
            moving = pres.request("PEG3")
            stopped = pres.request("PEG1", stop=True)
        assert emu.errors() == []
    assert len(moving) == 10 and abs(np.linalg.norm(moving[6:9]) - 300.0) < 1.0 and moving[9] > 0
    assert len(stopped) == 6
