"""End to end over the serial lines, no hardware: `tal emulate` serves the
SIR-1, the FS6-120A and the conveyor's REQ/GNT line on ptys, `tal run
--backend serial` drives them, both real processes.

With the MuJoCo world behind the emulators the serial run performs the same
assembly as the sim backend (same ROBSTATEs, depths within a tolerance). It
runs in real time at the lines' pace: SIMP_PEG_IN_HOLE takes about 45 s
here, the whole demo about 3.5 min (slow). Faults injected into the
emulators (kinematic world, quick) end the run with exit 1 and a message
naming the device, never a traceback or a hang.
"""
import json
import os
import select
import signal
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CELL = os.path.join(ROOT, "programs", "cells", "thesis.toml")
DEPTH_TOLERANCE_MM = 0.5


class Emulator:
    """`tal emulate --json --link-dir DIR ...` until stopped."""

    def __init__(self, link_dir, *args, startup_s=60.0):
        self.dir = str(link_dir)
        self.proc = subprocess.Popen([sys.executable, "-m", "tal.cli", "emulate", "--json", "--link-dir", self.dir,
                                      *args], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        ready, _, _ = select.select([self.proc.stdout], [], [], startup_s)
        line = self.proc.stdout.readline() if ready else ""
        if not line:
            self.proc.kill()
            raise AssertionError(f"tal emulate did not start: {self.proc.stderr.read()}")
        self.info = json.loads(line)

    @property
    def arm(self):
        return os.path.join(self.dir, "sir1")

    @property
    def sensor(self):
        return os.path.join(self.dir, "fs6")

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        try:
            _, err = self.proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise AssertionError("tal emulate did not stop")
        assert self.proc.returncode == 0 and "Traceback" not in err, err


def tal_run(program, *args, timeout_s):
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, "-m", "tal.cli", "run", program, "--cell", CELL, *args],
                         cwd=ROOT, capture_output=True, text=True, timeout=timeout_s)
    return out, time.monotonic() - t0


def run_json(program, *args, timeout_s):
    out, wall = tal_run(program, *args, "--json", timeout_s=timeout_s)
    assert "Traceback" not in out.stderr, out.stderr
    return out.returncode, json.loads(out.stdout), wall


def same_assembly(program, tmp_path, seed=3, timeout_s=300):
    """Run on the sim backend and over serial to the sim world; compare."""
    rc_sim, sim, sim_wall = run_json(program, "--seed", str(seed), timeout_s=timeout_s)
    emu = Emulator(tmp_path, "--world", "sim", "--cell", CELL, "--seed", str(seed))
    try:
        assert set(emu.info["devices"]) == {"arm", "sensor", "presenter"}
        rc, serial, wall = run_json(program, "--backend", "serial", "--arm", emu.arm, "--sensor", emu.sensor,
                                    timeout_s=timeout_s)
    finally:
        emu.stop()
    failed = [(t["line"], t["failure"], t["detail"]) for t in serial.get("tasks", []) if not t["ok"]]
    assert rc_sim == 0 and sim["ok"], sim
    assert rc == 0 and serial["ok"] and serial["backend"] == "serial", failed or serial
    print(f"\n{os.path.basename(program)}: serial {wall:.1f} s wall ({serial['time_s']:.1f} s cell), "
          f"sim {sim_wall:.1f} s wall ({sim['time_s']:.1f} s cell)")
    assert [t["robstate"] for t in serial["tasks"]] == [t["robstate"] for t in sim["tasks"]]
    assert [t["line"] for t in serial["tasks"]] == [t["line"] for t in sim["tasks"]]
    for s, r in zip(serial["tasks"], sim["tasks"]):
        if r["depth_mm"] is not None:
            assert s["depth_mm"] == pytest.approx(r["depth_mm"], abs=DEPTH_TOLERANCE_MM), (s, r)
    return serial, sim


def test_simp_peg_in_hole_over_serial_is_the_sim_assembly(tmp_path):
    serial, _ = same_assembly(os.path.join(ROOT, "programs", "examples", "simp_peg_in_hole.tal"), tmp_path)
    (task,) = serial["tasks"]
    assert task["depth_mm"] == pytest.approx(20.0, abs=0.2) and task["peak_force_n"] > 1.0


@pytest.mark.slow
def test_the_demo_over_serial_is_the_sim_assembly(tmp_path):
    serial, sim = same_assembly(os.path.join(ROOT, "programs", "demo.tal"), tmp_path, timeout_s=900)
    assert len(serial["tasks"]) == 6


# ------------------------------------------------------------------ faults

RMV = os.path.join(ROOT, "programs", "examples", "rmv_loc_pin.tal")


@pytest.mark.parametrize("fault,message", [
    ("M:disconnect:after=12", "SIR-1 the line is gone"),              # the arm vanishes mid-motion
    ("R:noreply:count=0,after=1", "SIR-1 does not answer (R)"),       # and stops answering
    ("DATA:garble:count=0,after=60", "FS6-120A answers garbage"),     # the sensor babbles
    ("DATA:disconnect:after=60", "FS6-120A the line is gone"),        # and vanishes
])
def test_a_device_failing_mid_run_ends_it_cleanly(tmp_path, fault, message):
    emu = Emulator(tmp_path, "--fault", fault)
    try:
        out, wall = tal_run(RMV, "--backend", "serial", "--arm", emu.arm, "--sensor", emu.sensor, timeout_s=60)
    finally:
        emu.stop()
    assert out.returncode == 1, out.stdout + out.stderr
    assert "Traceback" not in out.stderr
    assert "MATFAIL" in out.stdout and message in out.stdout, out.stdout
    assert "0/1 tasks ASMFREE" in out.stdout


def test_a_device_failing_at_opening_is_reported(tmp_path):
    emu = Emulator(tmp_path, "--fault", "ESC:garble:count=0")
    try:
        out, wall = tal_run(RMV, "--backend", "serial", "--arm", emu.arm, "--sensor", emu.sensor, timeout_s=60)
    finally:
        emu.stop()
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert "cannot open the serial cell: SIR-1 answers garbage (ESC)" in out.stderr, out.stderr


def test_no_device_at_all(tmp_path):
    out, wall = tal_run(RMV, "--backend", "serial", "--arm", str(tmp_path / "sir1"), "--sensor",
                        str(tmp_path / "fs6"), timeout_s=30)
    assert out.returncode == 1 and "Traceback" not in out.stderr
    assert "SIR-1 the line is gone" in out.stderr and "cannot open" in out.stderr


# ------------------------------------------------------------------ tal emulate --world sim


@pytest.mark.parametrize("argv", [
    ["--world", "sim"],                                           # no cell model
    ["--world", "sim", "--cell", "/nonexistent/cell.toml"],
    ["--cell", CELL],                                             # a cell for the kinematic world
    ["--world", "sim", "--cell", CELL, "--presenter-port", "7003"],   # a port without tcp
])
def test_emulate_sim_usage_errors_exit_2(argv, capsys):
    from tal import cli
    assert cli.main(["emulate", *argv]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_emulate_sim_over_tcp_serves_three_ports():
    proc = subprocess.Popen([sys.executable, "-m", "tal.cli", "emulate", "--world", "sim", "--cell", CELL,
                             "--transport", "tcp"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    lines = [proc.stdout.readline() for _ in range(3)]
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=20)
    assert [line.split()[0] for line in lines] == ["arm", "sensor", "presenter"]
    assert all("socket://127.0.0.1:" in line for line in lines)
    assert proc.returncode == 0 and "Traceback" not in err
