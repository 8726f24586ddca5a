"""How fast the serial backend's control loop runs over the emulated lines.

One servo cycle of runtime.devices.backend.SerialBackend is a small relative
MOVE on the SIR-1's line (a few steps of the shoulder and the elbow, as a
guarded descent sends) and the newest record of the FS6-120A's stream on the
sensor's line. The two lines run side by side, so the bound of a cycle is
the slower line's bytes x 10 / baud:

    arm     len("M ,2,3,,,\\r\\n") + len("?") = 12 bytes (plus the motion, ~3 ms)
    sensor  one record, 45 bytes (at most 240 Hz)

`tal emulate --measure-control` prints the cycles per second achieved free
running and at the backend's paced period (cycle_s), against that bound.
The emulators run in this process: the figures include their share of it.
"""
from __future__ import annotations

import time
from types import SimpleNamespace

from runtime.devices import astek_protocol as ap
from runtime.devices import sir1_protocol as sp

from .cell import EmulatedCell
from .world import KinematicWorld

BITS_PER_BYTE = 10
_MODEL = SimpleNamespace(sensor=SimpleNamespace(force_range_n=ap.FORCE_RANGE_N, torque_range_nm=ap.MOMENT_RANGE_NM))
SERVO = ((0, 2, 3, 0, 0), (0, 0, 0, 0, 0))          # back and forth: every cycle moves


def _cycles(backend, seconds: float) -> float:
    n, t0 = 0, time.monotonic()
    while time.monotonic() - t0 < seconds:
        backend.servo_steps(SERVO[n % 2])
        n += 1
    return n / (time.monotonic() - t0)


def measure_control(arm_baud: int = 9600, sensor_baud: int = 38400, seconds: float = 2.0) -> dict:
    from runtime.devices.backend import SerialBackend
    with EmulatedCell(world=KinematicWorld(), arm_baud=arm_baud, sensor_baud=9600,
                      byte_timing=True, noise_counts=0.5) as cell:
        b = SerialBackend(_MODEL, cell.arm_url, cell.sensor_url, arm_baud=arm_baud,
                          sensor_rate=sensor_baud)
        try:
            paced = _cycles(b, seconds)
            b.cycle_s, period = 0.0, b.cycle_s
            free = _cycles(b, seconds)
        finally:
            b.close()
        errors = cell.errors()
    if errors:
        raise RuntimeError(f"emulator errors during the measurement: {errors}")
    arm_bytes = len(sp.encode_move(SERVO[0] + (0,))) + len(sp.PROMPT)
    arm_bound = arm_baud / (BITS_PER_BYTE * arm_bytes)
    sensor_bound = min(sensor_baud / (BITS_PER_BYTE * ap.RECORD_LENGTH), ap.MAX_DATA_RATE_HZ)
    bound = min(arm_bound, sensor_bound)
    return {"arm_baud": arm_baud, "sensor_baud": sensor_baud, "arm_bytes": arm_bytes,
            "sensor_bytes": ap.RECORD_LENGTH, "bound_hz": round(bound, 2),
            "arm_bound_hz": round(arm_bound, 2), "sensor_bound_hz": round(sensor_bound, 2),
            "free_hz": round(free, 2), "paced_hz": round(paced, 2), "cycle_s": round(period, 5),
            "ratio": round(free / bound, 3)}


def format_control(rows: list[dict]) -> str:
    head = (f"{'arm':>6} {'sensor':>7}  {'bound/s':>8} {'(arm':>7} {'sensor)':>8}  "
            f"{'free/s':>7} {'ratio':>6}  {'paced/s':>8} {'cycle_s':>8}")
    out = [head]
    for r in rows:
        out.append(f"{r['arm_baud']:>6} {r['sensor_baud']:>7}  {r['bound_hz']:>8.2f} {r['arm_bound_hz']:>7.2f} "
                   f"{r['sensor_bound_hz']:>8.2f}  {r['free_hz']:>7.2f} {r['ratio'] * 100:>5.1f}%  "
                   f"{r['paced_hz']:>8.2f} {r['cycle_s']:>8.4f}")
    return "\n".join(out)
