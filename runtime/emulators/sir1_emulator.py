"""The SIR-1 controller, emulated (formats: runtime.devices.sir1_protocol).

It runs one command at a time, as the controller does: a MOVE answers '?'
only when the world says the motors have stopped, and commands that arrive
meanwhile wait their turn.
"""
from __future__ import annotations

from runtime.devices import sir1_protocol as p
from runtime.devices.errors import ProtocolError
from runtime.devices.sir1_model import controller_limits

from .device import DeviceEmulator
from .faults import FaultPlan, FaultSpec
from .links import Link
from .world import SharedWorld

MOTION_POLL_S = 0.005


class Sir1Emulator(DeviceEmulator):
    name = "arm"

    def __init__(self, link: Link, world: SharedWorld, faults: FaultPlan | None = None, *,
                 host_mode: bool = True, status: int = 0x3F, limits: dict | None = None,
                 speed: int = p.DEFAULT_SPEED):
        super().__init__(link, world, faults)
        self.host_mode = host_mode      # False: the controller ignores the host (thesis open_com1)
        self.status = status
        self.limits = limits if limits is not None else controller_limits()
        self.levels = [speed] * 8
        self.ports = [0, 0]
        self._last: dict[str, bytes] = {}

    def handle(self, line: bytes) -> None:
        if not self.host_mode:
            return
        try:
            cmd = p.parse_command(line)
        except ProtocolError:
            key = line[:1].decode("latin-1")
            self.deliver(p.encode_refusal(p.ERR_SYNTAX), self.faults.take(key))
            return
        fault = self.faults.take(cmd.key)
        if fault is not None and fault.kind == "lost":
            return
        reply = getattr(self, "_do_" + cmd.key)(cmd, fault)
        if reply is None:            # stopping
            return
        if fault is not None and fault.kind == "frozen" and cmd.key == "R" and "R" in self._last:
            reply = self._last["R"]
        self._last[cmd.key] = reply
        self.deliver(reply, fault)

    # ------------------------------------------------------------ commands

    def _wait_motion(self) -> bool:
        while self.world.arm_moving():
            if self.wait(MOTION_POLL_S):
                return False
        return True

    def _move(self, delta) -> bytes | None:
        target = [s + d for s, d in zip(self.world.arm_steps(), delta)]
        k = p.check_limits(target, self.limits)
        if k:
            return p.encode_refusal(k)
        self.world.command_move(delta, self.levels[:6])
        return p.encode_done() if self._wait_motion() else None

    def _do_ESC(self, cmd, fault):
        return p.encode_status(self.status)

    def _do_M(self, cmd, fault: FaultSpec | None):
        delta = cmd.args[:6]
        if fault is not None and fault.kind == "overlimit":
            moving = [i for i, d in enumerate(delta) if d]
            return p.encode_refusal((moving[0] if moving else 0) + 1)
        reply = self._move(delta)
        if reply == p.encode_done():
            self.ports = [v if v is not None else old for v, old in zip(cmd.args[6:8], self.ports)]
        return reply

    def _do_S(self, cmd, fault):
        self.levels = [v if v is not None else old for v, old in zip(cmd.args, self.levels)]
        return p.encode_done()

    def _do_P(self, cmd, fault):
        return None if self.wait(cmd.args[0] / 10) else p.encode_done()

    def _do_H(self, cmd, fault):
        return self._move([-s for s in self.world.arm_steps()])

    def _do_T(self, cmd, fault):
        return p.encode_done()   # the teach pendant is not emulated

    def _do_R(self, cmd, fault: FaultSpec | None):
        steps = self.world.arm_steps()
        values = [steps[p.JOINTS.index(a)] if a in p.JOINTS else self.ports[a == "Y"] for a in cmd.args]
        if fault is not None and fault.kind == "overlimit":
            for i, a in enumerate(cmd.args):
                lim = self.limits.get(a)
                if lim is not None:
                    values[i] = lim[1] + 100     # an encoder glitch beyond the limit
                    break
        return p.encode_positions(values)
