"""The Astek FS6-120A as the simulation reads it (thesis §3.2.3, §5.3.1, App. B).

What the device does, in order, to the load on its tool plate:
  1. the strain gauges saturate at the range (200 N, 4 N·m per axis); a load
     beyond it is flagged over-range (the CL/DL limits of Appendix B);
  2. RB (reset bias) stores the present reading and subtracts it from then on,
     so the fixture's own weight reads zero (§5.3.1);
  3. CF X Y Z (change frame) moves the point the moments are taken about;
  4. the output is resolved to 0.1 N and 0.002 N·m;
  5. a new reading comes out at the data rate (1.8..240 Hz); between two
     readings the last one holds.
The rotation from {S} to another frame (R_S^B of §5.3.1) is the host's job,
not the device's; see SimCell.sensor_wrench and SimMatingIO.wrench.

Pure numpy: the cell feeds `sample()` with the true load.
"""
from __future__ import annotations

import numpy as np

from runtime.host_filter import HOST_AVERAGE_S, host_average  # noqa: F401 (re-exported)


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for two 3-vectors: np.cross costs ten times as much, twice every control cycle."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class FS6:
    """One FS6-120A. Loads are (Fx, Fy, Fz, Mx, My, Mz) in N and N·m, in the
    sensor frame {S}, moments about its origin: the wrench the mounted part
    exerts on the sensor."""

    NAME = "FS6-120A"
    RATE_RANGE_HZ = (1.8, 240.0)

    def __init__(self, force_range_n=200.0, torque_range_nm=4.0, force_resolution_n=0.1,
                 torque_resolution_nm=0.002, rate_hz=240.0, noise_counts=0.0, rng=None):
        lo, hi = self.RATE_RANGE_HZ
        if not lo <= rate_hz <= hi:
            raise ValueError(f"the {self.NAME}'s data rate is {lo:g}..{hi:g} Hz, not {rate_hz:g}")
        self.range = np.array([force_range_n] * 3 + [torque_range_nm] * 3, float)
        self._low = -self.range          # sample()'s lower clip, every sensor period
        self.resolution = np.array([force_resolution_n] * 3 + [torque_resolution_nm] * 3, float)
        self.rate_hz = float(rate_hz)
        self.period_s = 1.0 / self.rate_hz
        self.noise_counts = float(noise_counts)      # gauge noise, in resolution counts (σ)
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self.drift_counts = 0.0      # each RB leaves a bias of up to ± this many counts per channel
        self._raw = np.zeros(6)          # the latest sample, saturated, about the origin
        self._over = False
        self._bias = np.zeros(6)
        self._point_m = np.zeros(3)      # CF point in {S}, metres
        self.sample_time_s = -np.inf
        self.next_sample_s = 0.0

    # -- the cell's side -------------------------------------------------
    def due(self, time_s: float) -> bool:
        return time_s >= self.next_sample_s - 1e-12

    def sample(self, load: np.ndarray, time_s: float) -> None:
        """Take a reading of the true load now (called at the data rate)."""
        load = np.asarray(load, float)
        if self.noise_counts:
            load = load + self._noise()
        rng = self.range
        self._over = bool((np.abs(load) > rng).any())
        self._raw = np.minimum(np.maximum(load, self._low), rng)   # np.clip's arithmetic, without its wrapper
        self.sample_time_s = time_s
        # The next reading is one period after this one was due, so the rate holds on average.
        while self.next_sample_s <= time_s + 1e-12:
            self.next_sample_s += self.period_s

    def _noise(self) -> np.ndarray:
        return self._rng.normal(0.0, self.noise_counts, 6) * self.resolution

    # -- the commands of Appendix B ----------------------------------------
    def reset_bias(self) -> None:
        """RB: the present reading becomes zero, but for the drift the cell model gives
        (temperature, the fixture settling: what RB does not take out)."""
        self._bias = self._raw.copy()
        if self.drift_counts:
            self.drift(self._rng.uniform(-self.drift_counts, self.drift_counts, 6))

    def drift(self, counts) -> None:
        """A bias the last RB did not take out (temperature, the fixture
        settling): from now on the output is off by these counts per channel."""
        self._bias = self._bias - np.asarray(counts, float) * self.resolution

    def change_frame(self, xyz_mm) -> None:
        """CF: report moments about this point of {S} (mm). The device takes
        0..500 mm per axis; the simulation takes any point."""
        self._point_m = np.asarray(xyz_mm, float) / 1000.0

    def reset_frame(self) -> None:
        """RF: moments about the sensor's origin again."""
        self._point_m = np.zeros(3)

    @property
    def frame_point_m(self) -> np.ndarray:
        """The point of {S} the moments are reported about (CF; metres), a copy."""
        return self._point_m.copy()

    # -- the output --------------------------------------------------------
    @property
    def over_range(self) -> bool:
        """The latest reading saturated on at least one axis."""
        return self._over

    def reading_about_origin(self) -> np.ndarray:
        """The latest output with its moments about the sensor's origin, whatever CF says
        (what the cell's torque limit is on)."""
        w = self.reading()
        return np.concatenate([w[:3], w[3:] + _cross3(self._point_m, w[:3])])

    def reading(self) -> np.ndarray:
        """The latest output: biased, about the CF point, resolved, in {S}."""
        w = self._raw - self._bias
        f, m = w[:3], w[3:] - _cross3(self._point_m, w[:3])   # moment about the CF point
        out = np.concatenate([f, m])
        if not self.resolution.all():            # a sensor that reports floats (UR5e's): no rounding
            return out + 0.0
        return np.round(out / self.resolution) * self.resolution + 0.0   # + 0.0: no -0.0


class UR5eFT(FS6):
    """The UR5e's built-in force/torque sensor, read at the flange through RTDE.

    UR's datasheet gives a range, a precision and an accuracy, no resolution
    and no noise figure: the readings are floats (no rounding) and the
    precision is modelled as 1σ Gaussian noise on every channel, scaled by
    `noise` (0: noise-free, 1: the datasheet's precision). The RB and CF of
    the FS6-120A are the host's zeroing and tool-point shift on the UR (its
    zero_ftsensor() and TCP), so the same operations stand for them."""

    NAME = "UR5e force/torque sensor"
    RATE_RANGE_HZ = (1.0, 500.0)     # RTDE publishes at up to 500 Hz

    def __init__(self, force_range_n=50.0, torque_range_nm=10.0, force_precision_n=3.5,
                 torque_precision_nm=0.2, rate_hz=500.0, noise=0.0, rng=None, average=1):
        super().__init__(force_range_n, torque_range_nm, 0.0, 0.0, rate_hz, noise, rng)
        self.sigma = np.array([force_precision_n] * 3 + [torque_precision_nm] * 3, float)
        self.average = int(average)
        self._window: list[np.ndarray] = []

    def sample(self, load: np.ndarray, time_s: float) -> None:
        """A reading as the host uses it: the mean of the last `average` readings (see host_average);
        the range is flagged on each reading itself."""
        if time_s < self.sample_time_s:         # the cell was reset: a new run, a new window
            self._window = []
        super().sample(load, time_s)
        if self.average > 1:
            self._window.append(self._raw)
            del self._window[:-self.average]
            self._raw = np.mean(self._window, axis=0)

    def _noise(self) -> np.ndarray:
        return self._rng.normal(0.0, 1.0, 6) * self.sigma * self.noise_counts

    def drift(self, counts) -> None:
        raise ValueError("the UR5e sensor model has no drift in counts (it has no resolution)")


def real_noise(sensor) -> tuple[float, float, str]:
    """The noise and drift a cell model's [sensor] really has, as sensor_for and FS6.drift_counts
    take them: (noise σ, drift ± counts, the noise's unit)."""
    if sensor.kind == "ur5e-ft":          # UR5eFT: noise in multiples of its precision, no counts to drift
        return 1.0, 0.0, (f"x the datasheet's precision ({sensor.force_precision_n:g} N, "
                          f"{sensor.torque_precision_nm:g} N·m) as 1σ")
    return sensor.noise_counts, sensor.drift_counts, "counts"


def sensor_for(sensor, noise: float, rng) -> FS6:
    """The simulated sensor of a cell model's [sensor]: `noise` is FS6-120A counts (σ) for the
    FS6-120A, multiples of the datasheet's precision (σ) for the UR5e's sensor."""
    if sensor.kind == "ur5e-ft":
        return UR5eFT(sensor.force_range_n, sensor.torque_range_nm, sensor.force_precision_n,
                      sensor.torque_precision_nm, sensor.rate_hz, noise, rng,
                      average=host_average(sensor) if noise else 1)
    return FS6(sensor.force_range_n, sensor.torque_range_nm, sensor.force_resolution_n,
               sensor.torque_resolution_nm, sensor.rate_hz, noise, rng)
