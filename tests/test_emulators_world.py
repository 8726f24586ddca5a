"""The kinematic world and the shared world wrapper."""
import math
import threading

import pytest

from runtime.devices.sir1_protocol import DEFAULT_MOTION
from runtime.emulators.world import KinematicWorld, SharedWorld, World, make_world


def test_a_move_takes_the_motion_models_time():
    w = KinematicWorld(motion=DEFAULT_MOTION)
    delta, levels = (100, -40, 0, 0, 0, 0), (7,) * 6
    w.command_move(delta, levels)
    d = DEFAULT_MOTION.duration(delta, levels)
    assert w.arm_moving() and w.arm_steps() == (0,) * 6
    w.step_to(d / 2)
    mid = w.arm_steps()
    assert 0 < mid[0] < 100 and -40 <= mid[1] < 0     # each motor at its own rate
    w.step_to(d)
    assert not w.arm_moving() and w.arm_steps() == delta
    w.step_to(d + 10)
    assert w.arm_steps() == delta           # motors stop at the target


def test_motion_is_monotonic_and_never_overshoots():
    w = KinematicWorld(start_steps=(10, 0, 0, 0, 0, 0))
    w.command_move((-25, 0, 0, 0, 0, 7), (3,) * 6)
    last = w.arm_steps()
    for i in range(1, 200):
        w.step_to(i * 0.01)
        now = w.arm_steps()
        assert now[0] <= last[0] and now[0] >= -15
        assert now[5] >= last[5] and now[5] <= 7
        last = now
    assert last == (-15, 0, 0, 0, 0, 7)


def test_time_never_goes_back():
    w = KinematicWorld()
    w.step_to(2.0)
    w.step_to(1.0)
    assert w.t == 2.0


def test_a_second_move_starts_where_the_arm_is():
    w = KinematicWorld()
    w.command_move((50, 0, 0, 0, 0, 0), (7,) * 6)
    w.step_to(0.1)
    here = w.arm_steps()[0]
    w.command_move((-10, 0, 0, 0, 0, 0), (7,) * 6)
    w.step_to(100.0)
    assert w.arm_steps()[0] == here - 10
    assert w.moves == [(50, 0, 0, 0, 0, 0), (-10, 0, 0, 0, 0, 0)]


def test_wrench_is_zero_constant_or_programmed():
    w = KinematicWorld()
    assert w.wrench() == (0.0,) * 6
    w.set_wrench((1, 2, 3, 4, 5, 6))
    assert w.wrench() == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    w.set_wrench(lambda t, steps: (0, 0, -t, 0, 0, steps[0]))
    w.step_to(3.0)
    assert w.wrench() == (0, 0, -3.0, 0, 0, 0)


def test_shared_world_steps_to_its_clock_before_answering():
    now = [0.0]
    shared = SharedWorld(KinematicWorld(), clock=lambda: now[0])
    shared.command_move((20, 0, 0, 0, 0, 0), (7,) * 6)
    assert shared.arm_moving()
    now[0] = 100.0
    assert not shared.arm_moving() and shared.arm_steps()[0] == 20


def test_shared_world_serializes_calls():
    class Probe(KinematicWorld):
        inside = 0
        overlap = False

        def arm_steps(self):
            Probe.inside += 1
            Probe.overlap |= Probe.inside > 1
            for _ in range(1000):
                pass
            Probe.inside -= 1
            return super().arm_steps()

    shared = SharedWorld(Probe())
    threads = [threading.Thread(target=lambda: [shared.arm_steps() for _ in range(200)]) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not Probe.overlap


def test_world_interface_is_abstract_and_named():
    with pytest.raises(TypeError):
        World()                           # type: ignore[abstract]
    assert isinstance(make_world("kinematic"), KinematicWorld)
    with pytest.raises(ValueError, match="kinematic"):
        make_world("sim-that-does-not-exist")


def test_tip_speed_cap_holds_during_a_world_move():
    m = DEFAULT_MOTION
    w = KinematicWorld(motion=m)
    w.command_move((300, 600, 600, 200, 100, 0), (7,) * 6)
    dt, prev = 0.05, w.arm_steps()
    for i in range(1, 40):
        w.step_to(i * dt)
        now = w.arm_steps()
        tip = sum(abs(now[j] - prev[j]) * math.radians(m.deg_per_step[j]) * m.lever_mm[j] for j in range(5)) / dt
        # integer steps add at most one step per motor of rounding per interval
        slack = sum(math.radians(m.deg_per_step[j]) * m.lever_mm[j] for j in range(5)) / dt
        assert tip <= m.tip_speed_mm_s + slack
        prev = now
