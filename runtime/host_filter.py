"""How many sensor readings the host averages before a strategy sees them: a cell-model fact the
checker needs as well as the simulator, kept apart from runtime.sim so that `tal check` and
`tal compile` do not import MuJoCo."""
from __future__ import annotations

HOST_AVERAGE_S = 0.05    # the UR5e host's moving average of its sensor's readings (see host_average)


def host_average(sensor) -> int:
    """How many readings the host averages: the UR5e's 3.5 N / 0.2 N·m precision (1σ per 500 Hz
    reading) is above an insertion's thresholds, so the controller takes the mean of the last
    50 ms (25 readings: σ/5, 0.7 N and 0.04 N·m; a lag of 25 ms, less than one cycle of the
    SIR-1's 18 Hz loop). The FS6-120A's 0.05 N noise needs none."""
    if sensor.kind != "ur5e-ft":
        return 1
    return max(1, round(HOST_AVERAGE_S * sensor.rate_hz))


def reading_lag_s(sensor) -> float:
    """How far the reading the host acts on lags the load (s): the mean of host_average readings is
    centred (n − 1)/2 periods back, and a reading is held one period until the next. The FS6-120A at
    240 Hz: 4.2 ms; the UR5e's 50 ms mean at 500 Hz: 26 ms, 13 cycles of its 2 ms loop."""
    period = 1.0 / sensor.rate_hz
    return (host_average(sensor) - 1) / 2 * period + period


def reading_sigma(sensor) -> tuple[float, float] | None:
    """The 1σ noise of a reading as the host uses it (N, N·m): the datasheet's precision per
    reading over √(the readings averaged); None for a sensor the cell model gives no precision."""
    if sensor.force_precision_n is None or sensor.torque_precision_nm is None:
        return None
    n = host_average(sensor)
    return sensor.force_precision_n / n ** 0.5, sensor.torque_precision_nm / n ** 0.5
