"""The robot-level plan: primitives as frozen dataclasses, with a text and a JSON form.

A plan is what the planner makes of a TAL program (thesis Fig 2.4: fetch,
grasp, orient and position, mate, release, retract) and what the executor
runs on a cell — the MuJoCo simulation or the serial SIR-1 + FS6-120A.

Conventions
  * Lengths mm, angles degrees, forces N, torques N·m, speeds mm/s, times s.
  * A pose is (x, y, z, roll, pitch, yaw): the flange frame {W} in the base
    frame {B} (§4.2), position mm and the full orientation R = Rz(yaw)·Ry(pitch)·
    Rx(roll), as the cell model's frames. It is a task-space pose: the executor
    asks the cell's robot for joints (format 2; format 1 carried the SIR-1's
    5-DOF hand (x, y, z, roll, pitch), eq. 4.30–4.32).
  * Moves to a presented part are planned on its nominal pose; `grant` names
    the part whose GNT(POSOBJ) (§6) corrects them at run time.
  * Directions are unit vectors in {B}. Mating primitives work in the frame of
    the assembly side {H} (z out of the hole or face).
  * Every primitive carries `line`, the source line of its instruction.
  * Floats are kept to 3 decimals (1 µm, 0.001°, 1 mN), so the text form
    round-trips exactly.

Text form, one primitive a line:
    L2 INSERT obj=PEG3 peg_side=PEG3_SIDE1 hole_side=BLOCKS_SIDE4 depth_mm=20.000 ...
"""
from __future__ import annotations

import dataclasses
import functools
import json
import re
from dataclasses import dataclass, fields
from typing import Any, ClassVar, cast

import numpy as np

from runtime.robots.pose import pose_from_rpy, rpy_from_matrix

PLAN_FORMAT = 2

Pose = tuple[float, float, float, float, float, float]


def pose_matrix(pose: Pose) -> np.ndarray:
    """The 4×4 transform of a plan pose (x, y, z, roll, pitch, yaw)."""
    return pose_from_rpy(pose[:3], pose[3:])


def pose_of(t: np.ndarray) -> Pose:
    """The plan pose of a 4×4 transform."""
    roll, pitch, yaw = rpy_from_matrix(t[:3, :3])
    return (float(t[0, 3]), float(t[1, 3]), float(t[2, 3]), roll, pitch, yaw)


def format_pose(t: np.ndarray) -> str:
    """A 4×4 pose for people: position mm, then roll, pitch, yaw in degrees."""
    x, y, z, roll, pitch, yaw = pose_of(np.asarray(t, dtype=float))
    return f"({x:.1f}, {y:.1f}, {z:.1f}) mm, rpy ({roll:.1f}, {pitch:.1f}, {yaw:.1f})°"


@dataclass(frozen=True, kw_only=True)
class Primitive:
    KIND: ClassVar[str] = ""
    line: int

    def __post_init__(self) -> None:
        d = self.__dict__   # frozen: write through the instance dict, once, at creation
        scalars, vectors = _float_fields(type(self))  # type: ignore[arg-type]  # a class is hashable (as in _text_tail)
        for name in scalars:
            d[name] = round(d[name], 3) + 0.0          # + 0.0: ints become floats, -0.0 becomes 0.0
        for name in vectors:
            d[name] = tuple([round(x, 3) + 0.0 for x in d[name]])


@functools.lru_cache(maxsize=None)
def _float_fields(cls: type) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Names of a primitive's float fields and float-tuple fields (rounded to 3 decimals)."""
    scalars = tuple(f.name for f in fields(cls) if f.type == "float")
    vectors = tuple(f.name for f in fields(cls) if str(f.type).startswith("tuple[float"))
    return scalars, vectors


@dataclass(frozen=True, kw_only=True)
class Request(Primitive):
    """REQ(OBJNAME) to the object presentation system; waits for GNT(POSOBJ) (§6)."""
    KIND: ClassVar[str] = "REQUEST"
    obj: str


@dataclass(frozen=True, kw_only=True)
class MoveFree(Primitive):
    """Point-to-point motion of the flange to a task-space pose, no contact expected."""
    KIND: ClassVar[str] = "MOVE_FREE"
    pose: tuple[float, float, float, float, float, float]
    speed_mm_s: float
    grant: str = ""          # a presented part whose granted pose corrects this target
    why: str = ""            # approach | grasp | lift | transfer | position | retract | away


@dataclass(frozen=True, kw_only=True)
class MoveGuarded(Primitive):
    """Straight motion along `direction` until a contact force or the distance (guarded move)."""
    KIND: ClassVar[str] = "MOVE_GUARDED"
    direction: tuple[float, float, float]
    distance_mm: float
    speed_mm_s: float
    stop_force_n: float
    contact: bool = True     # True: contact is expected before the distance ends
    why: str = ""


@dataclass(frozen=True, kw_only=True)
class Grasp(Primitive):
    KIND: ClassVar[str] = "GRASP"
    obj: str
    width_mm: float


@dataclass(frozen=True, kw_only=True)
class Release(Primitive):
    KIND: ClassVar[str] = "RELEASE"
    obj: str
    width_mm: float


@dataclass(frozen=True, kw_only=True)
class Insert(Primitive):
    """Force-controlled peg-in-hole mating (§5.3.3), thresholds from Whitney (eq. 3.3–3.4)."""
    KIND: ClassVar[str] = "INSERT"
    obj: str
    peg_side: str
    hole_side: str
    depth_mm: float
    speed_mm_s: float
    fz_th1_n: float          # jamming / build-up threshold on Fz
    fz_th2_n: float          # Fz below which the descent resumes
    fx_th_n: float
    fy_th_n: float
    mx_th_nm: float
    my_th_nm: float
    max_rep: int
    timeout_s: float         # TOUT (§6): MATFAIL when exceeded
    force_limit_n: float     # stop at once beyond this |F| (instruction bound or sensor range)
    torque_limit_nm: float
    strategy: str = "auto"
    pins: int = 1            # MULT_PEG_IN_HOLE: pins entering together
    peg_d_mm: float = 0.0    # the parts' geometry, for strategies that scale with it (0: unknown)
    hole_d_mm: float = 0.0
    chamfer_mm: float = 0.0
    # TORQTHR: stop (MATFAIL) when the moment at the sensor exceeds this (0: only torque_limit_nm stops it).
    # Not a correction trigger like mx_th_nm/my_th_nm: a stop above the moments a normal insertion meets.
    moment_stop_nm: float = 0.0


@dataclass(frozen=True, kw_only=True)
class Twist(Primitive):
    """Rotate the held part about the approach axis while pushing (bayonet, PUSH_TWIST)."""
    KIND: ClassVar[str] = "TWIST"
    obj: str
    angle_deg: float
    push_force_n: float
    torque_limit_nm: float
    timeout_s: float


@dataclass(frozen=True, kw_only=True)
class Screw(Primitive):
    """Drive a thread: roll turns with axial feed = pitch per turn, until the torque (SCREW).

    One wrist-roll stroke of `turns` (the planner splits the run-down into strokes within the
    roll's range: turn, release, turn back, regrasp); the torque must be reached at `depth_mm`
    (the head seated), in the last stroke at the latest."""
    KIND: ClassVar[str] = "SCREW"
    obj: str
    hole_side: str
    turns: float
    pitch_mm: float
    torque_nm: float
    push_force_n: float
    timeout_s: float
    depth_mm: float = 0.0    # the advance at which the torque is expected (0: turns × pitch)
    stroke: int = 1
    strokes: int = 1


@dataclass(frozen=True, kw_only=True)
class Press(Primitive):
    """Push along `direction` until `force_n` or `distance_mm` (press fit, crimp, hold in place)."""
    KIND: ClassVar[str] = "PRESS"
    direction: tuple[float, float, float]
    distance_mm: float
    force_n: float
    speed_mm_s: float
    timeout_s: float
    why: str = ""


@dataclass(frozen=True, kw_only=True)
class Pull(Primitive):
    """Extract the held part along `direction`, never pulling harder than `force_limit_n`."""
    KIND: ClassVar[str] = "PULL"
    obj: str
    direction: tuple[float, float, float]
    distance_mm: float
    force_limit_n: float
    speed_mm_s: float
    timeout_s: float


@dataclass(frozen=True, kw_only=True)
class Flip(Primitive):
    """Turn the held part over (regrasp at the flip station of the cell)."""
    KIND: ClassVar[str] = "FLIP"
    obj: str


@dataclass(frozen=True, kw_only=True)
class Dwell(Primitive):
    """Hold still, e.g. while a weld or solder joint is made, or a crimp sets."""
    KIND: ClassVar[str] = "DWELL"
    seconds: float
    action: str = "hold"     # hold | weld | crimp


@dataclass(frozen=True, kw_only=True)
class Mated(Primitive):
    """Bookkeeping: the task's relation now holds (the part joins or leaves the assembly)."""
    KIND: ClassVar[str] = "MATED"
    obj: str
    side: str
    relation: str
    asm_side: str
    removed: bool = False    # True: the relation was undone (RMV_LOC_PIN, RMV_TEMP_SUP)


PRIMITIVES: dict[str, type[Primitive]] = {c.KIND: c for c in (
    Request, MoveFree, MoveGuarded, Grasp, Release, Insert, Twist, Screw, Press, Pull, Flip, Dwell, Mated)}


@dataclass(frozen=True)
class Step:
    """An instruction of the program and the primitives it expands to.

    For the task scheduler (runtime/scheduler): `max_tries`, the instruction's MAXTRY (0: the
    cell's default), and `depends_on`, the earlier lines whose parts or freed sides this task
    mates onto (a task is skipped when one of them has failed)."""
    line: int
    source: str
    primitives: tuple[Primitive, ...]
    max_tries: int = 0
    depends_on: tuple[int, ...] = ()


@dataclass(frozen=True)
class Plan:
    cell: str                       # the cell model's name
    cell_path: str                  # as given to the compiler
    steps: tuple[Step, ...] = ()

    @property
    def primitives(self) -> list[Primitive]:
        return [p for s in self.steps for p in s.primitives]


# ---------------------------------------------------------------- text form

_WORD = re.compile(r"[A-Za-z0-9_.:+-]+")


def _fmt(v: Any) -> str:
    t = type(v)
    if t is float:
        return f"{v:.3f}"
    if t is tuple:
        return "[" + ",".join(f"{x:.3f}" if type(x) is float else _fmt(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, tuple):
        return "[" + ",".join(_fmt(x) for x in v) + "]"
    return _fmt_str(str(v))


@functools.lru_cache(maxsize=4096)
def _fmt_str(s: str) -> str:
    return s if s and _WORD.fullmatch(s) else json.dumps(s)


@functools.lru_cache(maxsize=None)
def _text_fields(cls: type) -> tuple[tuple[str, object], ...]:
    return tuple((f.name, f.default) for f in fields(cls) if f.name != "line")


def primitive_text(p: Primitive) -> str:
    return f"L{p.line} {_text_tail(p)}"


def text_less_line(p: Primitive) -> str:
    """The primitive's text without its line: equal for its copies on other lines (kept with it)."""
    return _text_tail(p)


def _text_tail(p: Primitive) -> str:
    d = p.__dict__
    tail = d.get("_text")
    if tail is None and "_same_as" in d:      # a copy on another line (the planner's memo)
        tail = d["_text"] = _text_tail(d["_same_as"])
    if tail is None:
        parts = [p.KIND]
        # a class is hashable: mypy checks the frozen dataclass's instance __hash__ against Hashable
        for name, default in _text_fields(type(p)):  # type: ignore[arg-type]
            v = d[name]
            if default is not dataclasses.MISSING and v == default:
                continue   # fields at their default are left out: shorter lines, same plan
            parts.append(f"{name}={_fmt(v)}")
        # a primitive never changes: its text (less the line) is kept with it, and copies
        # on other lines (the planner's memo) share it
        tail = d["_text"] = " ".join(parts)
    return tail


def same_on_line(p: Primitive, line: int) -> Primitive:
    """The same primitive on another line (its values are already rounded: no __post_init__ again).

    The copy remembers its original, so their text is made once."""
    q = object.__new__(type(p))
    q.__dict__.update(p.__dict__)
    q.__dict__["line"] = line
    q.__dict__.setdefault("_same_as", p)
    return q


def to_text(plan: Plan) -> str:
    out = [f"# TAL plan, format {PLAN_FORMAT}", f"# cell: {plan.cell} ({plan.cell_path})"]
    for s in plan.steps:
        out.append("")
        out.append(f"# line {s.line}: {s.source}")
        out.extend(_schedule_text(s))
        out.extend(primitive_text(p) for p in s.primitives)
    return "\n".join(out) + "\n"


def _schedule_text(s: Step) -> list[str]:
    """The scheduler's lines of a step, only where they say something (older plans stay as they were)."""
    out = []
    if s.depends_on:
        out.append("# depends on: " + " ".join(f"L{n}" for n in s.depends_on))
    if s.max_tries:
        out.append(f"# max tries: {s.max_tries}")
    return out


class PlanFormatError(ValueError):
    pass


def _schedule_line(s: str) -> dict:
    key, _, value = s[2:].partition(":")
    if key == "depends on" and re.fullmatch(r"(\s+L\d+)+", value):
        return {"depends_on": tuple(int(w[1:]) for w in value.split())}
    if key == "max tries" and re.fullmatch(r"\s*\d+", value):
        return {"max_tries": int(value)}
    raise PlanFormatError(f"not a plan line: {s!r}")


_TOKEN = re.compile(r'(\w+)=("(?:[^"\\]|\\.)*"|\[[^\]]*\]|\S+)')


def _parse_value(raw: str, typ: object) -> object:
    t = str(typ)
    if raw.startswith('"'):
        return json.loads(raw)
    if raw.startswith("["):
        inner = raw[1:-1].strip()
        return tuple(float(x) for x in inner.split(",")) if inner else ()
    if "bool" in t:
        return raw == "true"
    if t in ("int", "<class 'int'>"):
        return int(raw)
    if t in ("float", "<class 'float'>"):
        return float(raw)
    return raw


def parse_primitive(line: str) -> Primitive:
    m = re.match(r"L(\d+)\s+(\w+)\s*(.*)$", line.strip())
    if not m:
        raise PlanFormatError(f"not a plan line: {line!r}")
    kind = m.group(2)
    cls = PRIMITIVES.get(kind)
    if cls is None:
        raise PlanFormatError(f"unknown primitive {kind}")
    hints = {f.name: f.type for f in fields(cls)}
    kw: dict[str, Any] = {"line": int(m.group(1))}
    for key, raw in _TOKEN.findall(m.group(3)):
        if key not in hints:
            raise PlanFormatError(f"{kind} has no field {key}")
        kw[key] = _parse_value(raw, hints[key])
    try:
        return cls(**kw)
    except TypeError as exc:
        raise PlanFormatError(f"{kind}: {exc}") from None


def _check_format(found: object) -> None:
    if found != PLAN_FORMAT:
        raise PlanFormatError(f"plan format {found}; this TAL reads format {PLAN_FORMAT}: compile the program again")


def from_text(text: str) -> Plan:
    cell, cell_path, steps = "", "", []
    cur_line: int | None = None
    cur_src, prims = "", cast("list[Primitive]", [])
    sched: dict = {}
    for raw in text.splitlines():
        s = raw.strip()
        if not s:
            continue
        if m := re.fullmatch(r"# TAL plan, format (\d+)", s):
            _check_format(int(m.group(1)))
        elif s.startswith("# cell:"):
            m = re.match(r"# cell: (.*) \((.*)\)$", s)
            cell, cell_path = (m.group(1), m.group(2)) if m else (s[7:].strip(), "")
        elif s.startswith("# line "):
            if cur_line is not None:
                steps.append(Step(cur_line, cur_src, tuple(prims), **sched))
            m = re.match(r"# line (\d+): (.*)$", s)
            if not m:
                raise PlanFormatError(f"not a step header ('# line N: SOURCE'): {s!r}")
            cur_line, cur_src, prims, sched = int(m.group(1)), m.group(2), [], {}
        elif s.startswith(("# depends on:", "# max tries:")):
            sched.update(_schedule_line(s))
        elif s.startswith("#"):
            continue
        else:
            prims.append(parse_primitive(s))
    if cur_line is not None:
        steps.append(Step(cur_line, cur_src, tuple(prims), **sched))
    return Plan(cell, cell_path, tuple(steps))


# ---------------------------------------------------------------- JSON form

def to_json(plan: Plan) -> dict:
    return {
        "format": PLAN_FORMAT, "cell": plan.cell, "cell_path": plan.cell_path,
        "steps": [{"line": s.line, "source": s.source, "max_tries": s.max_tries, "depends_on": list(s.depends_on),
                   "primitives": [{"kind": p.KIND, **{f.name: (list(v) if isinstance(v := getattr(p, f.name), tuple) else v)
                                                      for f in fields(p)}} for p in s.primitives]}
                  for s in plan.steps],
    }


def from_json(data: dict) -> Plan:
    _check_format(data.get("format"))
    steps = []
    for s in data["steps"]:
        prims = []
        for d in s["primitives"]:
            d = dict(d)
            cls = PRIMITIVES[d.pop("kind")]
            kw: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
            prims.append(cls(**kw))
        steps.append(Step(s["line"], s["source"], tuple(prims), int(s.get("max_tries", 0)),
                          tuple(s.get("depends_on", ()))))
    return Plan(data["cell"], data["cell_path"], tuple(steps))
