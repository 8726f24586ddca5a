"""Astek FS6-120A driver over pyserial (formats: runtime.devices.astek_protocol).

Readings come from the sensor's ASCII output (EO 1 1), which streams one
record per sample. read_wrench() returns the newest record completed while
it runs, so back-to-back calls follow the stream at the line's own pace and
a reading is never older than about one record's line time; but an older
record of the same batch that is over-range is returned instead, so a load
beyond range between two calls is never skipped. If more than two
records are waiting and they fill half of TTY_BUFFER_BYTES or more (the
caller fell behind, and a tty keeps the OLDEST bytes when its buffer fills),
they are dropped and the next record is awaited; a smaller backlog cannot
have lost anything, so its newest complete record is the sensor's latest and
is returned at once (a control loop whose cycle is a few records long does
not wait for one more).

Every other command is sent with the output inhibited (IO), like the
thesis's Appendix F functions. All of them are idempotent, so each is retried
a bounded number of times after a timeout or a garbled reply. CR (change
rate) is the exception: see change_rate().

Frozen data (StaleData): a strain-gauge sensor at 0.1 N / 0.002 N·m always
shows a count or two of noise on some of its six channels, and a moving arm
changes the load, so `stale_repeats` (default 8) consecutive bit-identical
records read with arm_moving=True mean the sensor or the line is replaying a
value. The caller says when the arm moves; at rest, identical records are
allowed (a filtered, unloaded sensor can legitimately repeat itself).

Over-range (LimitExceeded): a record flagged '*' (a component beyond its CL
limit) or saturated at full scale (the true load is unknown) raises, with the
reading attached; it is never retried, since it is what the sensor measured.
"""
from __future__ import annotations

import logging
import time

from . import astek_protocol as p
from .errors import DeviceError, DeviceTimeout, LimitExceeded, ProtocolError, StaleData
from .serial_line import SerialLine, tag

log = logging.getLogger(__name__)
DEVICE = "FS6-120A"
TTY_BUFFER_BYTES = 1024      # what an input buffer surely holds (Linux: 4096)
AXIS_CODE = {"X": 1, "Y": 2, "Z": 3}
LIMIT_CODE = {"FX": 1, "FY": 2, "FZ": 3, "MX": 4, "MY": 5, "MZ": 6}


class AstekDriver:
    """The FS6-120A force/torque sensor on one serial line (use from one thread at a time)."""

    def __init__(self, url: str, baud: int = 9600, timeout_s: float = 1.0, *, retries: int = 3,
                 stale_repeats: int = 8, autobaud: bool = False):
        if stale_repeats < 2:
            raise ValueError("stale_repeats must be >= 2")
        self._line = SerialLine(url, baud, timeout_s, device=DEVICE)
        self.retries = int(retries)
        self.stale_repeats = int(stale_repeats)
        self.autobaud = autobaud
        self.banner: str | None = None
        self._streaming: bool | None = None   # None: unknown, stop it before a command
        self._tail = False                    # the buffer starts mid-record: drop up to EOL
        self._last_raw: bytes | None = None
        self._identical = 0

    url = property(lambda self: self._line.url)
    baud = property(lambda self: self._line.baud)
    timeout_s = property(lambda self: self._line.timeout_s)

    # ------------------------------------------------------------ lifecycle

    def open(self) -> "AstekDriver":
        """Open the line, wait for the "...120A" banner (Appendix F
        open_com_link), and leave the output inhibited. With autobaud, a
        sensor that does not answer at `baud` is looked for at the other
        rates of the CR table (it may have been switched by an earlier run)."""
        self._line.open()
        try:
            try:
                self.banner = self._retrying("BANNER", self._banner_once)
            except (DeviceTimeout, ProtocolError):
                if not self.autobaud:
                    raise
                self.banner = self._search_baud()
            self.stop_output()
        except DeviceError:
            self._line.close()
            raise
        return self

    def _search_baud(self) -> str:
        first = self._line.baud
        for baud in sorted(p.BAUD_RATE_CODE, reverse=True):
            if baud == first:
                continue
            self._line.set_baud(baud)
            try:
                banner = self._banner_once()
                log.warning("FS6-120A answered at %d baud, not %d", baud, first)
                return banner
            except (DeviceTimeout, ProtocolError):
                self._line.resync(budget_s=0.0)
        self._line.set_baud(first)
        raise DeviceTimeout("no banner at any line speed", device=DEVICE, command="BANNER")

    def close(self) -> None:
        if self._line.is_open and self._streaming is not False:
            try:   # best effort: do not leave the sensor streaming at nobody
                self._line.write(p.encode_command("IO"), command="IO")
            except DeviceError:
                pass
        self._line.close()
        self._streaming = None

    def __enter__(self) -> "AstekDriver":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # -------------------------------------------------------------- helpers

    def _send(self, key: str, data: bytes) -> None:
        self._line.discard_input()
        self._tail = False
        self._line.write(data, command=key)

    def _retrying(self, key: str, once):
        last: DeviceError | None = None
        for attempt in range(self.retries + 1):
            try:
                return once()
            except (DeviceTimeout, ProtocolError) as exc:
                last = exc
                self._streaming = None
                log.info("FS6-120A %s attempt %d failed: %s", key, attempt + 1, exc)
                self._line.resync()
        assert last is not None
        raise last

    def _reply(self, key: str, data: bytes, body_bytes: int = 64) -> bytes:
        """Send one command and return its reply up to the prompt."""
        self._send(key, data)
        # while streaming was on, up to a record can come before the prompt
        deadline = self._line.deadline(len(data) + body_bytes + p.RECORD_LENGTH)
        return self._line.read_until(p.PROMPT, deadline, max_bytes=1024, command=key)

    def _banner_once(self) -> str:
        reply = self._reply("BANNER", p.encode_command("BANNER"), body_bytes=2 * p.RECORD_LENGTH)
        # records of a stream left running may come first: the banner is the last line
        start = reply.rfind(p.EOL, 0, max(0, len(reply) - 3))
        return _parse(p.parse_banner, reply[start + 2 if start >= 0 else 0:], "BANNER")

    def _stop_once(self) -> None:
        reply = self._reply("IO", p.encode_command("IO"))
        # a record in progress is finished before the prompt
        if reply != p.PROMPT and not reply.endswith(p.EOL + p.PROMPT):
            raise ProtocolError(f"unexpected reply to IO: {reply[-60:]!r}", reply=reply,
                                device=DEVICE, command="IO")
        self._streaming = False

    def _query(self, key: str, *args, parse=None):
        data = p.encode_command(key, *args)

        def once():
            if self._streaming is not False:
                self._stop_once()
            reply = self._reply(key, data)
            return _parse(parse or p.expect_ack, reply, key)
        return self._retrying(key, once)

    # ---------------------------------------------------------------- output

    def stop_output(self) -> None:
        """IO: inhibit the output stream."""
        self._retrying("IO", self._stop_once)

    def _start_once(self) -> None:
        if self._streaming is not False:
            self._stop_once()
        _parse(p.expect_ack, self._reply("EO", p.encode_command("EO", 1, 1)), "EO")
        self._streaming = True

    def _next_record(self) -> p.Reading:
        line = self._line
        deadline = line.deadline(2 * p.RECORD_LENGTH, extra_s=1.0 / p.MAX_DATA_RATE_HZ)
        line.pump("DATA")
        if line.buffered() > max(2 * p.RECORD_LENGTH, TTY_BUFFER_BYTES // 2):
            line.clear_buffer()                       # fallen behind: what waits may be old
            self._tail = True
        bad, last = 0, None
        while True:
            segments = line.pop_complete(p.EOL)
            if self._tail and segments:
                segments.pop(0)
                self._tail = False
            newest = None
            for seg in reversed(segments):           # newest first
                try:
                    record = p.parse_record(seg[:-len(p.EOL)])
                except ProtocolError as exc:
                    bad, last = bad + 1, exc
                    continue
                if newest is None:
                    newest = record
                if _over_range(record):              # an older record beyond range is not skipped
                    newest = record
                    break
            if newest is not None:
                return newest
            if last is not None and bad > self.retries:
                raise tag(last, DEVICE, "DATA")
            if time.monotonic() >= deadline:
                raise DeviceTimeout("no force record", partial=line.read_available(),
                                    device=DEVICE, command="DATA")
            line.wait_more(deadline, "DATA")

    def read_wrench(self, arm_moving: bool = False) -> p.Wrench:
        """One reading (Fx, Fy, Fz in N; Mx, My, Mz in N·m); safe to retry."""
        def once():
            if self._streaming is not True:
                self._start_once()
            return self._next_record()
        reading = self._retrying("DATA", once)
        self._check_stale(reading, arm_moving)
        if _over_range(reading):
            raise LimitExceeded(f"over-range reading {tuple(reading.wrench)}", value=reading.wrench,
                                device=DEVICE, command="DATA")
        return reading.wrench

    def _check_stale(self, reading: p.Reading, arm_moving: bool) -> None:
        if arm_moving and reading.raw == self._last_raw:
            self._identical += 1
        else:
            self._identical = 1 if arm_moving else 0
        self._last_raw = reading.raw
        if self._identical >= self.stale_repeats:
            raise StaleData(f"{self._identical} bit-identical records while the arm moves",
                            value=reading.wrench, device=DEVICE, command="DATA")

    # ------------------------------------------------------------ commands

    def reset_bias(self) -> None:
        """RB: the present load becomes zero."""
        self._query("RB")

    def change_frame(self, axis: int | str, mm: float) -> None:
        """CF: move the moment reference point along X/Y/Z (1..3) to mm (0..500)."""
        code = AXIS_CODE.get(str(axis).upper(), axis)
        value = int(round(mm))
        if code not in (1, 2, 3) or not 0 <= value <= p.FRAME_MAX_MM:
            raise ValueError(f"change_frame: axis X/Y/Z or 1..3, 0..{p.FRAME_MAX_MM} mm: {axis!r} {mm!r}")
        self._query("CF", code, value)

    def display_frame(self) -> tuple[int, int, int]:
        return self._query("DF", parse=p.parse_frame)

    def reset_frame(self) -> None:
        self._query("RF")

    def change_limit(self, axis: int | str, value: float) -> None:
        """CL: limit of Fx..Mz (1..6 or 'FX'..'MZ'), in N or N·m."""
        code = LIMIT_CODE.get(str(axis).upper(), axis)
        if not isinstance(code, int) or code not in range(1, 7) or not 0 < float(value) <= p.FULL_SCALE[code - 1]:
            raise ValueError(f"change_limit: axis 1..6 and 0 < value <= full scale: {axis!r} {value!r}")
        self._query("CL", code, float(value))

    def display_limits(self) -> p.Wrench:
        return self._query("DL", parse=p.parse_limits)

    def reset_limits(self) -> None:
        self._query("RL")

    def inhibit_limits(self) -> None:
        self._query("IL")

    def change_passband(self, code: int) -> None:
        """CP: 1..5 = 240, 120, 60, 30, 15 Hz."""
        if code not in p.PASSBAND_HZ:
            raise ValueError(f"change_passband: code 1..5: {code!r}")
        self._query("CP", code)

    def display_passband(self) -> tuple[int, int]:
        return self._query("DP", parse=p.parse_passband)

    def change_threshold(self, value: int) -> None:
        if not isinstance(value, int) or not 0 <= value <= p.THRESHOLD_MAX:
            raise ValueError(f"change_threshold: 0..{p.THRESHOLD_MAX}: {value!r}")
        self._query("CT", value)

    def display_threshold(self) -> int:
        return self._query("DT", parse=p.parse_threshold)

    def reset_threshold(self) -> None:
        self._query("RT")

    def inhibit_threshold(self) -> None:
        self._query("IT")

    def display_rate(self) -> tuple[int, int]:
        return self._query("DR", parse=p.parse_rate)

    def change_rate(self, code: int) -> None:
        """CR: switch the line speed of both ends (1..8 = 38400..300 baud).

        The sensor answers '?' at the old speed and then switches; we follow
        and check with DR. CR is not blindly re-sent: if its '?' was lost and
        the sensor does not answer at the new speed, we go back to the old one
        and ask; only a sensor known to be still there is sent CR again.
        """
        if code not in p.RATE_BAUD:
            raise ValueError(f"change_rate: code 1..8: {code!r}")
        new, old = p.RATE_BAUD[code], self._line.baud
        data = p.encode_command("CR", code)
        for attempt in range(2):
            if self._streaming is not False:
                self.stop_output()
            try:
                _parse(p.expect_ack, self._reply("CR", data), "CR")
                ack_error = None
            except (DeviceTimeout, ProtocolError) as exc:
                ack_error = exc
                self._streaming = None
                log.warning("FS6-120A CR reply failed (%s); probing the line speed", exc)
            self._line.set_baud(new)
            rate = self._probe_rate()
            if rate == new:
                return
            if ack_error is None and rate is None:
                raise DeviceTimeout(f"sensor acknowledged CR {code} but does not answer at {new} baud",
                                    device=DEVICE, command="CR")
            self._line.set_baud(old)
            if rate is None:
                rate = self._probe_rate()
            if rate != old:
                cls = type(ack_error) if ack_error is not None else ProtocolError
                raise cls(f"line speed unknown after CR {code}", device=DEVICE, command="CR")
            # the sensor is still at the old speed: it never switched, send CR again
        raise ProtocolError(f"sensor stays at {old} baud after CR {code}", device=DEVICE, command="CR")

    def _probe_rate(self) -> int | None:
        try:
            return self.display_rate()[1]
        except (DeviceTimeout, ProtocolError):
            return None


def _over_range(reading: p.Reading) -> bool:
    """Flagged beyond a CL limit, or saturated at full scale."""
    return reading.over_limit or any(abs(c) >= p.FULL_SCALE_COUNTS for c in p.quantize(reading.wrench))


def _parse(fn, reply: bytes, key: str):
    try:
        return fn(reply)
    except DeviceError as exc:
        raise tag(exc, DEVICE, key)
