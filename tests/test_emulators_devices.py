"""The emulators on the wire: literal bytes in, literal bytes out, over a real pty."""
import os
import time

import pytest
import serial

from runtime.devices import astek_protocol as ap
from runtime.emulators.cell import EmulatedCell
from runtime.emulators.world import KinematicWorld


@pytest.fixture
def world():
    return KinematicWorld()


@pytest.fixture
def cell(world):
    c = EmulatedCell(transport="pty", world=world, byte_timing=False).start()
    yield c
    c.close()
    assert c.errors() == []


def _port(url, baud=9600):
    return serial.serial_for_url(url, baudrate=baud, timeout=0.5)


def _ask(port, data: bytes, n: int) -> bytes:
    port.write(data)
    return port.read(n)


def test_sir1_bytes(cell, world):
    with _port(cell.arm_url) as arm:
        assert _ask(arm, b"\x1b\r\n", 2) == b"??"
        assert _ask(arm, b"R B,S,E,P,R,G\r\n", 43) == b"     0,     0,     0,     0,     0,     0\r?"
        assert _ask(arm, b"S 7,7,7,7,7,7\r\n", 1) == b"?"
        assert _ask(arm, b"M 5,,,,,,3,1\r\n", 1) == b"?"
        assert world.arm_steps() == (5, 0, 0, 0, 0, 0)
        assert _ask(arm, b"R G,B,X,Y\r\n", 29) == b"     0,     5,     3,     1\r?"
        assert _ask(arm, b"Q\r\n", 5) == b"E0\r\n?"
        assert _ask(arm, b"M 9999\r\n", 5) == b"E1\r\n?"          # beyond the base limit
        assert world.arm_steps()[0] == 5
        assert _ask(arm, b"P 1\r\n", 1) == b"?"
        assert _ask(arm, b"H\r\n", 1) == b"?"
        assert world.arm_steps() == (0,) * 6
        assert _ask(arm, b"T\r\n", 1) == b"?"


def test_sir1_takes_cr_alone_and_ignores_lf(cell):
    with _port(cell.arm_url) as arm:
        assert _ask(arm, b"R B\r", 8) == b"     0\r?"
        assert _ask(arm, b"\nR B\r\n\n", 8) == b"     0\r?"


def test_sir1_not_in_host_mode_is_silent():
    with EmulatedCell(byte_timing=False, arm_options={"host_mode": False}) as cell:
        with serial.serial_for_url(cell.arm_url, baudrate=9600, timeout=0.2) as arm:
            assert _ask(arm, b"\x1b\r\n", 2) == b""


def test_sensor_bytes(cell, world):
    world.set_wrench((1.0, 0, -2.5, 0, 0.002, 0))
    with _port(cell.sensor_url) as fs:
        assert _ask(fs, b"\r\n", 21) == b"ASTEK FS6-120A-100\r\n?"
        assert _ask(fs, b"XX\r\n", 6) == b"ERR\r\n?"
        assert _ask(fs, b"EO 3 1\r\n", 6) == b"ERR\r\n?"        # analog output: not over serial
        assert _ask(fs, b"DF\r\n", 24) == b"      0      0      0\r\n?"
        assert _ask(fs, b"EO 1 1\r\n", 1) == b"?"
        rec = fs.read(45)
        assert rec == b" " b"    1.0    0.0   -2.5  0.000  0.002  0.000\r\n"   # flag, then 6 x 7 columns
        fs.write(b"IO\r\n")
        time.sleep(0.05)
        tail = fs.read(fs.in_waiting)
        assert tail == b"?" or tail.endswith(b"\r\n?")          # whole records, then the prompt
        assert fs.read(1) == b""                                   # the stream has stopped


def test_sensor_bias_and_filtered_outputs(cell, world):
    world.set_wrench((0, 0, 10.0, 0, 0, 0))
    with _port(cell.sensor_url) as fs:
        assert _ask(fs, b"RB\r\n", 1) == b"?"
        world.set_wrench((0, 0, 12.0, 0, 0, 0))
        assert _ask(fs, b"EO 1 4\r\n", 1) == b"?"                  # BIAS
        assert ap.parse_record(fs.read(45)[:-2]).wrench.fz == 10.0
        assert _ask(fs, b"IO\r\n", 200).endswith(b"?")
        assert _ask(fs, b"EO 1 1\r\n", 1) == b"?"                  # resolved = raw - bias
        assert ap.parse_record(fs.read(45)[:-2]).wrench.fz == 2.0
        assert _ask(fs, b"IO\r\n", 200).endswith(b"?")
        assert _ask(fs, b"CP 5\r\n", 1) == b"?"                    # 15 Hz low-pass
        assert _ask(fs, b"EO 1 3\r\n", 1) == b"?"                  # LPF
        assert [ap.parse_record(fs.read(45)[:-2]).wrench.fz for _ in range(3)][-1] == 12.0
        fs.reset_input_buffer()
        world.set_wrench((0, 0, 0.0, 0, 0, 0))
        values = [ap.parse_record(fs.read(45)[:-2]).wrench.fz for _ in range(60)]
        assert values[-1] == 0.0
        assert any(0.5 < v < 11.5 for v in values)                # it decays, it does not jump
        assert all(b <= a for a, b in zip(values, values[1:]))


def test_sensor_switches_speed_after_its_prompt(cell):
    with _port(cell.sensor_url) as fs:
        assert _ask(fs, b"CR 2\r\n", 1) == b"?"                    # sent at 9600
        time.sleep(0.05)
        assert cell.sensor.link.baud == 19200
        fs.baudrate = 19200
        assert _ask(fs, b"DR\r\n", 17) == b"      2  19200\r\n?"


def test_disconnect_replaces_the_pty_and_its_link(tmp_path, world):
    seen = []
    with EmulatedCell(byte_timing=False, link_dir=str(tmp_path), faults=["R:disconnect"],
                      on_url_change=lambda name, url: seen.append((name, url))) as cell:
        first = cell.arm_url
        assert os.readlink(tmp_path / "sir1") == first
        with _port(first) as arm:
            arm.write(b"R B\r\n")
            with pytest.raises(serial.SerialException):
                for _ in range(10):
                    arm.read(8)
        assert cell.arm_url != first and seen == [("arm", cell.arm_url)]
        assert os.readlink(tmp_path / "sir1") == cell.arm_url
        with _port(str(tmp_path / "sir1")) as arm:                 # the link follows the device
            assert _ask(arm, b"R B\r\n", 8) == b"     0\r?"
    assert not (tmp_path / "sir1").exists() and not (tmp_path / "fs6").exists()


def test_tcp_serves_only_127_0_0_1_and_survives_reconnects():
    with EmulatedCell(transport="tcp", byte_timing=False) as cell:
        assert cell.arm_url.startswith("socket://127.0.0.1:")
        assert cell.arm.link.address[0] == "127.0.0.1"
        for _ in range(2):
            with serial.serial_for_url(cell.arm_url, timeout=0.5) as arm:
                assert _ask(arm, b"R B\r\n", 8) == b"     0\r?"
