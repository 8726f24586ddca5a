"""How fast a control loop can talk to the devices over the emulated lines.

With byte timing on, each exchange costs at least its bytes' line time, so
the figures here are what the real 8N1 lines allow, less the drivers' and
emulators' own overheads. The bound of an exchange is
baud / (10 * bytes of command and reply); for the sensor's stream, where
only the records cross the line, baud / (10 * 45), and at most 240 Hz.
"""
from __future__ import annotations

import time

from runtime.devices import astek_protocol as ap
from runtime.devices import sir1_protocol as sp
from runtime.devices.astek import AstekDriver
from runtime.devices.sir1 import Sir1Driver

from .cell import EmulatedCell

BITS_PER_BYTE = 10


def _rate(fn, seconds: float) -> float:
    fn()                                   # warm-up (and streaming on, for the sensor)
    n, t0 = 0, time.monotonic()
    while True:
        fn()
        n += 1
        elapsed = time.monotonic() - t0
        if elapsed >= seconds:
            return n / elapsed


def _row(name: str, baud: int, n_bytes: int, measured: float, cap: float | None = None) -> dict:
    bound = baud / (BITS_PER_BYTE * n_bytes)
    if cap is not None:
        bound = min(bound, cap)
    return {"exchange": name, "baud": baud, "bytes": n_bytes, "per_s": round(measured, 2),
            "bound_per_s": round(bound, 2), "ratio": round(measured / bound, 3)}


def measure(baud: int, seconds: float = 2.0, transport: str = "pty") -> list[dict]:
    """Measured exchanges/s at `baud` for SIR-1 READ and SPEED and for sensor readings."""
    rows = []
    with EmulatedCell(transport=transport, arm_baud=baud, sensor_baud=baud, byte_timing=True,
                      noise_counts=0.5) as cell:
        with Sir1Driver(cell.arm_url, baud=baud, timeout_s=1.0) as arm:
            read_bytes = len(sp.encode_read()) + sp.reply_length(6)
            rows.append(_row("SIR-1 READ (R B,S,E,P,R,G)", baud, read_bytes,
                             _rate(arm.read_steps, seconds)))
            speed_bytes = len(sp.encode_speed(7)) + len(sp.encode_done())
            rows.append(_row("SIR-1 SPEED (S 7,7,7,7,7,7)", baud, speed_bytes,
                             _rate(lambda: arm.set_speed(7), seconds)))
        with AstekDriver(cell.sensor_url, baud=baud, timeout_s=1.0) as fs:
            rows.append(_row("FS6-120A reading (EO 1 1 record)", baud, ap.RECORD_LENGTH,
                             _rate(fs.read_wrench, seconds), cap=ap.MAX_DATA_RATE_HZ))
            dr_bytes = len(ap.encode_command("DR")) + len(ap.encode_reply(ap.encode_ints(3, 9600)))
            rows.append(_row("FS6-120A DR (display rate)", baud, dr_bytes,
                             _rate(fs.display_rate, seconds)))
        errors = cell.errors()
    if errors:
        raise RuntimeError(f"emulator errors during the measurement: {errors}")
    return rows


def format_rows(rows: list[dict]) -> str:
    head = f"{'baud':>6}  {'exchange':<34} {'bytes':>5} {'measured/s':>11} {'bound/s':>8} {'ratio':>6}"
    lines = [head]
    for r in rows:
        lines.append(f"{r['baud']:>6}  {r['exchange']:<34} {r['bytes']:>5} {r['per_s']:>11.2f} "
                     f"{r['bound_per_s']:>8.2f} {r['ratio'] * 100:>5.1f}%")
    return "\n".join(lines)
