"""Fault injection for the emulated devices, one spec per command.

A FaultSpec names a command (a key of sir1_protocol.COMMAND_KEYS,
astek_protocol.COMMAND_KEYS or presenter_protocol.COMMAND_KEYS: "ESC", "M",
"R", ..., "EO", "DF", ..., "REQ", plus "BANNER" for the sensor's empty-line
banner and "DATA" for its force records) and what goes wrong with the
device's reply to it:

    lost        the command never reaches the device: not executed, no reply
                (DATA: the record is not sent)
    noreply     nothing is sent (the command itself is still executed)
    delay       the reply is sent `s` seconds late (the device is busy meanwhile)
    garble      the middle byte of the reply has its top bit flipped
    truncate    only the first half of the reply is sent
    extra       junk bytes before and after the reply
    disconnect  the first half is sent, then the device disappears (the TCP
                connection is closed; a pty is closed and replaced by a new one)
    frozen      R: the previous READ reply is sent again; DATA: the previous
                record is sent again (a frozen sensor). No effect elsewhere.
    overlimit   M: the controller refuses the move as beyond a software limit;
                R: a count beyond a limit is reported; DATA: a saturated,
                flagged record. No effect elsewhere.

`count` replies are affected (0: every one from then on) after `after`
untouched ones. Command-line form: CMD:KIND[:count=N,after=N,s=SECONDS],
e.g. "R:garble", "DATA:frozen:count=0", "M:delay:s=0.5".
"""
from __future__ import annotations

import threading
from collections.abc import Iterable
from typing import Any
from dataclasses import dataclass, field

from runtime.devices import astek_protocol, presenter_protocol, sir1_protocol

KINDS = ("lost", "noreply", "delay", "garble", "truncate", "extra", "disconnect", "frozen", "overlimit")
DEVICE_OF = {**{k: "arm" for k in sir1_protocol.COMMAND_KEYS},
             **{k: "sensor" for k in astek_protocol.COMMAND_KEYS},
             **{k: "presenter" for k in presenter_protocol.COMMAND_KEYS}}
# where the content faults mean something; elsewhere they leave the reply alone
CONTENT_FAULTS = {"frozen": {"R", "DATA"}, "overlimit": {"M", "R", "DATA"}}
JUNK = b"\xff\x00#"


@dataclass
class FaultSpec:
    command: str
    kind: str
    count: int = 1
    after: int = 0
    delay_s: float = 1.0
    seen: int = field(default=0, compare=False)
    applied: int = field(default=0, compare=False)

    def __post_init__(self):
        if self.command not in DEVICE_OF:
            raise ValueError(f"unknown command {self.command!r}; known: {' '.join(DEVICE_OF)}")
        if self.kind not in KINDS:
            raise ValueError(f"unknown fault {self.kind!r}; known: {' '.join(KINDS)}")
        if self.count < 0 or self.after < 0 or self.delay_s < 0:
            raise ValueError("count, after and s must be >= 0")

    @property
    def device(self) -> str:
        return DEVICE_OF[self.command]

    @property
    def has_effect(self) -> bool:
        return self.kind not in CONTENT_FAULTS or self.command in CONTENT_FAULTS[self.kind]

    def __str__(self) -> str:
        opts = f":count={self.count},after={self.after}"
        if self.kind == "delay":
            opts += f",s={self.delay_s:g}"
        return f"{self.command}:{self.kind}{opts}"


def parse_fault(text: str) -> FaultSpec:
    """"CMD:KIND[:key=value,...]" -> FaultSpec (ValueError if malformed)."""
    parts = text.strip().split(":")
    if len(parts) not in (2, 3) or not parts[0] or not parts[1]:
        raise ValueError(f"fault {text!r}: expected CMD:KIND[:count=N,after=N,s=SECONDS]")
    kw: dict[str, Any] = {}
    if len(parts) == 3 and parts[2]:
        for item in parts[2].split(","):
            key, sep, value = item.partition("=")
            names = {"count": "count", "after": "after", "s": "delay_s"}
            if not sep or key.strip() not in names:
                raise ValueError(f"fault {text!r}: options are count=N, after=N, s=SECONDS")
            try:
                kw[names[key.strip()]] = (float if key.strip() == "s" else int)(value)
            except ValueError:
                raise ValueError(f"fault {text!r}: bad value {value!r}") from None
    return FaultSpec(parts[0].strip().upper(), parts[1].strip().lower(), **kw)


class FaultPlan:
    """The active specs; the emulators ask it once per reply."""

    def __init__(self, specs: Iterable[FaultSpec | str] = ()):
        self._lock = threading.Lock()
        self._specs: list[FaultSpec] = []
        for s in specs:
            self.add(s)

    def add(self, spec: FaultSpec | str) -> FaultSpec:
        spec = parse_fault(spec) if isinstance(spec, str) else spec
        with self._lock:
            self._specs.append(spec)
        return spec

    def clear(self) -> None:
        with self._lock:
            self._specs.clear()

    @property
    def specs(self) -> list[FaultSpec]:
        with self._lock:
            return list(self._specs)

    def take(self, command: str) -> FaultSpec | None:
        """The fault to apply to this reply to `command`, if any."""
        with self._lock:
            hit = None
            for s in self._specs:
                if s.command != command:
                    continue
                s.seen += 1
                if hit is None and s.seen > s.after and (s.count == 0 or s.applied < s.count):
                    s.applied += 1
                    hit = s
            return hit


# ------------------------------------------------------ byte-level damage


def garble(data: bytes) -> bytes:
    if not data:
        return data
    i = len(data) // 2
    return data[:i] + bytes([data[i] ^ 0x80]) + data[i + 1:]


def truncate(data: bytes) -> bytes:
    return data[:len(data) // 2]


def extra(data: bytes) -> bytes:
    return JUNK + data + JUNK
