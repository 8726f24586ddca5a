"""Astek FS6-120A force/torque sensor protocol: pure encode / parse, no I/O.

This docstring is the one place where the byte formats are written down; the
driver (runtime.devices.astek) and the emulator (runtime.emulators.
astek_emulator) both use the functions below.

Sensor (thesis §3.2.3): forces up to 200 N at 0.1 N, moments up to 4 N·m at
0.002 N·m; 1.8..240 Hz data rate. We read it through its ASCII serial output
(EO 1 1). The thesis read forces through the analog output and an A/D board
(EO 3 y, Appendix F force()): at its 1200 baud one ASCII record takes 375 ms.

Host -> sensor (Appendix B): two letters, arguments separated by spaces, CR
(the host sends CR LF like the thesis's cari_ret; LF is ignored). An empty
line (a bare CR) asks for the banner; the thesis's open_com_link() sends CR LF
and waits for "1", "2", "0", "A" in turn.
    EO x y   enable output (we serve x = 1, ASCII: y = 1 resolved forces and
             moments, 2 LPF - BIAS, 3 LPF, 4 BIAS; packed, analog and
             12-byte output make no sense over this line and answer ERR)
    IO       inhibit output (Appendix F inhibit_output())
    RB       reset bias: the present load reads as zero
    CF x y   change frame: move the moment reference point along axis x
             (1..3 = X, Y, Z) to y mm (0..500)
    DF RF    display / reset frame
    CL x y   change limit x (1..6 = Fx..Mz) to y (N or N·m, decimals allowed)
    DL RL IL display / reset (power-on: the sensor's range) / inhibit limits
             (to full scale, so no reading can exceed them)
    CP x     passband 1..5 = 240, 120, 60, 30, 15 Hz; DP displays it
    CT x     excess-rate threshold 0..4095; DT RT IT display/reset/inhibit
    CR x     line speed 1..8 = 38400 .. 300 baud; the sensor answers '?' at
             the old speed, then switches. DR displays it.

Sensor -> host. Every reply ends with the prompt '?' (Appendix F waits for it
after IO, RB and EO); a body, when there is one, is CR LF terminated lines
before it. Our choices, where the thesis gives no format:
    * banner: "ASTEK FS6-120A-100" CR LF '?'
    * a command the sensor rejects: "ERR" CR LF '?'
    * every number is right-justified in 7 columns, so bodies have fixed
      widths: DF "   x   y   z" (three 7-column mm fields), DL six limits
      (%7.1f forces, %7.3f moments), DP code and Hz, DT the threshold, DR
      code and baud.
    * a force record (while output is enabled, one per sample, as fast as
      the line allows and at most 240 Hz): a flag byte (' ', or '*' when a
      component is beyond its limit), Fx Fy Fz as %7.1f N, Mx My Mz as %7.3f
      N·m, CR LF. 45 bytes: "   -1.2    0.0   12.3  0.010 -0.004  0.000\r\n"
      with a leading ' '. Values are whole counts of 0.1 N / 0.002 N·m,
      saturating at +-2047 counts (a 12-bit converter: 204.7 N, 4.094 N·m).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable, NamedTuple, Sequence

from .errors import ProtocolError

FORCE_RANGE_N = 200.0
MOMENT_RANGE_NM = 4.0
FORCE_LSB_N = 0.1
MOMENT_LSB_NM = 0.002
FULL_SCALE_COUNTS = 2047
LSB = (FORCE_LSB_N,) * 3 + (MOMENT_LSB_NM,) * 3
FULL_SCALE = tuple(FULL_SCALE_COUNTS * q for q in LSB)
DEFAULT_LIMITS = (FORCE_RANGE_N,) * 3 + (MOMENT_RANGE_NM,) * 3
INHIBITED_LIMITS = FULL_SCALE

PASSBAND_HZ = {1: 240, 2: 120, 3: 60, 4: 30, 5: 15}
RATE_BAUD = {1: 38400, 2: 19200, 3: 9600, 4: 4800, 5: 2400, 6: 1200, 7: 600, 8: 300}
BAUD_RATE_CODE = {b: c for c, b in RATE_BAUD.items()}
MAX_DATA_RATE_HZ = 240.0
THRESHOLD_MAX = 4095
DEFAULT_THRESHOLD = 2048     # power-on excess-rate threshold (our choice)
DEFAULT_PASSBAND = 1
FRAME_MAX_MM = 500

BANNER = b"ASTEK FS6-120A-100"
BANNER_KEY = b"120A"         # what open_com_link() waits for
PROMPT = b"?"
EOL = b"\r\n"
ERROR_BODY = b"ERR"
WIDTH = 7
RECORD_LENGTH = 1 + 6 * WIDTH + 2
FLAG_OK, FLAG_LIMIT = b" ", b"*"

# argument count per command; "BANNER" is the empty line, "DATA" the records
ARGC = {"EO": 2, "IO": 0, "RB": 0, "CF": 2, "DF": 0, "RF": 0, "CL": 2, "DL": 0,
        "RL": 0, "IL": 0, "CP": 1, "DP": 0, "CT": 1, "DT": 0, "RT": 0, "IT": 0,
        "CR": 1, "DR": 0}
COMMAND_KEYS = ("BANNER", "DATA") + tuple(ARGC)


class Wrench(NamedTuple):
    """Forces in N, moments in N·m, in the sensor's (possibly shifted) frame."""

    fx: float
    fy: float
    fz: float
    mx: float
    my: float
    mz: float


# ------------------------------------------------------------------ physics


def quantize(w: Sequence[float]) -> tuple[int, ...]:
    """Wrench -> whole counts, saturating at full scale."""
    return tuple(max(-FULL_SCALE_COUNTS, min(FULL_SCALE_COUNTS, round(v / q))) for v, q in zip(w, LSB))


def from_counts(counts: Sequence[int]) -> Wrench:
    return Wrench(*(round(c * q, 3) for c, q in zip(counts, LSB)))


def shift_wrench(w: Sequence[float], offset_mm: Sequence[float]) -> tuple[float, ...]:
    """The same load with moments taken about the point `offset_mm` (sensor
    axes) instead of the sensor origin: M_p = M_o - p x F.

    Differs from the thesis: the §5.3.1 matrix has the My row as
    My + Z Fx + X Fz, which is not a cross product (the other two rows are
    M + r x F with r = -p); we use the rigid-body rule for all three rows.
    """
    fx, fy, fz, mx, my, mz = w
    x, y, z = (v / 1000.0 for v in offset_mm)
    return (fx, fy, fz,
            mx - (y * fz - z * fy),
            my - (z * fx - x * fz),
            mz - (x * fy - y * fx))


def over_limits(counts: Sequence[int], limits: Sequence[float]) -> bool:
    return any(abs(c * q) > lim + 1e-9 for c, q, lim in zip(counts, LSB, limits))


# ---------------------------------------------------------------- host side


def encode_command(key: str, *args) -> bytes:
    if key == "BANNER":
        return EOL
    if key not in ARGC or len(args) != ARGC[key]:
        raise ValueError(f"sensor command {key} takes {ARGC.get(key, '?')} arguments: {args!r}")
    return " ".join([key, *(_arg(a) for a in args)]).encode("ascii") + EOL


def _arg(a) -> str:
    if isinstance(a, bool):
        raise ValueError(f"bad argument {a!r}")
    if isinstance(a, int):
        return str(a)
    text = f"{float(a):.3f}".rstrip("0").rstrip(".")
    return text or "0"


def split_reply(reply: bytes) -> list[bytes]:
    """A reply (ending with '?') -> its body lines. ERR -> ProtocolError."""
    if not reply.endswith(PROMPT):
        raise ProtocolError(f"reply does not end with the prompt: {reply!r}", reply=reply)
    body = reply[:-1]
    if not body:
        return []
    if not body.endswith(EOL):
        raise ProtocolError(f"reply body not CR LF terminated: {reply!r}", reply=reply)
    lines = body[:-2].split(EOL)
    if lines == [ERROR_BODY]:
        raise ProtocolError("sensor rejected the command (ERR)", reply=reply)
    return lines


def expect_ack(reply: bytes) -> None:
    if split_reply(reply):
        raise ProtocolError(f"expected a bare prompt, got {reply!r}", reply=reply)


def _columns(line: bytes, n: int, pattern: bytes, reply: bytes) -> list[bytes]:
    if len(line) != WIDTH * n:
        raise ProtocolError(f"display line of {len(line)} bytes, expected {WIDTH * n}", reply=reply)
    cols = [line[i * WIDTH:(i + 1) * WIDTH] for i in range(n)]
    for c in cols:
        if not re.fullmatch(rb" *" + pattern, c):
            raise ProtocolError(f"garbled field {c!r}", reply=reply)
    return cols


_INT = rb"-?[0-9]+"
_FORCE = rb"-?[0-9]{1,3}\.[0-9]"
_MOMENT = rb"-?[0-9]\.[0-9]{3}"


def _one_line(reply: bytes) -> bytes:
    lines = split_reply(reply)
    if len(lines) != 1:
        raise ProtocolError(f"expected one display line, got {len(lines)}", reply=reply)
    return lines[0]


def parse_ints(reply: bytes, n: int) -> tuple[int, ...]:
    return tuple(int(c) for c in _columns(_one_line(reply), n, _INT, reply))


def parse_frame(reply: bytes) -> tuple[int, int, int]:
    return parse_ints(reply, 3)  # type: ignore[return-value]


def parse_limits(reply: bytes) -> Wrench:
    return _parse_six(_one_line(reply), reply)


def parse_passband(reply: bytes) -> tuple[int, int]:
    code, hz = parse_ints(reply, 2)
    if PASSBAND_HZ.get(code) != hz:
        raise ProtocolError(f"passband {code} {hz} Hz is not in the table", reply=reply)
    return code, hz


def parse_threshold(reply: bytes) -> int:
    (value,) = parse_ints(reply, 1)
    if not 0 <= value <= THRESHOLD_MAX:
        raise ProtocolError(f"threshold {value} out of 0..{THRESHOLD_MAX}", reply=reply)
    return value


def parse_rate(reply: bytes) -> tuple[int, int]:
    code, baud = parse_ints(reply, 2)
    if RATE_BAUD.get(code) != baud:
        raise ProtocolError(f"rate {code} {baud} baud is not in the table", reply=reply)
    return code, baud


def parse_banner(reply: bytes) -> str:
    lines = split_reply(reply)
    if len(lines) != 1 or BANNER_KEY not in lines[0]:
        raise ProtocolError(f"no FS6-120A banner in {reply!r}", reply=reply)
    try:
        return lines[0].decode("ascii")
    except UnicodeDecodeError:
        raise ProtocolError("garbled banner", reply=reply) from None


@dataclass(frozen=True)
class Reading:
    wrench: Wrench
    over_limit: bool
    raw: bytes           # the record's bytes, for bit-identical (frozen) detection


def _parse_six(line: bytes, reply: bytes) -> Wrench:
    cols = _columns(line[:3 * WIDTH], 3, _FORCE, reply) + _columns(line[3 * WIDTH:], 3, _MOMENT, reply)
    return Wrench(*(float(c) for c in cols))


def parse_record(line: bytes) -> Reading:
    """One force record without its CR LF."""
    if len(line) != RECORD_LENGTH - 2:
        raise ProtocolError(f"record of {len(line)} bytes, expected {RECORD_LENGTH - 2}", reply=line)
    flag = line[:1]
    if flag not in (FLAG_OK, FLAG_LIMIT):
        raise ProtocolError(f"bad record flag {flag!r}", reply=line)
    return Reading(_parse_six(line[1:], line), flag == FLAG_LIMIT, line)


# -------------------------------------------------------------- sensor side


@dataclass(frozen=True)
class Command:
    key: str
    args: tuple = ()


def _num(text: str, integer: bool):
    if integer:
        if not re.fullmatch(r"-?[0-9]+", text):
            raise ValueError(text)
        return int(text)
    if not re.fullmatch(r"-?[0-9]+(\.[0-9]*)?", text):
        raise ValueError(text)
    return float(text)


def _check(key: str, args: tuple) -> None:
    checks: dict[str, Callable[..., bool]] = {
        "EO": lambda x, y: x in (1, 2, 3, 4),
        "CF": lambda x, y: x in (1, 2, 3) and 0 <= y <= FRAME_MAX_MM,
        "CL": lambda x, y: 1 <= x <= 6 and 0 < y <= FULL_SCALE[x - 1] + 1e-9,
        "CP": lambda x: x in PASSBAND_HZ,
        "CT": lambda x: 0 <= x <= THRESHOLD_MAX,
        "CR": lambda x: x in RATE_BAUD,
    }
    ok = checks.get(key)
    if ok is not None and not ok(*args):
        raise ValueError(args)


def parse_command(line: bytes) -> Command:
    """One host command (without its CR; LFs already removed)."""
    try:
        text = line.decode("ascii").strip()
    except UnicodeDecodeError:
        raise ProtocolError("non-ASCII command", reply=line) from None
    if not text:
        return Command("BANNER")
    words = text.split()
    key, rest = words[0], words[1:]
    if key not in ARGC or len(rest) != ARGC[key]:
        raise ProtocolError(f"unknown command or wrong arguments: {text!r}", reply=line)
    try:
        args = tuple(_num(w, not (key == "CL" and i == 1)) for i, w in enumerate(rest))
        _check(key, args)
    except ValueError:
        raise ProtocolError(f"bad argument in {text!r}", reply=line) from None
    return Command(key, args)


def encode_reply(*lines: bytes) -> bytes:
    return b"".join(line + EOL for line in lines) + PROMPT


def encode_error() -> bytes:
    return encode_reply(ERROR_BODY)


def encode_ints(*values: int) -> bytes:
    return b"".join(b"%7d" % v for v in values)


def encode_six(values: Sequence[float]) -> bytes:
    f = b"".join(b"%7.1f" % v for v in values[:3])
    m = b"".join(b"%7.3f" % v for v in values[3:])
    return f + m


def encode_record(counts: Sequence[int], over_limit: bool) -> bytes:
    flag = FLAG_LIMIT if over_limit else FLAG_OK
    return flag + encode_six(from_counts(counts)) + EOL
