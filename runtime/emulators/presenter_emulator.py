"""The object presentation system, emulated (formats: runtime.devices.presenter_protocol).

REQ(OBJNAME) asks the world to present the part (World.present); GNT(POSOBJ)
carries the pose the world's vision system located it at. A world without a
conveyor, or a part it cannot present, answers NAK with the reason.
"""
from __future__ import annotations

from runtime.devices import presenter_protocol as p
from runtime.devices.errors import ProtocolError

from .device import DeviceEmulator


class PresenterEmulator(DeviceEmulator):
    name = "presenter"

    def __init__(self, link, world, faults=None):
        super().__init__(link, world, faults)
        self.requests: list[str] = []       # every object asked for, for tests

    def handle(self, line: bytes) -> None:
        fault = self.faults.take("REQ")
        if fault is not None and fault.kind == "lost":
            return
        try:
            name = p.parse_request(line)
        except ProtocolError:
            self.deliver(p.encode_refusal("syntax"), fault)
            return
        self.requests.append(name)
        try:
            reply = p.encode_grant(self.world.present(name))
        except NotImplementedError as exc:
            reply = p.encode_refusal(str(exc) or "no conveyor")
        except ValueError as exc:
            reply = p.encode_refusal(str(exc) or f"cannot present {name}")
        self.deliver(reply, fault)
