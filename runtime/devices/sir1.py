"""SIR-1 controller driver over pyserial (formats: runtime.devices.sir1_protocol).

Rules every call follows:
  * bounded in time: each exchange has an absolute deadline (the timeout, the
    bytes' line time, and for MOVE / HOME / PAUSE the time the motion model
    says the controller needs, times a safety factor);
  * READ and the idempotent set-ups (ESC, SPEED, TEACH) are retried a bounded
    number of times after a timeout or a garbled reply, with the line drained
    in between;
  * a MOVE (or HOME) is never re-sent: when its '?' is lost or garbled the
    driver re-reads the position and decides from it: at the target the move
    is confirmed, anywhere else the original error is raised with the position.
"""
from __future__ import annotations

import logging
import time
from typing import Sequence

from . import sir1_protocol as p
from .errors import DeviceError, DeviceTimeout, LimitExceeded, ProtocolError, StaleData
from .serial_line import SerialLine
from .sir1_model import controller_limits, motion_model

log = logging.getLogger(__name__)
DEVICE = "SIR-1"


class Sir1Driver:
    """The SIR-1 arm controller on one serial line (use from one thread at a time).

    Steps are tuples (B, S, E, P, R, G): base, shoulder, elbow, wrist pitch,
    wrist roll, gripper.
    """

    def __init__(self, url: str, baud: int = 9600, timeout_s: float = 1.0, *, retries: int = 2,
                 move_timeout_factor: float = 2.0, motion: p.MotionModel | None = None,
                 limits: dict | None = None):
        self._line = SerialLine(url, baud, timeout_s, device=DEVICE)
        self.retries = int(retries)
        self.move_timeout_factor = float(move_timeout_factor)
        self.motion = motion if motion is not None else motion_model()
        self.limits = limits if limits is not None else controller_limits()
        self._levels: tuple[int, ...] | None = None   # None: unknown, bound moves at level 0
        self._stale_guard: bytes | None = None        # READ reply from before a confirmed move

    # ------------------------------------------------------------ lifecycle

    url = property(lambda self: self._line.url)
    baud = property(lambda self: self._line.baud)
    timeout_s = property(lambda self: self._line.timeout_s)

    def open(self) -> "Sir1Driver":
        self._line.open()
        self._line.discard_input()
        return self

    def close(self) -> None:
        self._line.close()

    def __enter__(self) -> "Sir1Driver":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # -------------------------------------------------------------- helpers

    def _send(self, key: str, data: bytes) -> None:
        self._line.discard_input()
        self._line.write(data, command=key)

    def _retrying(self, key: str, once):
        last: DeviceError | None = None
        for attempt in range(self.retries + 1):
            try:
                return once()
            except (DeviceTimeout, ProtocolError, StaleData) as exc:
                last = exc
                log.info("SIR-1 %s attempt %d failed: %s", key, attempt + 1, exc)
                self._line.resync()
        assert last is not None
        raise last

    def _ack(self, key: str, data: bytes, extra_s: float = 0.0) -> None:
        self._send(key, data)
        deadline = self._line.deadline(len(data) + 8, extra_s)
        parse_ack(self._line.read_until(p.PROMPT, deadline, max_bytes=64, command=key), key)

    def _speeds_for_bound(self) -> tuple[int, ...]:
        return self._levels if self._levels is not None else (0,) * 6

    def _motion_bound(self, delta: Sequence[int]) -> float:
        return self.move_timeout_factor * self.motion.duration(delta, self._speeds_for_bound())

    # ------------------------------------------------------------- commands

    def enter_host_mode(self) -> p.MotorStatus:
        """ESC CR LF; the controller answers its motor status byte."""
        def once():
            data = p.encode_host_mode()
            self._send("ESC", data)
            deadline = self._line.deadline(len(data) + 2)
            try:
                reply = self._line.read_exact(2, deadline, command="ESC")
            except DeviceTimeout as exc:
                raise DeviceTimeout("no answer to ESC: is the controller in host mode?",
                                    partial=exc.partial, device=DEVICE, command="ESC") from None
            return p.MotorStatus(_tag(p.parse_status, reply, "ESC"))
        return self._retrying("ESC", once)

    def _read_raw(self) -> tuple[tuple[int, ...], bytes]:
        data = p.encode_read("BSEPRG")
        self._send("R", data)
        deadline = self._line.deadline(len(data) + p.reply_length(6) + 1)
        reply = self._line.read_until(p.PROMPT, deadline, max_bytes=128, command="R")
        if reply == p.PROMPT:   # a stray prompt before the data (thesis act_posit)
            reply = self._line.read_until(p.PROMPT, deadline, max_bytes=128, command="R")
        steps = _tag(p.parse_positions, reply, "R")
        if self._stale_guard is not None and reply == self._stale_guard:
            raise StaleData("READ repeats the position from before the last move", value=steps,
                            device=DEVICE, command="R")
        self._stale_guard = None
        return steps, reply

    def _read_checked(self) -> tuple[tuple[int, ...], bytes]:
        steps, raw = self._retrying("R", self._read_raw)
        k = p.check_limits(steps, self.limits)
        if k:
            raise LimitExceeded(f"encoder counts {steps} are beyond the software limit of "
                                f"{p.JOINT_NAMES[k - 1]}", value=steps, device=DEVICE, command="R")
        return steps, raw

    def read_steps(self) -> tuple[int, ...]:
        """Absolute encoder counts (B, S, E, P, R, G)."""
        return self._read_checked()[0]

    def move_steps(self, delta: Sequence[int], start: Sequence[int] | None = None) -> tuple[int, ...]:
        """Move by relative steps; return the confirmed absolute position.

        The start position is read first: it is what a lost acknowledgement
        is judged against. A caller that knows it (a control loop that has
        just commanded it) passes `start` and saves the READ exchange, which
        is most of a servo cycle's line time. A target beyond the software
        limits is refused here, before anything is sent (the controller
        would refuse it too).
        """
        delta = tuple(delta)
        data = p.encode_move(delta)               # validates the counts
        if start is None:
            start, raw = self._read_checked()
        else:
            start, raw = tuple(int(v) for v in start), None
            if len(start) != len(delta):
                raise ValueError(f"MOVE: start needs {len(delta)} counts: {start!r}")
        target = tuple(s + d for s, d in zip(start, delta))
        k = p.check_limits(target, self.limits)
        if k:
            raise LimitExceeded(f"move to {target} leaves the software limit of {p.JOINT_NAMES[k - 1]}",
                                value=target, device=DEVICE, command="M")
        bound = self._motion_bound(delta)
        try:
            self._ack("M", data, extra_s=bound)
        except LimitExceeded as exc:     # refused by the controller: the arm did not move
            exc.value = target
            raise
        except (DeviceTimeout, ProtocolError) as exc:
            self._confirm_by_position(exc, "M", start, target, bound)
        self._stale_guard = raw if any(delta) and raw is not None else None
        return target

    def _confirm_by_position(self, exc: DeviceError, key: str, start, target, bound: float) -> None:
        """A MOVE/HOME whose '?' was lost or garbled: never re-send, look."""
        log.warning("SIR-1 %s reply failed (%s); reading the position to decide", key, exc)
        self._line.resync()
        settle_end = time.monotonic() + bound + self.timeout_s
        prev = None
        while True:
            pos, _ = self._retrying("R", self._read_raw)
            if pos == target:
                log.warning("SIR-1 %s confirmed by position %s", key, pos)
                return
            if pos == prev or time.monotonic() >= settle_end:
                break
            prev = pos
            time.sleep(min(0.05, self.timeout_s))
        what = "the arm did not move; not re-sent" if pos == start else f"the arm stopped at {pos}, not {target}"
        raise type(exc)(f"{key} not acknowledged ({exc.args[0]}): {what}", device=DEVICE, command=key) from exc

    def set_speed(self, levels: int | Sequence[int]) -> None:
        """Speed level 0..7 for every motor, or one per motor (B..G)."""
        data = p.encode_speed(levels)
        lv = (levels,) * 6 if isinstance(levels, int) else tuple(levels)
        self._levels = None                       # unknown until acknowledged
        self._retrying("S", lambda: self._ack("S", data))
        self._levels = lv

    def pause(self, seconds: float) -> None:
        """PAUSE in tenths of a second (rounded)."""
        tenths = int(round(seconds * 10))
        data = p.encode_pause(tenths)
        try:
            self._ack("P", data, extra_s=tenths / 10)
        except (DeviceTimeout, ProtocolError) as exc:
            # the controller answers READ only once the pause is over
            log.warning("SIR-1 PAUSE reply failed (%s); checking the controller with READ", exc)
            self._line.resync()
            self._read_checked()

    def home(self) -> tuple[int, ...]:
        """Go to the soft-home position (all counts 0); return it."""
        start, raw = self._read_checked()
        target = (0,) * 6
        delta = tuple(-s for s in start)
        bound = self._motion_bound(delta)
        try:
            self._ack("H", p.encode_home(), extra_s=bound)
        except (DeviceTimeout, ProtocolError) as exc:
            self._confirm_by_position(exc, "H", start, target, bound)
        self._stale_guard = raw if any(delta) else None
        return target

    def teach(self) -> None:
        """Hand the arm to the teach pendant."""
        self._retrying("T", lambda: self._ack("T", p.encode_teach()))


def parse_ack(reply: bytes, key: str) -> None:
    _tag(p.parse_ack, reply, key)


def _tag(fn, reply: bytes, key: str, *args):
    """Call a protocol parser; give its errors the device and command."""
    try:
        return fn(reply, *args)
    except DeviceError as exc:
        exc.device, exc.command = DEVICE, key
        raise
