"""The control loop's rate that the cell's serial lines allow.

The serial backend (runtime.devices.backend) paces one servo cycle to
cycle_time(arm_baud, sensor_baud): a relative MOVE on the arm's line beside
the newest record on the sensor's, plus the motion and a margin. The bench
and the sim backend (tal run, tal repl) run the simulated controller at that
rate by default (control_rate()), so a strategy meets the loop the real cell
gives it. `bound_hz` is the pure line bound that
`tal emulate --measure-control` prints (runtime.emulators.control_rate).
"""
from __future__ import annotations

import math

BITS_PER_BYTE = 10


def loop_rate(arm_baud: int, sensor_baud: int) -> dict:
    """{"paced_hz": the serial backend's cycle rate, "bound_hz": the lines' bound,
    "arm_baud", "sensor_baud"} for these line speeds."""
    from runtime.devices import astek_protocol as ap
    from runtime.devices import sir1_protocol as sp
    from runtime.devices.backend import cycle_time
    arm_bytes = len(sp.encode_move((0, 2, 3, 0, 0, 0))) + len(sp.PROMPT)
    arm_bound = arm_baud / (BITS_PER_BYTE * arm_bytes)
    sensor_bound = min(sensor_baud / (BITS_PER_BYTE * ap.RECORD_LENGTH), ap.MAX_DATA_RATE_HZ)
    return {"arm_baud": int(arm_baud), "sensor_baud": int(sensor_baud),
            "paced_hz": 1.0 / cycle_time(arm_baud, sensor_baud),
            "bound_hz": min(arm_bound, sensor_bound)}


def cell_loop_rate(cell) -> dict:
    """loop_rate() of a cell model's [lines]."""
    return loop_rate(cell.lines.arm_baud, cell.lines.sensor_baud)


def rate_range(sensor) -> tuple[float, float]:
    """The loop rates a cell's sensor can feed (Hz): from the FS6-120A's slowest data rate (its
    RATE_RANGE_HZ; 1 Hz for another sensor) up to the sensor's data rate in the cell model."""
    low = 1.8 if sensor.kind == "fs6-120a" else 1.0
    return low, float(sensor.rate_hz)


def check_rate(cell, rate_hz: float) -> None:
    """ValueError (with words) unless rate_hz is a loop rate the cell's sensor can feed."""
    low, high = rate_range(cell.sensor)
    if not (math.isfinite(rate_hz) and low <= rate_hz <= high):
        raise ValueError(f"--rate {rate_hz:g}: give a loop rate from {low:g} to {high:g} Hz "
                         f"(the cell's {cell.sensor.kind} sensor: its data rate bounds the loop)")


def control_rate(cell, rate_hz: float = 0.0) -> dict:
    """The simulated controller's loop rate for a cell model (the bench and the sim backend both
    run at it): `rate_hz` when given (the --rate override), else the serial backend's paced cycle
    for the cell's [lines] (a SIR-1 and an FS6-120A: serial lines in the loop), else, with no
    serial line in the loop (the UR5e), the sensor's data rate.

    {"rate_hz", "rate_source", "paced_hz", "bound_hz", "arm_baud", "sensor_baud", "idealised"}:
    `idealised` names a rate above what the cell's lines allow (better than the cell can do).
    ValueError when the rate is not one the cell's sensor can feed."""
    from runtime.robots.sir1_robot import sir1_model_of
    serial = sir1_model_of(cell.robot) is not None and cell.sensor.kind == "fs6-120a"
    if serial:
        lines = cell_loop_rate(cell)
    else:
        lines = {"paced_hz": cell.sensor.rate_hz, "bound_hz": cell.sensor.rate_hz,
                 "arm_baud": None, "sensor_baud": None}
    if rate_hz:
        rate, source = float(rate_hz), "--rate"
    elif serial:
        rate = lines["paced_hz"]
        source = (f"cell lines {lines['arm_baud']}/{lines['sensor_baud']} baud (arm/sensor): the serial "
                  f"backend's paced cycle; line bound {lines['bound_hz']:.1f} Hz")
    else:
        rate = lines["paced_hz"]
        source = f"the {cell.robot.name}'s controller at its sensor's {rate:g} Hz"
    check_rate(cell, rate)
    ideal = []
    if rate_hz and rate > lines["bound_hz"] + 1e-9:
        ideal.append(f"loop {rate:g} Hz above what the cell's lines allow ({lines['bound_hz']:.1f} Hz)")
    return {"rate_hz": rate, "rate_source": source, "paced_hz": lines["paced_hz"],
            "bound_hz": lines["bound_hz"], "arm_baud": lines["arm_baud"],
            "sensor_baud": lines["sensor_baud"], "idealised": ideal}
