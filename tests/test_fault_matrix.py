"""Fault matrix: every command x every fault kind, against the real drivers.

For each case a fresh emulated cell (byte timing off, short timeouts) gets one
fault on one command; the driver call then either returns (and what it returns,
and the device's state, are checked) or raises its typed error. A case that
raises anything else, or does not finish within its deadline, fails. After a
case the same driver must still work (unless the device disappeared: then a
new driver at the device's URL must).

One fault (count=1) is always recovered from; faults that persist
(count=0) end in the typed error their kind predicts.
"""
from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass
from typing import Callable

import pytest

from runtime.devices import astek_protocol as ap
from runtime.devices.astek import AstekDriver
from runtime.devices.errors import (DeviceDisconnected, DeviceError, DeviceTimeout, LimitExceeded,
                                    ProtocolError, StaleData)
from runtime.devices.sir1 import Sir1Driver
from runtime.emulators.cell import EmulatedCell
from runtime.emulators.faults import DEVICE_OF, KINDS, FaultSpec
from runtime.emulators.world import KinematicWorld

T = 0.05                   # driver timeout
BAUD = 38400               # both lines: the drivers' deadlines allow for the line time
DELAY_S = 2.5 * T          # a "delay" fault: longer than one timeout, shorter than the retries
CASE_DEADLINE_S = 5.0      # a case still running after this is a hang
WRENCH = (1.5, -2.0, 12.3, 0.02, -0.01, 0.004)
NOISE = 1.0                # counts: a live sensor, so a frozen one stands out
TOL = (0.6,) * 3 + (0.012,) * 3   # 6 counts of noise


@dataclass
class Env:
    cell: EmulatedCell
    world: KinematicWorld
    arm: Sir1Driver
    fs: AstekDriver

    def new_arm(self) -> Sir1Driver:
        return Sir1Driver(self.cell.arm_url, baud=BAUD, timeout_s=T).open()

    def new_fs(self, autobaud: bool = False) -> AstekDriver:
        return AstekDriver(self.cell.sensor_url, baud=BAUD, timeout_s=T, autobaud=autobaud).open()


def _near_world(env: Env, w) -> None:
    assert all(abs(a - b) <= tol for a, b, tol in zip(w, WRENCH, TOL)), w


@dataclass
class Row:
    command: str
    call: Callable[[Env], object]
    setup: Callable[[Env], None] = lambda env: None
    check: Callable[[Env, object], None] = lambda env, result: None   # after an ok result


def _move_setup(env):
    env.arm.set_speed(7)


def _check_move(env, result):
    assert result == (6, 0, -4, 0, 0, 2) == env.world.arm_steps()


def _check_home(env, result):
    assert result == (0,) * 6 == env.world.arm_steps()


def _read_setup(env):
    # a confirmed move just before: a frozen READ would repeat the old position
    env.arm.set_speed(7)
    env.arm.read_steps()
    env.arm.move_steps((5, 3, 0, 0, 0, 0))


def _banner_call(env):
    env.fs.close()
    env.fs = env.new_fs()
    return env.fs.banner


ROWS = [
    # SIR-1
    Row("ESC", lambda e: e.arm.enter_host_mode(), check=lambda e, r: r.byte == 0x3F),
    Row("R", lambda e: e.arm.read_steps(), _read_setup, lambda e, r: r == e.world.arm_steps() == (5, 3, 0, 0, 0, 0)),
    Row("M", lambda e: e.arm.move_steps((6, 0, -4, 0, 0, 2)), _move_setup, _check_move),
    Row("S", lambda e: e.arm.set_speed((7, 6, 5, 4, 3, 2)),
        check=lambda e, r: e.cell.arm.levels[:6] == [7, 6, 5, 4, 3, 2]),
    Row("P", lambda e: e.arm.pause(0.1)),
    Row("H", lambda e: e.arm.home(), lambda e: (e.arm.set_speed(7), e.arm.move_steps((4, 4, 0, 0, 0, 0))), _check_home),
    Row("T", lambda e: e.arm.teach()),
    # FS6-120A
    Row("BANNER", _banner_call, check=lambda e, r: "120A" in r),
    Row("EO", lambda e: e.fs.read_wrench(), check=_near_world),
    Row("DATA", lambda e: e.fs.read_wrench(), lambda e: e.fs.read_wrench(), _near_world),
    Row("IO", lambda e: e.fs.stop_output(), lambda e: e.fs.read_wrench(),
        lambda e, r: not e.cell.sensor.streaming),
    Row("RB", lambda e: e.fs.reset_bias(), check=lambda e, r: e.cell.sensor.bias == WRENCH),
    Row("CF", lambda e: e.fs.change_frame("Y", 250), check=lambda e, r: e.cell.sensor.frame == [0, 250, 0]),
    Row("DF", lambda e: e.fs.display_frame(), lambda e: e.fs.change_frame(1, 40), lambda e, r: r == (40, 0, 0)),
    Row("RF", lambda e: e.fs.reset_frame(), lambda e: e.fs.change_frame(3, 40),
        lambda e, r: e.cell.sensor.frame == [0, 0, 0]),
    Row("CL", lambda e: e.fs.change_limit("MZ", 1.25), check=lambda e, r: e.cell.sensor.limits[5] == 1.25),
    Row("DL", lambda e: e.fs.display_limits(), lambda e: e.fs.change_limit(1, 50),
        lambda e, r: r == (50.0, 200.0, 200.0, 4.0, 4.0, 4.0)),
    Row("RL", lambda e: e.fs.reset_limits(), lambda e: e.fs.change_limit(2, 50),
        lambda e, r: tuple(e.cell.sensor.limits) == ap.DEFAULT_LIMITS),
    Row("IL", lambda e: e.fs.inhibit_limits(), check=lambda e, r: tuple(e.cell.sensor.limits) == ap.INHIBITED_LIMITS),
    Row("CP", lambda e: e.fs.change_passband(3), check=lambda e, r: e.cell.sensor.passband == 3),
    Row("DP", lambda e: e.fs.display_passband(), lambda e: e.fs.change_passband(5), lambda e, r: r == (5, 15)),
    Row("CT", lambda e: e.fs.change_threshold(77), check=lambda e, r: e.cell.sensor.threshold == 77),
    Row("DT", lambda e: e.fs.display_threshold(), lambda e: e.fs.change_threshold(99), lambda e, r: r == 99),
    Row("RT", lambda e: e.fs.reset_threshold(), lambda e: e.fs.change_threshold(5),
        lambda e, r: e.cell.sensor.threshold == ap.DEFAULT_THRESHOLD),
    Row("IT", lambda e: e.fs.inhibit_threshold(), check=lambda e, r: e.cell.sensor.threshold == ap.THRESHOLD_MAX),
    Row("CR", lambda e: e.fs.change_rate(2),
        check=lambda e, r: e.fs.baud == 19200 == e.cell.sensor.link.baud),
    Row("DR", lambda e: e.fs.display_rate(), check=lambda e, r: r == (1, 38400)),
]
ROW = {r.command: r for r in ROWS}

# What a single fault (count=1) must end in: "ok" unless listed.
EXPECT_ONCE = {("M", "overlimit"): LimitExceeded, ("R", "overlimit"): LimitExceeded,
               ("DATA", "overlimit"): LimitExceeded,
               # a MOVE / HOME that never arrived: the position shows it, and it is not re-sent
               ("M", "lost"): DeviceTimeout, ("H", "lost"): DeviceTimeout}
for _row in ROWS:
    EXPECT_ONCE[(_row.command, "disconnect")] = DeviceDisconnected

# Faults that persist (count=0): what the driver must end in.
PERSISTENT = {
    # silence is a timeout; part of a reply (truncated, or a garbled prompt) a protocol error
    ("R", "noreply"): DeviceTimeout, ("R", "garble"): ProtocolError, ("R", "truncate"): ProtocolError,
    ("R", "extra"): ProtocolError, ("R", "frozen"): StaleData,
    ("ESC", "noreply"): DeviceTimeout, ("S", "garble"): ProtocolError, ("DF", "garble"): ProtocolError,
    ("DATA", "noreply"): DeviceTimeout, ("DATA", "garble"): ProtocolError,
    ("DATA", "frozen"): StaleData, ("DATA", "overlimit"): LimitExceeded,
    ("M", "noreply"): "ok",            # every ack lost, but READ confirms each move
    ("M", "garble"): "ok",
    ("EO", "noreply"): ProtocolError,  # no prompt, but the records it started come instead
    ("IO", "garble"): ProtocolError,
}


def _run_with_deadline(fn, deadline_s):
    """Run fn in a worker thread; (outcome, value, elapsed). A hang fails the test."""
    out: queue.Queue = queue.Queue()

    def work():
        t0 = time.monotonic()
        try:
            out.put(("ok", fn(), time.monotonic() - t0))
        except BaseException as exc:  # noqa: BLE001 - classified below
            out.put(("raised", exc, time.monotonic() - t0))

    th = threading.Thread(target=work, daemon=True)
    th.start()
    th.join(deadline_s)
    if th.is_alive():
        pytest.fail(f"hang: no return within {deadline_s} s")
    return out.get()


@pytest.fixture
def env_factory():
    made = []

    def make(command, transport="pty"):
        world = KinematicWorld(wrench=WRENCH)
        cell = EmulatedCell(transport=transport, world=world, byte_timing=False,
                            arm_baud=BAUD, sensor_baud=BAUD,
                            noise_counts=NOISE, seed=11).start()
        env = Env(cell, world, None, None)   # type: ignore[arg-type]
        made.append(env)
        # only the driver the case needs (closing a socket:// port sleeps 0.3 s in pyserial)
        if DEVICE_OF[command] == "arm":
            env.arm = env.new_arm()
        else:
            env.fs = env.new_fs()
        return env

    yield make
    for env in made:
        for drv in (env.arm, env.fs):
            if drv is not None:
                drv.close()
        env.cell.close()


def _case(env: Env, command: str, kind: str, count: int, arm_moving: bool = False):
    row = ROW[command]
    row.setup(env)
    spec = env.cell.faults.add(FaultSpec(command, kind, count=count, delay_s=DELAY_S))
    call = row.call
    if command == "DATA" and arm_moving:
        def call(e):
            for _ in range(e.fs.stale_repeats + 2):
                r = e.fs.read_wrench(arm_moving=True)
            return r
    outcome, value, elapsed = _run_with_deadline(lambda: call(env), CASE_DEADLINE_S)
    if outcome == "raised" and not isinstance(value, DeviceError):
        raise AssertionError(f"unhandled {type(value).__name__}: {value}") from value
    assert spec.applied >= 1, f"{command}:{kind}: the fault never reached a reply"
    return ("ok" if outcome == "ok" else type(value)), value, elapsed


def _still_works(env: Env, command: str, result) -> None:
    """The driver (or, if the device vanished, a new one) works afterwards."""
    env.cell.faults.clear()
    arm_side = DEVICE_OF[command] == "arm"
    if result is DeviceDisconnected:
        # the device is back (a new pty or the same port), possibly at the speed a
        # CR had switched it to before it vanished: the new driver searches for it
        if arm_side:
            env.arm.close()
            env.arm = env.new_arm()
        else:
            env.fs.close()
            env.fs = env.new_fs(autobaud=True)
    if arm_side:
        assert env.arm.read_steps() == env.world.arm_steps()
    else:
        w = env.fs.read_wrench()
        sensor = env.cell.sensor
        if sensor.bias == (0.0,) * 6 and sensor.frame == [0, 0, 0]:
            _near_world(env, w)
        assert env.fs.display_rate()[1] == env.cell.sensor.link.baud
    assert env.cell.errors() == []


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("command", [r.command for r in ROWS])
def test_one_fault(env_factory, command, kind):
    env = env_factory(command, "pty")
    result, value, elapsed = _case(env, command, kind, count=1)
    assert elapsed < CASE_DEADLINE_S
    expected = EXPECT_ONCE.get((command, kind), "ok")
    assert result == expected, f"{command}:{kind} -> {result} {value!r}"
    if result == "ok":
        assert ROW[command].check(env, value) is not False, f"{command}:{kind}: wrong result {value!r}"
    if command == "M" and result in (LimitExceeded, DeviceTimeout):
        assert env.world.arm_steps() == (0,) * 6, "a refused or lost move must not move the arm"
        assert env.world.moves == [], "and must not be re-sent"
    if command == "H" and result is DeviceTimeout:
        assert env.world.arm_steps() == (4, 4, 0, 0, 0, 0) and len(env.world.moves) == 1
    _still_works(env, command, result)


@pytest.mark.parametrize("command,kind", sorted(PERSISTENT))
def test_persistent_fault(env_factory, command, kind):
    env = env_factory(command, "pty")
    result, value, elapsed = _case(env, command, kind, count=0, arm_moving=(command, kind) == ("DATA", "frozen"))
    assert elapsed < CASE_DEADLINE_S
    assert result == PERSISTENT[(command, kind)], f"{command}:{kind}:count=0 -> {result} {value!r}"
    if result == "ok":
        assert ROW[command].check(env, value) is not False, f"wrong result {value!r}"
    _still_works(env, command, result)


@pytest.mark.parametrize("kind", ["lost", "noreply", "garble", "disconnect"])
@pytest.mark.parametrize("command", ["ESC", "R", "M", "H", "BANNER", "DATA", "DF", "CR"])
def test_one_fault_over_tcp(env_factory, command, kind):
    env = env_factory(command, "tcp")
    result, value, elapsed = _case(env, command, kind, count=1)
    assert elapsed < CASE_DEADLINE_S
    assert result == EXPECT_ONCE.get((command, kind), "ok"), f"{command}:{kind} -> {result} {value!r}"
    _still_works(env, command, result)

