"""A serial line with deadlines: the I/O layer both drivers stand on.

The port is always `serial.serial_for_url`, so a device can be a tty, a pty
path, `socket://127.0.0.1:PORT` or `loop://`. pyserial's own timeout is kept
short and fixed (changing it reconfigures a tty every time); every read loops
against an absolute deadline of ours, so no call can block longer than the
deadline plus one poll interval.
"""
from __future__ import annotations

import time

import serial

_TermiosError: type[Exception]
try:
    from termios import error as _TermiosError   # tcdrain/tcflush/tcsetattr raise it, not OSError
except ImportError:  # not a POSIX system
    class _NoTermiosError(Exception):
        pass
    _TermiosError = _NoTermiosError

from .errors import DeviceDisconnected, DeviceError, DeviceTimeout, ProtocolError

BITS_PER_BYTE = 10   # 8N1: start + 8 data + stop
IO_ERRORS = (serial.SerialException, OSError, _TermiosError)


class SerialLine:
    def __init__(self, url: str, baud: int, timeout_s: float, *, device: str, poll_s: float | None = None):
        if timeout_s <= 0:
            raise ValueError("timeout_s must be > 0")
        self.url = url
        self.baud = int(baud)
        self.timeout_s = float(timeout_s)
        self.device = device
        self.poll_s = poll_s if poll_s is not None else min(0.02, self.timeout_s / 4)
        self._ser = None
        self._socket = url.startswith("socket://")
        self._rx = bytearray()

    # ------------------------------------------------------------ lifecycle

    @property
    def is_open(self) -> bool:
        return self._ser is not None

    def open(self) -> None:
        if self._ser is not None:
            return
        kw = dict(baudrate=self.baud, timeout=self.poll_s, write_timeout=self.timeout_s)
        try:
            try:
                self._ser = serial.serial_for_url(self.url, exclusive=True, **kw)
            except (ValueError, TypeError, NotImplementedError):
                self._ser = serial.serial_for_url(self.url, **kw)   # no exclusive access here
        except IO_ERRORS as exc:
            raise DeviceDisconnected(f"cannot open {self.url}: {exc}", device=self.device) from None
        self._rx.clear()

    def close(self) -> None:
        ser, self._ser = self._ser, None
        if ser is not None:
            try:
                ser.close()
            except IO_ERRORS:
                pass

    def set_baud(self, baud: int) -> None:
        """Change our end's line speed (a no-op on sockets, real on ttys and ptys)."""
        self.baud = int(baud)
        if self._ser is not None:
            try:
                self._ser.baudrate = self.baud
            except IO_ERRORS + (ValueError,) as exc:
                raise DeviceDisconnected(f"cannot set {baud} baud: {exc}", device=self.device) from None

    # -------------------------------------------------------------- timing

    def byte_time(self) -> float:
        return BITS_PER_BYTE / self.baud

    def transfer_time(self, n_bytes: int) -> float:
        return n_bytes * self.byte_time()

    def deadline(self, n_bytes: int = 0, extra_s: float = 0.0) -> float:
        """An absolute deadline: the timeout, plus the line time of n_bytes, plus extra."""
        return time.monotonic() + self.timeout_s + self.transfer_time(n_bytes) + extra_s

    # ----------------------------------------------------------------- I/O

    def _port(self):
        if self._ser is None:
            raise DeviceError("port is not open", device=self.device)
        return self._ser

    def write(self, data: bytes, command: str | None = None) -> None:
        ser = self._port()
        try:
            ser.write(data)   # no flush(): tcdrain has no timeout
        except serial.SerialTimeoutException:
            raise DeviceTimeout("write timed out", device=self.device, command=command) from None
        except IO_ERRORS as exc:
            raise DeviceDisconnected(f"write failed: {exc}", device=self.device, command=command) from None

    def _fill(self, command: str | None) -> bool:
        """Read what is there (waiting at most one poll). True if bytes came."""
        ser = self._port()
        try:
            n = ser.in_waiting
            chunk = ser.read(n if n > 1 else 1)
        except IO_ERRORS as exc:
            raise DeviceDisconnected(f"read failed: {exc}", device=self.device, command=command) from None
        if chunk:
            self._rx += chunk
            return True
        return False

    def read_until(self, terminator: bytes, deadline: float, *, max_bytes: int = 4096,
                   command: str | None = None) -> bytes:
        """Bytes up to and including the first `terminator`."""
        while True:
            i = self._rx.find(terminator)
            if i >= 0:
                end = i + len(terminator)
                out = bytes(self._rx[:end])
                del self._rx[:end]
                return out
            if len(self._rx) > max_bytes:
                junk = bytes(self._rx)
                self._rx.clear()
                raise ProtocolError(f"no {terminator!r} within {max_bytes} bytes", reply=junk,
                                    device=self.device, command=command)
            if time.monotonic() >= deadline:
                self._expired(command)
            self._fill(command)

    def _expired(self, command: str | None):
        """The deadline passed: silence is a timeout, a part of a reply is a
        truncated (or garbled) reply."""
        partial = bytes(self._rx)
        self._rx.clear()
        if partial:
            raise ProtocolError(f"incomplete reply {partial[-80:]!r}", reply=partial,
                                device=self.device, command=command)
        raise DeviceTimeout("no reply", device=self.device, command=command)

    def read_exact(self, n: int, deadline: float, *, command: str | None = None) -> bytes:
        while len(self._rx) < n:
            if time.monotonic() >= deadline:
                self._expired(command)
            self._fill(command)
        out = bytes(self._rx[:n])
        del self._rx[:n]
        return out

    # buffer primitives for streamed data (the sensor's records)

    def pump(self, command: str | None = None) -> None:
        """Move what has arrived into our buffer, without waiting. Bounded: a
        stream that keeps coming is left for the next call."""
        ser = self._port()
        end = time.monotonic() + self.poll_s
        try:
            while time.monotonic() < end:
                n = ser.in_waiting
                if not n:
                    return
                chunk = self._read_nowait(ser) if self._socket else ser.read(n)
                if not chunk:
                    return
                self._rx += chunk
        except IO_ERRORS as exc:
            raise DeviceDisconnected(f"read failed: {exc}", device=self.device, command=command) from None

    def _read_nowait(self, ser) -> bytes:
        # a socket's in_waiting only says "readable"; with timeout 0 one read
        # takes all that is there (changing a socket's timeout costs nothing,
        # unlike a tty's, which is reconfigured)
        ser.timeout = 0
        try:
            return ser.read(1 << 16)
        finally:
            ser.timeout = self.poll_s

    def wait_more(self, deadline: float, command: str | None = None) -> None:
        """Wait (at most one poll, never past the deadline) for more bytes."""
        if time.monotonic() < deadline:
            self._fill(command)

    def buffered(self) -> int:
        return len(self._rx)

    def pop_complete(self, terminator: bytes) -> list[bytes]:
        """Every complete segment in the buffer (terminator included)."""
        out: list[bytes] = []
        while True:
            i = self._rx.find(terminator)
            if i < 0:
                return out
            end = i + len(terminator)
            out.append(bytes(self._rx[:end]))
            del self._rx[:end]

    def clear_buffer(self) -> None:
        self._rx.clear()

    def read_available(self, command: str | None = None) -> bytes:
        """Everything that has arrived so far, without waiting for more."""
        self.pump(command)
        out = bytes(self._rx)
        self._rx.clear()
        return out

    def discard_input(self) -> None:
        """Drop whatever is waiting: before a command, anything there is stale."""
        self._rx.clear()
        ser = self._port()
        try:
            ser.reset_input_buffer()
        except IO_ERRORS as exc:
            raise DeviceDisconnected(f"flush failed: {exc}", device=self.device) from None
        self.read_available()   # sockets have no input buffer to reset

    def resync(self, budget_s: float | None = None) -> None:
        """After an error: wait until the line has been quiet for a while (late
        or extra bytes of the failed exchange arrive and are dropped), at most
        `budget_s` (default: the timeout)."""
        quiet_s = max(2 * self.poll_s, 20 * self.byte_time())
        end = time.monotonic() + (self.timeout_s if budget_s is None else budget_s)
        last = time.monotonic()
        self._rx.clear()
        while True:
            now = time.monotonic()
            if now - last >= quiet_s or now >= end:
                break
            if self._fill(None):
                self._rx.clear()
                last = time.monotonic()
        self._rx.clear()


def tag(exc: DeviceError, device: str, command: str | None) -> DeviceError:
    """Give a protocol parser's error the device and command it came from."""
    exc.device, exc.command = device, command
    return exc
