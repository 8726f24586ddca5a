"""Typed errors of the serial devices (SIR-1 controller, Astek FS6-120A).

Every driver call either returns or raises one of these, within a bound in
time. The executor decides what to do with them (retry the task, stop the
cell); the drivers themselves only retry reads that are safe to repeat.
"""
from __future__ import annotations


class DeviceError(Exception):
    """Base of every device failure. `device` and `command` say where."""

    def __init__(self, message: str, *, device: str | None = None, command: str | None = None):
        super().__init__(message)
        self.device = device
        self.command = command

    def __str__(self) -> str:
        where = "/".join(x for x in (self.device, self.command) if x)
        return f"{where}: {self.args[0]}" if where else str(self.args[0])


class DeviceTimeout(DeviceError):
    """The device did not answer (completely) within the command's deadline."""

    def __init__(self, message: str, *, partial: bytes = b"", **kw):
        super().__init__(message, **kw)
        self.partial = partial


class ProtocolError(DeviceError):
    """A garbled, truncated, unexpected or refused (syntax) reply."""

    def __init__(self, message: str, *, reply: bytes = b"", **kw):
        super().__init__(message, **kw)
        self.reply = reply


class DeviceDisconnected(DeviceError):
    """The line is gone: the port cannot be opened, or closed under us."""


class LimitExceeded(DeviceError):
    """An over-range sensor reading, a position beyond the software limits,
    or a move the controller (or the driver, before sending) refused."""

    def __init__(self, message: str, *, value=None, **kw):
        super().__init__(message, **kw)
        self.value = value


class StaleData(DeviceError):
    """A value that stopped changing when it must change: a frozen sensor
    (bit-identical records while the arm moves) or an encoder reading that
    did not follow a confirmed move."""

    def __init__(self, message: str, *, value=None, **kw):
        super().__init__(message, **kw)
        self.value = value
