"""The real drivers against the emulators, over real ptys and TCP sockets."""
import threading
import time

import pytest
import serial

from runtime.devices import astek_protocol as ap
from runtime.devices import sir1_protocol as sp
from runtime.devices.astek import AstekDriver
from runtime.devices.errors import (DeviceDisconnected, DeviceError, DeviceTimeout, LimitExceeded,
                                    ProtocolError, StaleData)
from runtime.devices.sir1 import Sir1Driver
from runtime.emulators.cell import EmulatedCell
from runtime.emulators.world import KinematicWorld

T = 0.2   # driver timeout in these tests (byte timing is off)


@pytest.fixture(params=["pty", "tcp"])
def transport(request):
    return request.param


@pytest.fixture
def world():
    return KinematicWorld()


@pytest.fixture
def cell(transport, world):
    c = EmulatedCell(transport=transport, world=world, byte_timing=False).start()
    yield c
    c.close()
    assert c.errors() == []


def _arm(cell, **kw):
    return Sir1Driver(cell.arm_url, timeout_s=T, **kw).open()


def _fs(cell, **kw):
    return AstekDriver(cell.sensor_url, timeout_s=T, **kw).open()


# ------------------------------------------------------------------ SIR-1


def test_host_mode_read_and_relative_moves(cell, world):
    with _arm(cell) as arm:
        assert arm.enter_host_mode().arm_ok
        assert arm.read_steps() == (0,) * 6
        arm.set_speed(7)
        assert arm.move_steps((20, -30, 40, 5, -5, 10)) == (20, -30, 40, 5, -5, 10)
        assert arm.move_steps((-20, 0, 0, 0, 0, 0)) == (0, -30, 40, 5, -5, 10)   # relative
        assert arm.read_steps() == world.arm_steps() == (0, -30, 40, 5, -5, 10)
        assert world.moves == [(20, -30, 40, 5, -5, 10), (-20, 0, 0, 0, 0, 0)]
        assert arm.home() == (0,) * 6 and world.arm_steps() == (0,) * 6
        arm.pause(0.1)
        arm.teach()


def test_move_waits_for_the_motion_to_finish(cell, world):
    with _arm(cell) as arm:
        arm.set_speed(7)
        delta = (60, 0, 0, 0, 0, 0)
        arm.move_steps(delta)
        # when move_steps returns, the controller has reported the motors stopped
        assert not world.arm_moving() and world.arm_steps()[0] == 60
        assert world.t >= world.motion.duration(delta, (7,) * 6)


def test_speed_levels_reach_the_controller(cell):
    with _arm(cell) as arm:
        arm.set_speed((0, 1, 2, 3, 4, 5))
        assert cell.arm.levels[:6] == [0, 1, 2, 3, 4, 5]


def test_driver_refuses_a_move_beyond_the_limits_without_sending(cell, world):
    with _arm(cell) as arm:
        hi = arm.limits["B"][1]
        with pytest.raises(LimitExceeded) as e:
            arm.move_steps((hi + 1, 0, 0, 0, 0, 0))
        assert e.value.command == "M"
        assert world.moves == []


def test_controller_refuses_a_move_beyond_its_limits(transport, world):
    tight = dict(sp.STEP_LIMITS, B=(-10, 10))
    with EmulatedCell(transport=transport, world=world, byte_timing=False,
                      arm_options={"limits": tight}) as cell:
        with Sir1Driver(cell.arm_url, timeout_s=T, limits=dict(sp.STEP_LIMITS)) as arm:
            with pytest.raises(LimitExceeded, match="BASE"):
                arm.move_steps((11, 0, 0, 0, 0, 0))
            assert world.moves == [] and arm.read_steps() == (0,) * 6
            assert arm.move_steps((10, 0, 0, 0, 0, 0))[0] == 10


def test_controller_not_in_host_mode_times_out(transport):
    with EmulatedCell(transport=transport, byte_timing=False, arm_options={"host_mode": False}) as cell:
        with Sir1Driver(cell.arm_url, timeout_s=0.1, retries=1) as arm:
            t0 = time.monotonic()
            with pytest.raises(DeviceTimeout, match="host mode"):
                arm.enter_host_mode()
            assert time.monotonic() - t0 < 2.0


def test_missing_device_is_disconnected():
    with pytest.raises(DeviceDisconnected):
        Sir1Driver("/dev/nonexistent-tty", timeout_s=0.1).open()
    with pytest.raises(DeviceDisconnected):
        AstekDriver("socket://127.0.0.1:1", timeout_s=0.1).open()


def test_loopback_url_gives_typed_errors():
    # loop:// echoes the command back: never a valid reply
    with Sir1Driver("loop://", timeout_s=0.05, retries=0) as arm:
        with pytest.raises((ProtocolError, DeviceTimeout)):
            arm.enter_host_mode()
        with pytest.raises((ProtocolError, DeviceTimeout)):
            arm.read_steps()
    with pytest.raises((ProtocolError, DeviceTimeout)):
        AstekDriver("loop://", timeout_s=0.05, retries=0).open()


def test_calls_on_a_closed_driver_raise_device_error():
    arm = Sir1Driver("loop://", timeout_s=0.05)
    with pytest.raises(DeviceError, match="not open"):
        arm.read_steps()


def test_pty_is_exclusive(transport, cell):
    if transport != "pty":
        pytest.skip("exclusive access is a tty lock")
    with _arm(cell):
        with pytest.raises(DeviceDisconnected):
            Sir1Driver(cell.arm_url, timeout_s=T).open()


def test_second_tcp_client_is_turned_away(transport, cell):
    if transport != "tcp":
        pytest.skip("tcp only")
    with _arm(cell) as first:
        second = Sir1Driver(cell.arm_url, timeout_s=0.1, retries=0)
        with pytest.raises((DeviceDisconnected, DeviceTimeout)):
            try:
                second.open().read_steps()     # hung up at once: at open or at the first read
            finally:
                second.close()
        assert first.read_steps() == (0,) * 6


# ---------------------------------------------------------------- FS6-120A


def test_sensor_banner_and_reading(cell, world):
    world.set_wrench((1.04, -2.0, 12.34, 0.011, -0.0041, 0.0))
    with _fs(cell) as fs:
        assert "120A" in fs.banner
        assert fs.read_wrench() == (1.0, -2.0, 12.3, 0.012, -0.004, 0.0)


def test_readings_follow_the_world(cell, world):
    with _fs(cell) as fs:
        assert fs.read_wrench().fz == 0.0
        world.set_wrench((0, 0, -7.5, 0, 0, 0))
        # the next record sampled after the change; at most one older one may be in flight
        values = [fs.read_wrench().fz for _ in range(3)]
        assert values[-1] == -7.5


def test_bias_frame_and_reset(cell, world):
    world.set_wrench((10.0, 0, 5.0, 0, 0, 0))
    with _fs(cell) as fs:
        fs.change_frame("Z", 100)
        assert fs.display_frame() == (0, 0, 100)
        assert fs.read_wrench() == pytest.approx((10.0, 0, 5.0, 0, -1.0, 0))
        fs.reset_frame()
        assert fs.display_frame() == (0, 0, 0)
        fs.reset_bias()
        assert fs.read_wrench() == (0,) * 6
        world.set_wrench((10.0, 0, 8.0, 0, 0, 0))
        assert fs.read_wrench() == pytest.approx((0, 0, 3.0, 0, 0, 0))


def test_limits_flag_over_limit_readings(cell, world):
    with _fs(cell) as fs:
        assert fs.display_limits() == ap.DEFAULT_LIMITS
        fs.change_limit("FZ", 20)
        assert fs.display_limits().fz == 20.0
        world.set_wrench((0, 0, 25.0, 0, 0, 0))
        with pytest.raises(LimitExceeded) as e:
            fs.read_wrench()
        assert e.value.value.fz == 25.0
        fs.reset_limits()
        assert fs.read_wrench().fz == 25.0
        fs.change_limit(4, 0.5)
        fs.inhibit_limits()
        assert fs.display_limits() == pytest.approx(ap.INHIBITED_LIMITS)


def test_saturated_reading_is_over_range_even_with_limits_inhibited(cell, world):
    world.set_wrench((0, 0, -250.0, 0, 0, 0))
    with _fs(cell) as fs:
        fs.inhibit_limits()
        with pytest.raises(LimitExceeded):
            fs.read_wrench()


def test_passband_threshold_and_rate_displays(cell):
    with _fs(cell) as fs:
        assert fs.display_passband() == (1, 240)
        fs.change_passband(4)
        assert fs.display_passband() == (4, 30)
        assert fs.display_threshold() == ap.DEFAULT_THRESHOLD
        fs.change_threshold(100)
        assert fs.display_threshold() == 100
        fs.inhibit_threshold()
        assert fs.display_threshold() == ap.THRESHOLD_MAX
        fs.reset_threshold()
        assert fs.display_threshold() == ap.DEFAULT_THRESHOLD
        assert fs.display_rate() == (3, 9600)


def test_change_rate_switches_both_ends(cell):
    with _fs(cell) as fs:
        fs.change_rate(1)
        assert fs.baud == 38400 and cell.sensor.link.baud == 38400
        assert fs.display_rate() == (1, 38400)
        assert fs.read_wrench() == (0,) * 6
        fs.change_rate(3)
        assert fs.display_rate() == (3, 9600)


def test_pty_host_at_the_wrong_speed_hears_nothing(transport, cell):
    if transport != "pty":
        pytest.skip("a socket has no line speed")
    with serial.serial_for_url(cell.sensor_url, baudrate=19200, timeout=0.2) as raw:
        raw.write(b"DR\r\n")
        assert raw.read(64) == b""
        raw.baudrate = 9600
        raw.write(b"DR\r\n")
        assert raw.read(18) == b"      3   9600\r\n?"


def test_value_errors_for_bad_arguments(cell):
    with _fs(cell) as fs:
        for call in (lambda: fs.change_frame("W", 10), lambda: fs.change_frame(1, 501),
                     lambda: fs.change_limit(7, 1), lambda: fs.change_limit(1, 0),
                     lambda: fs.change_passband(6), lambda: fs.change_threshold(5000),
                     lambda: fs.change_rate(0)):
            with pytest.raises(ValueError):
                call()


def test_stale_detection_needs_identical_records_while_moving(cell):
    with _fs(cell, stale_repeats=5) as fs:
        for _ in range(10):
            fs.read_wrench(arm_moving=False)     # at rest, repeats are allowed
        for _ in range(4):
            fs.read_wrench(arm_moving=True)
        with pytest.raises(StaleData):
            fs.read_wrench(arm_moving=True)      # 5 identical (noise-free) while moving


def test_noisy_sensor_is_not_called_stale(transport):
    with EmulatedCell(transport=transport, byte_timing=False, noise_counts=1.0, seed=3) as cell:
        with _fs(cell, stale_repeats=4) as fs:
            readings = [fs.read_wrench(arm_moving=True) for _ in range(40)]
            assert len(set(readings)) > 20
            assert all(abs(r.fz) < 1.0 for r in readings)


def test_a_reader_that_falls_behind_gets_a_fresh_reading(cell, world):
    with _fs(cell) as fs:
        fs.read_wrench()
        time.sleep(0.5)                       # ~120 records (5 KB) pile up: more than a pty holds
        world.set_wrench((0, 0, 3.3, 0, 0, 0))
        # Not the ~120 stale records of the backlog, one after the other: the change shows within
        # the record that was already on its way when it was made (a pty may hold that one back).
        seen = [fs.read_wrench().fz for _ in range(3)]
        assert 3.3 in seen[:2], seen


def test_both_devices_share_one_world(cell, world):
    world.set_wrench(lambda t, steps: (0, 0, steps[0] / 10, 0, 0, 0))
    with _arm(cell) as arm, _fs(cell) as fs:
        arm.set_speed(7)
        arm.move_steps((50, 0, 0, 0, 0, 0))
        assert fs.read_wrench().fz == 5.0


def test_emulator_threads_end_on_close(transport):
    before = {t.name for t in threading.enumerate()}
    with EmulatedCell(transport=transport, byte_timing=False, tick_s=0.01) as cell:
        with _arm(cell) as arm:
            arm.read_steps()
    left = {t.name for t in threading.enumerate()} - before
    assert not [n for n in left if n.startswith("emulator-")]
