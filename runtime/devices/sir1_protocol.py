"""SIR-1 host-mode protocol: pure encode / parse, no I/O.

This docstring is the one place where the byte formats are written down; the
driver (runtime.devices.sir1) and the emulator (runtime.emulators.sir1_emulator)
both use the functions below, so they cannot drift apart.

Line: 9600 baud, 8N1 (thesis Appendix E, cominit2). Host commands end with
CR LF (the thesis's cari_ret); the controller takes CR as the end of a command
and ignores LF.

Host -> controller (thesis Appendix A, C)
    ESC CR LF            enter host mode
    M b,s,e,p,r,g[,x,y]  MOVE: RELATIVE step counts; an empty field means 0
                         (the thesis's move() leaves zero fields empty)
    S b,s,e,p,r,g[,x,y]  SPEED: levels 0..7 per motor; empty field = unchanged
    P t                  PAUSE for 0.1 * t s, t in 0..32767
    H                    HOME: go to the soft-home position (all counts 0)
    T                    TEACH: hand control to the teach pendant
    R B,S,E,P,R,G        READ: absolute encoder counts of the named axes,
                         in the order asked (X, Y give the output ports)

Controller -> host. The thesis gives the status byte and the READ field width
(act_posit reads 7 characters per field, possibly after a '?'); the rest is our
choice:
    * Every command ends with the ready prompt '?'. The thesis host never
      consumed it after MOVE, which is why its act_posit() may see a '?'
      before the READ data; parse_positions() accepts that stray prompt too.
    * ESC: one raw status byte whose bits name the working motors (thesis
      diagnostic(): 1 base, 2 shoulder, 4 elbow, 8 pitch, 16 roll, 32 gripper,
      64 X, 128 Y), then '?'. A healthy arm answers 0x3F, which happens to be
      '?' itself, so this reply is read as exactly two bytes. The status byte
      has no check of its own: a corrupted one cannot be detected.
    * MOVE: nothing while the motors run, '?' once every motor has stopped.
      A move that would leave a software limit is refused before any motor
      runs: 'E' + the joint number 1..6 (numbered as the thesis's error()) +
      CR LF + '?'.
    * SPEED, TEACH: '?' at once. PAUSE: '?' after the pause. HOME: '?' when
      the arm is home.
    * READ: each field is exactly 7 characters, the count right-justified in
      6 columns then ',' (CR after the last field), then '?'. Six fields make
      43 bytes: "     0,   120,  -910,     0,     0,     0\r?".
    * A command the controller cannot parse: 'E0' CR LF '?'.

Software step limits: the limits in force come from the robot model
(runtime.devices.sir1_model.controller_limits(): Table 4.1's ranges in steps);
STEP_LIMITS below holds Appendix D's listing limits (base +-600, shoulder
-910..1200, elbow -810..1270, pitch -280..630, roll -280..490), the fallback
when the model cannot be loaded. The thesis gives none for the gripper; we
apply none.

Motion timing (the thesis gives only the 460 mm/s finger-tip maximum, §2.4):
see MotionModel. It is shared by the emulator's kinematic world (how long a
move takes) and the driver (how long to wait for a MOVE before giving up).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Sequence

from .errors import LimitExceeded, ProtocolError

JOINTS = ("B", "S", "E", "P", "R", "G")          # base, shoulder, elbow, pitch, roll, gripper
JOINT_NAMES = ("BASE", "SHOULDER", "ELBOW", "WRIST PITCH", "WRIST ROLL", "GRIPPER")
AXES = JOINTS + ("X", "Y")                       # X, Y: the output ports of Appendix A
MOTOR_BITS = {"B": 1, "S": 2, "E": 4, "P": 8, "R": 16, "G": 32, "X": 64, "Y": 128}

# (low, high) steps, inclusive; None = no software limit. Appendix D (fallback only).
STEP_LIMITS: dict[str, tuple[int, int] | None] = {
    "B": (-600, 600),
    "S": (-910, 1200),
    "E": (-810, 1270),
    "P": (-280, 630),
    "R": (-280, 490),
    "G": None,
}

ESC = b"\x1b"
CR = b"\r"
EOL = b"\r\n"
PROMPT = b"?"
SPEED_LEVELS = range(0, 8)
DEFAULT_SPEED = 4            # power-on level of the emulated controller (our choice)
PAUSE_MAX = 32767
STEP_FIELD_MAX = 32767       # the thesis's send_int writes at most 5 digits
FIELD_WIDTH = 7              # characters per READ field, separator included
ERR_SYNTAX = 0               # refusal code for a command the controller cannot parse

COMMAND_KEYS = ("ESC", "M", "S", "P", "H", "T", "R")   # names used by fault specs


# ---------------------------------------------------------------- host side


def _ints(values: Sequence[int], n: int, what: str) -> tuple[int, ...]:
    vals = tuple(values)
    if len(vals) != n or not all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
        raise ValueError(f"{what}: expected {n} integers, got {values!r}")
    return vals


def encode_host_mode() -> bytes:
    return ESC + EOL


def encode_move(delta: Sequence[int], ports: tuple[int, int] | None = None) -> bytes:
    """MOVE by relative steps (B,S,E,P,R,G); zero fields are left empty."""
    d = _ints(delta, 6, "MOVE")
    if any(abs(v) > STEP_FIELD_MAX for v in d):
        raise ValueError(f"MOVE: step counts must be within +-{STEP_FIELD_MAX}: {d}")
    fields = ["" if v == 0 else str(v) for v in d]
    if ports is not None:
        fields += [str(int(p)) for p in ports]
    return b"M " + ",".join(fields).encode() + EOL


def encode_speed(levels: int | Sequence[int]) -> bytes:
    lv = (levels,) * 6 if isinstance(levels, int) else _ints(levels, 6, "SPEED")
    if any(v not in SPEED_LEVELS for v in lv):
        raise ValueError(f"SPEED: levels must be 0..7: {lv}")
    return b"S " + ",".join(str(v) for v in lv).encode() + EOL


def encode_pause(tenths: int) -> bytes:
    if not 0 <= tenths <= PAUSE_MAX:
        raise ValueError(f"PAUSE: t must be 0..{PAUSE_MAX} tenths of a second: {tenths}")
    return b"P " + str(tenths).encode() + EOL


def encode_home() -> bytes:
    return b"H" + EOL


def encode_teach() -> bytes:
    return b"T" + EOL


def encode_read(axes: str = "BSEPRG") -> bytes:
    if not axes or any(a not in AXES for a in axes):
        raise ValueError(f"READ: axes must be among {''.join(AXES)}: {axes!r}")
    return b"R " + ",".join(axes).encode() + EOL


def parse_status(reply: bytes) -> int:
    """ESC reply: status byte + '?'."""
    if len(reply) != 2 or reply[1:] != PROMPT:
        raise ProtocolError(f"host-mode reply is not <status>'?': {reply!r}", reply=reply)
    return reply[0]


_REFUSAL = re.compile(rb"E([0-9])\r\n\?")


def parse_ack(reply: bytes) -> None:
    """Reply to MOVE, SPEED, PAUSE, HOME, TEACH: '?' or a refusal."""
    if reply == PROMPT:
        return
    m = _REFUSAL.fullmatch(reply)
    if m:
        code = int(m.group(1))
        if code == ERR_SYNTAX:
            raise ProtocolError("controller could not parse the command", reply=reply)
        if 1 <= code <= 6:
            raise LimitExceeded(f"controller refused: VALUE OUT OF RANGE '{JOINT_NAMES[code - 1]}'",
                                value=JOINTS[code - 1])
    raise ProtocolError(f"unexpected reply {reply!r}", reply=reply)


def reply_length(n_fields: int) -> int:
    return FIELD_WIDTH * n_fields + 1


def parse_positions(reply: bytes, n_fields: int = 6) -> tuple[int, ...]:
    """READ reply -> counts. A stray '?' before the data is accepted (act_posit)."""
    if reply.startswith(PROMPT) and len(reply) == reply_length(n_fields) + 1:
        reply = reply[1:]
    if len(reply) != reply_length(n_fields) or not reply.endswith(PROMPT):
        raise ProtocolError(f"READ reply of {len(reply)} bytes, expected {reply_length(n_fields)}",
                            reply=reply)
    out = []
    for i in range(n_fields):
        field = reply[i * FIELD_WIDTH:(i + 1) * FIELD_WIDTH]
        sep = b"\r" if i == n_fields - 1 else b","
        if field[-1:] != sep or not re.fullmatch(rb" *-?[0-9]+", field[:-1]):
            raise ProtocolError(f"garbled READ field {field!r}", reply=reply)
        out.append(int(field[:-1]))
    return tuple(out)


@dataclass(frozen=True)
class MotorStatus:
    """The host-mode status byte (thesis diagnostic())."""

    byte: int

    @property
    def working(self) -> tuple[str, ...]:
        return tuple(a for a in AXES if self.byte & MOTOR_BITS[a])

    @property
    def arm_ok(self) -> bool:
        """All six arm motors (B..G) report working."""
        return all(self.byte & MOTOR_BITS[a] for a in JOINTS)


def check_limits(steps: Sequence[int], limits=STEP_LIMITS) -> int:
    """0 if the absolute counts are within the software limits, else the
    thesis's joint number (1..6) of the first one outside."""
    for i, (axis, value) in enumerate(zip(JOINTS, steps)):
        lim = limits.get(axis)
        if lim is not None and not lim[0] <= value <= lim[1]:
            return i + 1
    return 0


# ---------------------------------------------------------- controller side


@dataclass(frozen=True)
class Command:
    key: str                    # one of COMMAND_KEYS
    args: tuple = ()


def _fields(text: str) -> list[str]:
    return [f.strip() for f in text.split(",")] if text.strip() else []


def parse_command(line: bytes) -> Command:
    """One host command (without its CR; LFs already removed)."""
    if line == ESC:
        return Command("ESC")
    try:
        text = line.decode("ascii")
    except UnicodeDecodeError:
        raise ProtocolError("non-ASCII command", reply=line) from None
    if not text or not text.isprintable():
        raise ProtocolError("empty or unprintable command", reply=line)
    key, rest = text[0], text[1:]
    try:
        if key == "M":
            f = _fields(rest)
            if len(f) > 8:
                raise ValueError
            steps = [int(x) if x else 0 for x in f[:6]] + [0] * (6 - len(f[:6]))
            # x, y: the output ports' pattern, None when the field is absent
            ports = [int(x) if x else None for x in f[6:]] + [None] * (8 - max(6, len(f)))
            if any(abs(v) > STEP_FIELD_MAX for v in steps):
                raise ValueError
            return Command("M", tuple(steps + ports))
        if key == "S":
            f = _fields(rest)
            if len(f) > 8:
                raise ValueError
            vals = [int(x) if x else None for x in f] + [None] * (8 - len(f))
            if any(v is not None and v not in SPEED_LEVELS for v in vals):
                raise ValueError
            return Command("S", tuple(vals))
        if key == "P":
            t = int(rest)
            if not 0 <= t <= PAUSE_MAX:
                raise ValueError
            return Command("P", (t,))
        if key in "HT" and not rest.strip():
            return Command(key)
        if key == "R":
            f = _fields(rest)
            if not f or any(a not in AXES for a in f):
                raise ValueError
            return Command("R", tuple(f))
    except ValueError:
        pass
    raise ProtocolError(f"cannot parse command {text!r}", reply=line)


def encode_status(byte: int) -> bytes:
    return bytes([byte & 0xFF]) + PROMPT


def encode_done() -> bytes:
    return PROMPT


def encode_refusal(code: int) -> bytes:
    return b"E%d" % code + EOL + PROMPT


def encode_positions(values: Sequence[int]) -> bytes:
    parts = [b"%6d," % v for v in values]
    if not parts:
        raise ValueError("READ of no axes")
    parts[-1] = parts[-1][:-1] + CR
    return b"".join(parts) + PROMPT


# ------------------------------------------------------------- motion model


@dataclass(frozen=True)
class MotionModel:
    """How long the controller takes to run a move (a per-motor step-rate model).

    At speed level L a motor steps at top_rate * (L + 1) / 8 steps/s, where
    top_rate is the rate at which that motor ALONE would move the finger tip
    at the 460 mm/s maximum of §2.4, for the tip as far from its axis as it
    gets (lever_mm). When several motors run at once their worst-case tip
    speeds add (triangle inequality), so all rates of the move are scaled down
    together until the sum is at most 460 mm/s: the finger tip never exceeds it.

    Every motor runs at its own rate (Appendix A: "every motor has its own
    moving speed"), so they do not finish together; the move takes as long
    as its slowest motor. The levers are worst cases, not the arm's pose:
    the real controller is likely faster for short reaches.
    """

    # degrees per step, B S E P R: Appendix C position() (the elbow is 0.023
    # there but 0.02 in Appendix D; we take 0.023, as the robot model should).
    deg_per_step: tuple[float, ...] = (0.24, 0.03, 0.023, 0.18, 0.9)
    # worst-case finger-tip distance from each axis, mm: a2 + a3 = 454 mm
    # (Table 4.1) plus an assumed 100 mm hand for B and S; a3 + hand for E;
    # the hand for P; an assumed 25 mm finger offset for R.
    lever_mm: tuple[float, ...] = (554.0, 554.0, 304.0, 100.0, 25.0)
    tip_speed_mm_s: float = 460.0
    gripper_top_rate: float = 200.0   # steps/s, the gripper does not move the tip

    def top_rate(self, motor: int) -> float:
        if motor == 5:
            return self.gripper_top_rate
        omega = self.tip_speed_mm_s / self.lever_mm[motor]            # rad/s
        return math.degrees(omega) / self.deg_per_step[motor]

    def rates(self, delta: Sequence[int], levels: Sequence[int]) -> tuple[float, ...]:
        """Steps/s of each motor for this move, after the tip-speed scaling."""
        raw = [self.top_rate(i) * (levels[i] + 1) / 8 for i in range(6)]
        tip = sum(raw[i] * math.radians(self.deg_per_step[i]) * self.lever_mm[i]
                  for i in range(5) if delta[i])
        scale = min(1.0, self.tip_speed_mm_s / tip) if tip > 0 else 1.0
        return tuple(r * scale for r in raw)

    def duration(self, delta: Sequence[int], levels: Sequence[int]) -> float:
        rates = self.rates(delta, levels)
        return max((abs(d) / r for d, r in zip(delta, rates) if d), default=0.0)


DEFAULT_MOTION = MotionModel()
