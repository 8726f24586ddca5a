"""The object presentation system, emulated (formats: runtime.devices.presenter_protocol).

REQ(OBJNAME) asks the world to present the part (World.present); GNT(POSOBJ)
carries the pose the world's vision system located it at. A world without a
conveyor, or a part it cannot present, answers NAK with the reason.
"""
from __future__ import annotations

from runtime.devices import presenter_protocol as p
from runtime.devices.errors import ProtocolError

from .device import DeviceEmulator
from .faults import FaultPlan
from .links import Link
from .world import SharedWorld


POLL_S = 0.02              # how often a presentation that takes time is asked for its grant


class PresenterEmulator(DeviceEmulator):
    name = "presenter"

    def __init__(self, link: Link, world: SharedWorld, faults: FaultPlan | None = None):
        super().__init__(link, world, faults)
        self.requests: list[str] = []       # every object asked for, for tests

    def handle(self, line: bytes) -> None:
        fault = self.faults.take("REQ")
        if fault is not None and fault.kind == "lost":
            return
        try:
            name, stop = p.parse_request_mode(line)
        except ProtocolError:
            self.deliver(p.encode_refusal("syntax"), fault)
            return
        self.requests.append(name)
        try:
            # a belt that takes time: the world is asked, as its time passes, until the part is located
            grant = self.world.present(name, stop)
            while grant is None:
                if self.wait(POLL_S):
                    return
                grant = self.world.grant(name)
            reply = p.encode_grant(grant[:6], *((grant[6:9], grant[9]) if len(grant) == 10 else ()))
        except NotImplementedError as exc:
            reply = p.encode_refusal(str(exc) or "no conveyor")
        except ValueError as exc:
            reply = p.encode_refusal(str(exc) or f"cannot present {name}")
        self.deliver(reply, fault)
