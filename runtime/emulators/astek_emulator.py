"""The Astek FS6-120A, emulated (formats: runtime.devices.astek_protocol).

The reading it sends is, per sample, the world's true wrench minus the bias
(RB), low-pass filtered for EO 1 2/3, moved to the CF reference point,
plus Gaussian noise of `noise_counts` counts (a real gauge is never quiet;
0 by default, so tests get exact values), quantized to 0.1 N / 0.002 N·m and
saturated at full scale. While output is enabled it sends one record per
sample, at most 240 Hz and otherwise as fast as the line takes them.
The low-pass filter is a first-order one at the CP passband, advanced at each
sample (and at RB); across a pause in the output it assumes the load held
still, since nobody sampled the world meanwhile.
"""
from __future__ import annotations

import math
import random

from runtime.devices import astek_protocol as p
from runtime.devices.errors import ProtocolError

from .device import DeviceEmulator
from .faults import FaultPlan
from .links import Link
from .world import SharedWorld


class AstekEmulator(DeviceEmulator):
    name = "sensor"

    def __init__(self, link: Link, world: SharedWorld, faults: FaultPlan | None = None, *,
                 noise_counts: float = 0.0, seed: int = 0, data_rate_hz: float = p.MAX_DATA_RATE_HZ):
        super().__init__(link, world, faults)
        self.noise_counts = float(noise_counts)
        self._rng = random.Random(seed)
        self.period = 1.0 / min(float(data_rate_hz), p.MAX_DATA_RATE_HZ)
        self.bias: tuple[float, ...] = (0.0,) * 6
        self.frame = [0, 0, 0]
        self.limits = list(p.DEFAULT_LIMITS)
        self.passband = p.DEFAULT_PASSBAND
        self.threshold = p.DEFAULT_THRESHOLD
        self.mode: int | None = None         # EO 1 <mode> while output is enabled
        self.records = 0
        self._lpf: list[float] | None = None
        self._lpf_t = 0.0
        self._next_sample = 0.0
        self._last_record: bytes | None = None

    @property
    def streaming(self) -> bool:
        return self.mode is not None

    @property
    def rate_code(self) -> int:
        return p.BAUD_RATE_CODE.get(self.link.baud, 0)

    def step(self) -> None:
        wait = max(0.0, self._next_sample - self.world.now()) if self.streaming else 0.05
        for line in self.read_lines(min(wait, 0.05)):
            if self._stop.is_set():
                return
            self.handle(line)
        if self.streaming and self.world.now() >= self._next_sample:
            self._emit()

    # ------------------------------------------------------------- samples

    def _raw(self) -> list[float]:
        w = list(self.world.wrench())
        t = self.world.now()
        if self._lpf is None:
            self._lpf = w[:]
        else:
            hz = p.PASSBAND_HZ[self.passband]
            a = 1.0 - math.exp(-2 * math.pi * hz * max(0.0, t - self._lpf_t))
            self._lpf = [y + a * (x - y) for x, y in zip(w, self._lpf)]
        self._lpf_t = t
        return w

    def _output(self) -> tuple[int, ...]:
        raw = self._raw()
        assert self._lpf is not None    # _raw sets it
        values = {1: [r - b for r, b in zip(raw, self.bias)],
                  2: [f - b for f, b in zip(self._lpf, self.bias)],
                  3: list(self._lpf),
                  4: list(self.bias)}[self.mode or 1]
        shifted = p.shift_wrench(values, self.frame)
        sigma = self.noise_counts
        return tuple(max(-p.FULL_SCALE_COUNTS, min(p.FULL_SCALE_COUNTS,
                         round(v / q + (self._rng.gauss(0.0, sigma) if sigma else 0.0))))
                     for v, q in zip(shifted, p.LSB))

    def _emit(self) -> None:
        fault = self.faults.take("DATA")
        counts = self._output()
        over = p.over_limits(counts, self.limits)
        if fault is not None and fault.kind == "overlimit":
            counts, over = counts[:2] + (p.FULL_SCALE_COUNTS,) + counts[3:], True
        record = p.encode_record(counts, over)
        if fault is not None and fault.kind == "frozen" and self._last_record is not None:
            record = self._last_record
        self._last_record = record
        self.records += 1
        now = self.world.now()
        self._next_sample = max(self._next_sample + self.period, now)
        self.deliver(record, fault)

    # ------------------------------------------------------------ commands

    def handle(self, line: bytes) -> None:
        try:
            cmd = p.parse_command(line)
        except ProtocolError:
            key = line[:2].decode("latin-1").upper()
            self.deliver(p.encode_error(), self.faults.take(key))
            return
        fault = self.faults.take(cmd.key)
        if fault is not None and fault.kind == "lost":
            return
        then = None
        if cmd.key == "CR":
            new_baud = p.RATE_BAUD[cmd.args[0]]
            then = lambda: setattr(self.link, "baud", new_baud)  # noqa: E731 - after the '?'
        reply = self._do(cmd)
        self.deliver(reply, fault)
        if then is not None:
            then()

    def _do(self, cmd: p.Command) -> bytes:
        k, a = cmd.key, cmd.args
        ok = p.encode_reply()
        if k == "BANNER":
            return p.encode_reply(p.BANNER)
        if k == "EO":
            if a[0] != 1:
                return p.encode_error()    # packed / analog / 12-byte output: not over this line
            if not 1 <= a[1] <= 4:
                return p.encode_error()
            self.mode = a[1]
            self._next_sample = self.world.now()
            return ok
        if k == "IO":
            self.mode = None
            return ok
        if k == "RB":
            self.bias = tuple(self._raw())
            return ok
        if k == "CF":
            self.frame[a[0] - 1] = a[1]
            return ok
        if k == "RF":
            self.frame = [0, 0, 0]
            return ok
        if k == "DF":
            return p.encode_reply(p.encode_ints(*self.frame))
        if k == "CL":
            self.limits[a[0] - 1] = a[1]
            return ok
        if k in ("RL", "IL"):
            self.limits = list(p.DEFAULT_LIMITS if k == "RL" else p.INHIBITED_LIMITS)
            return ok
        if k == "DL":
            return p.encode_reply(p.encode_six(self.limits))
        if k == "CP":
            self.passband = a[0]
            return ok
        if k == "DP":
            return p.encode_reply(p.encode_ints(self.passband, p.PASSBAND_HZ[self.passband]))
        if k == "CT":
            self.threshold = a[0]
            return ok
        if k in ("RT", "IT"):
            self.threshold = p.DEFAULT_THRESHOLD if k == "RT" else p.THRESHOLD_MAX
            return ok
        if k == "DT":
            return p.encode_reply(p.encode_ints(self.threshold))
        if k == "CR":
            return ok
        if k == "DR":
            return p.encode_reply(p.encode_ints(self.rate_code, self.link.baud))
        return p.encode_error()
