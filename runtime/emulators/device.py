"""What both device emulators share: the thread, the command lines, fault delivery."""
from __future__ import annotations

import logging
import threading

from .faults import FaultPlan, FaultSpec, extra, garble, truncate
from .links import Link
from .world import SharedWorld

log = logging.getLogger(__name__)
MAX_LINE = 256            # a "command" longer than this is line noise


class DeviceEmulator:
    name = "device"

    def __init__(self, link: Link, world: SharedWorld, faults: FaultPlan | None = None):
        self.link = link
        self.world = world
        self.faults = faults if faults is not None else FaultPlan()
        self.errors: list[BaseException] = []   # bugs in the device loop; should stay empty
        self.commands = 0                       # command lines handled
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._pending = bytearray()

    # ------------------------------------------------------------ lifecycle

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name=f"emulator-{self.name}", daemon=True)
        self._thread.start()

    def request_stop(self) -> None:
        self._stop.set()
        self.link.interrupt()

    def stop(self, timeout: float = 5.0) -> None:
        self.request_stop()
        if self._thread is not None:
            self._thread.join(timeout)
            if self._thread.is_alive():
                log.error("%s emulator thread did not stop", self.name)
            self._thread = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self.step()
            except Exception as exc:  # noqa: BLE001 - keep serving; the test suite checks .errors
                log.exception("%s emulator error", self.name)
                self.errors.append(exc)
                self._stop.wait(0.01)

    def step(self) -> None:
        """One turn of the serving loop: answer each complete command line that has arrived."""
        for line in self.read_lines(0.05):
            if self._stop.is_set():
                return
            self.handle(line)

    def handle(self, line: bytes) -> None:
        raise NotImplementedError

    # --------------------------------------------------------------- input

    def read_lines(self, timeout: float) -> list[bytes]:
        """Complete commands (CR-terminated, LF dropped) received so far."""
        data = self.link.recv(timeout)
        if not data:
            return []
        self._pending += data.replace(b"\n", b"")
        lines = []
        while True:
            i = self._pending.find(b"\r")
            if i < 0:
                break
            lines.append(bytes(self._pending[:i]))
            del self._pending[:i + 1]
        if len(self._pending) > MAX_LINE:
            self._pending.clear()
        self.commands += len(lines)
        return lines

    # -------------------------------------------------------------- output

    def wait(self, seconds: float) -> bool:
        """Sleep, unless the emulator is stopping (then True)."""
        return self._stop.wait(seconds)

    def deliver(self, data: bytes, fault: FaultSpec | None) -> None:
        kind = fault.kind if fault is not None else None
        if kind in ("noreply", "lost"):
            return
        if kind == "delay" and fault is not None and self.wait(fault.delay_s):
            return
        if kind == "garble":
            data = garble(data)
        elif kind == "truncate":
            data = truncate(data)
        elif kind == "extra":
            data = extra(data)
        elif kind == "disconnect":
            self.link.send(truncate(data))
            self.link.drop()
            return
        self.link.send(data)
