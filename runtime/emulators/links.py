"""The device end of an emulated serial line: a pty or a loopback TCP socket.

Byte timing (on by default in `tal emulate`): at B baud, 8N1, a byte takes
10 / B s. Output is written in small chunks, each when its last byte would
have left a real UART, so the host sees replies arrive at the line's pace.
Input is paced too: a received chunk is handed to the device only when its
bytes would have finished arriving. A command/reply exchange of n bytes in
all therefore takes at least n * 10 / B s, as on the real line.
Simplification: a sensor that streams cannot receive while it sends a
record (the real line is full duplex); commands are a few bytes, so this
costs a few ms.

Neither end blocks the other: a pty whose host is not reading fills up and
then drops what the device sends (as a UART overrun would), and a TCP link
with no host connected drops its output.
"""
from __future__ import annotations

import errno
import fcntl
import logging
import os
import select
import socket
import termios
import time
import tty
from abc import ABC, abstractmethod
from typing import Callable

log = logging.getLogger(__name__)
BITS_PER_BYTE = 10
CHUNK_S = 0.002          # pace output in chunks of about this much line time


class Pacer:
    """Line-time bookkeeping for one line; the clock and sleep are injectable."""

    def __init__(self, baud: int, enabled: bool, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep):
        self.baud = int(baud)
        self.enabled = enabled
        self.clock, self.sleep = clock, sleep
        self._tx_free = 0.0
        self._rx_free = 0.0

    def byte_time(self) -> float:
        return BITS_PER_BYTE / self.baud

    def _until(self, t: float) -> None:
        dt = t - self.clock()
        if dt > 0:
            self.sleep(dt)

    def transmit(self, data: bytes, write: Callable[[bytes], None]) -> None:
        if not self.enabled or not data:
            write(data)
            return
        bt = self.byte_time()
        start = max(self.clock(), self._tx_free)
        step = max(1, int(CHUNK_S / bt))
        for i in range(0, len(data), step):
            part = data[i:i + step]
            self._until(start + (i + len(part)) * bt)
            write(part)
        self._tx_free = start + len(data) * bt

    def receive(self, n: int) -> None:
        """n bytes have just been read: wait until they would have arrived."""
        if not self.enabled or n <= 0:
            return
        done = max(self.clock(), self._rx_free) + n * self.byte_time()
        self._rx_free = done
        self._until(done)


class Link(ABC):
    """What a device emulator reads from and writes to."""

    def __init__(self, baud: int, byte_timing: bool):
        self.pacer = Pacer(baud, byte_timing)
        self.dropped = 0          # output bytes nobody could take
        self.on_url_change: Callable[[str], None] | None = None
        # a pipe in every select, so stopping the device wakes it at once
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_r, False)
        os.set_blocking(self._wake_w, False)

    def interrupt(self) -> None:
        """Wake a recv() that is waiting (the device is stopping)."""
        try:
            os.write(self._wake_w, b"x")
        except OSError:
            pass

    def _woken(self, ready) -> bool:
        if self._wake_r in ready:
            try:
                os.read(self._wake_r, 64)
            except OSError:
                pass
            return True
        return False

    def _close_wake(self) -> None:
        for fd in (self._wake_r, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass
        self._wake_r = self._wake_w = -1

    @property
    def baud(self) -> int:
        return self.pacer.baud

    @baud.setter
    def baud(self, value: int) -> None:
        self.pacer.baud = int(value)

    url: str

    @abstractmethod
    def recv(self, timeout: float) -> bytes:
        """Bytes from the host (b"" if none within timeout)."""

    @abstractmethod
    def send(self, data: bytes) -> None:
        """Bytes to the host, at the line's pace."""

    @abstractmethod
    def drop(self) -> None:
        """The device disappears from the line (fault injection)."""

    @abstractmethod
    def close(self) -> None: ...


def _termios_speed(baud: int):
    return getattr(termios, f"B{baud}", None)


class PtyLink(Link):
    """A pty pair; the host opens the slave path (the URL).

    We keep the slave open ourselves so the line survives the host closing
    and reopening it. With check_client_baud, bytes that arrive while the
    host's termios speed differs from the device's are dropped, as a UART at
    the wrong speed would see only framing errors: a host that forgets to
    follow a CR (change rate) hears nothing more.
    """

    def __init__(self, baud: int, byte_timing: bool, *, check_client_baud: bool = True,
                 link_path: str | None = None):
        super().__init__(baud, byte_timing)
        self.check_client_baud = check_client_baud
        self.link_path = link_path
        self.misframed = 0
        self._master = self._slave = -1
        self._open_pty()

    def _open_pty(self) -> None:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        attrs = termios.tcgetattr(self._slave)
        speed = _termios_speed(self.baud)
        if speed is not None:
            attrs[4] = attrs[5] = speed
            termios.tcsetattr(self._slave, termios.TCSANOW, attrs)
        flags = fcntl.fcntl(self._master, fcntl.F_GETFL)
        fcntl.fcntl(self._master, fcntl.F_SETFL, flags | os.O_NONBLOCK)
        self.url = os.ttyname(self._slave)
        if self.link_path:
            tmp = f"{self.link_path}.tmp{os.getpid()}"
            try:
                os.symlink(self.url, tmp)
                os.replace(tmp, self.link_path)
            except OSError as exc:
                log.warning("cannot link %s -> %s: %s", self.link_path, self.url, exc)
        if self.on_url_change:
            self.on_url_change(self.url)

    def _close_fds(self) -> None:
        for fd in (self._master, self._slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._master = self._slave = -1

    def _client_speed_ok(self) -> bool:
        if not self.check_client_baud:
            return True
        want = _termios_speed(self.baud)
        try:
            attrs = termios.tcgetattr(self._slave)
        except termios.error:
            return True
        return want is None or attrs[5] == want

    def recv(self, timeout: float) -> bytes:
        if self._master < 0:
            return b""
        ready, _, _ = select.select([self._master, self._wake_r], [], [], max(0.0, timeout))
        if self._woken(ready) or self._master not in ready:
            return b""
        try:
            data = os.read(self._master, 4096)
        except BlockingIOError:
            return b""
        except OSError as exc:
            if exc.errno == errno.EIO:
                return b""
            raise
        if data and not self._client_speed_ok():
            self.misframed += len(data)
            return b""
        self.pacer.receive(len(data))
        return data

    def _write(self, part: bytes) -> None:
        view = memoryview(part)
        while view:
            try:
                n = os.write(self._master, view)
            except BlockingIOError:
                self.dropped += len(view)      # the host is not reading: overrun
                return
            except OSError:
                self.dropped += len(view)
                return
            view = view[n:]

    def send(self, data: bytes) -> None:
        if self._master >= 0:
            self.pacer.transmit(data, self._write)

    def drop(self) -> None:
        # the new pty exists (and self.url names it) before the host sees the old one go
        old, old_fds = self.url, (self._master, self._slave)
        self._open_pty()
        for fd in old_fds:
            try:
                os.close(fd)
            except OSError:
                pass
        log.info("pty %s closed (fault); the device is now at %s", old, self.url)

    def close(self) -> None:
        self._close_fds()
        self._close_wake()
        if self.link_path:
            try:
                if os.path.islink(self.link_path):
                    os.unlink(self.link_path)
            except OSError:
                pass


class TcpLink(Link):
    """A listening socket on 127.0.0.1 only; one host at a time (a second
    connection is closed at once, like a second program opening a tty)."""

    def __init__(self, baud: int, byte_timing: bool, *, port: int = 0):
        super().__init__(baud, byte_timing)
        self._srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._srv.bind(("127.0.0.1", int(port)))
        except OSError:
            self._srv.close()
            raise
        self._srv.listen(2)
        self.port = self._srv.getsockname()[1]
        self.url = f"socket://127.0.0.1:{self.port}"
        self._client: socket.socket | None = None

    @property
    def connected(self) -> bool:
        return self._client is not None

    @property
    def address(self) -> tuple[str, int]:
        """Where the socket listens (host, port)."""
        return self._srv.getsockname()[:2]

    def _accept(self) -> None:
        conn, _ = self._srv.accept()
        if self._client is not None and not self._client_gone():
            conn.close()
            return
        self._hang_up()
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn.setblocking(False)       # a host that stops reading must not stall the device
        self._client = conn

    def _client_gone(self) -> bool:
        """The current host has hung up but we have not read its EOF yet
        (a quick reconnect): peek without taking its pending bytes."""
        assert self._client is not None     # the caller has a client
        try:
            return self._client.recv(1, socket.MSG_PEEK) == b""
        except BlockingIOError:
            return False
        except OSError:
            return True

    def _hang_up(self) -> None:
        if self._client is not None:
            try:
                self._client.close()
            except OSError:
                pass
            self._client = None

    def recv(self, timeout: float) -> bytes:
        if self._srv.fileno() < 0:
            return b""
        socks: list[socket.socket | int] = [self._srv, self._wake_r]
        if self._client:
            socks.append(self._client)
        ready, _, _ = select.select(socks, [], [], max(0.0, timeout))
        if self._woken(ready):
            return b""
        if self._srv in ready:
            self._accept()
        if self._client is not None and self._client in ready:
            try:
                data = self._client.recv(4096)
            except BlockingIOError:
                return b""
            except OSError:
                data = b""
            if not data:
                self._hang_up()
                return b""
            self.pacer.receive(len(data))
            return data
        return b""

    def _write(self, part: bytes) -> None:
        if self._client is None:
            self.dropped += len(part)
            return
        view = memoryview(part)
        while view:
            try:
                n = self._client.send(view)
            except BlockingIOError:
                self.dropped += len(view)      # the host is not reading: overrun
                return
            except OSError:
                self.dropped += len(view)
                self._hang_up()
                return
            view = view[n:]

    def send(self, data: bytes) -> None:
        self.pacer.transmit(data, self._write)

    def drop(self) -> None:
        if self._client is not None:
            try:
                self._client.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        self._hang_up()

    def close(self) -> None:
        self._hang_up()
        self._srv.close()
        self._close_wake()
