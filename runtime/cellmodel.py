"""The cell model: the world of thesis §2.2 / §4.2, read from a TOML file.

A cell model names the robot, the force sensor, the frames T_S^B (sensor in
base) and T_C^B (conveyor in base), the gripper's tool frame, and every object
with its shape, mass, friction, location and named sides. T_H^S (a hole in the
sensor frame) and T_P^W (a peg end in the wrist frame) follow from the objects:
T_H^S = pose of the fixed object in {S} · pose of the side in the object, and
T_P^W = tool · grasp⁻¹ · pose of the side in the object.

Lengths are mm, angles degrees, masses kg, forces N, torques N·m, unless a
value is written as a string with a unit ("25.46 mm", "1 in", "0.5 rad").
The format is documented in the README ("Cell models"). Every error names the
file, the key path and, where it can be found, the line.
"""
from __future__ import annotations

import functools
import math
import re
import tomllib
from collections.abc import Callable, Iterable, Sequence
from typing import Any, NoReturn, TypeVar, cast
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from runtime import bounds, geometry
from runtime.geometry import Frame
from runtime.robots import registry
from runtime.robots.base import Robot, RobotDataError
from runtime.toml_lines import key_lines, line_of
from runtime.sourcefile import SourceFileError, read_source
from runtime.units import UnitError, to_internal


Vec3 = tuple[float, float, float]

class CellModelError(Exception):
    """Every problem of a cell model; the first one's path, key, message and line are kept as attributes.

    `file` says why the file itself could not be had: "missing" or "unreadable" ("" when it was
    read and its content is at fault), so that callers need not match the message."""

    def __init__(self, path: str, key: str, message: str, line: int | None = None,
                 problems: list["CellProblem"] | None = None, *, file: str = "", syntax: bool = False):
        self.path, self.key, self.message, self.line = path, key, message, line
        self.file = file
        self.syntax = syntax        # the text is not TOML (the reader's syntax or value error)
        self.problems = problems or [CellProblem(path, key, message, line)]
        shown = [p.render() for p in self.problems[:MAX_PROBLEMS]]
        if len(self.problems) > MAX_PROBLEMS:
            shown.append(f"{path}: ... and {len(self.problems) - MAX_PROBLEMS} more problems in the cell model")
        super().__init__("\n".join(shown))

    @classmethod
    def of(cls, problems: list["CellProblem"]) -> "CellModelError":
        problems = sorted(problems, key=lambda p: p.line or 1 << 30)     # in the order of the file
        first = problems[0]
        return cls(first.path, first.key, first.message, first.line, problems)


@dataclass(frozen=True)
class CellProblem:
    path: str
    key: str
    message: str
    line: int | None = None

    def render(self) -> str:
        where = f"{self.path}:{self.line}" if self.line else self.path
        key_part = f" [{self.key}]" if self.key else ""
        return f"{where}: error: cell model{key_part}: {self.message}"


MAX_PROBLEMS = 50     # printed; the rest are counted


SIDE_KINDS = ("end", "hole", "face")

# Optional keys of a side that the contact models need (runtime/sim/contacts), by side kind: key -> quantity.
_MATERIAL = {"youngs_modulus": "pressure", "poisson": "count"}
CONTACT_KEYS: dict[str, dict[str, str]] = {
    "end": {"thread_length": "length", "head_diameter": "length", "tip_chamfer": "length",  # a bolt (SCREW)
            "shoulder": "length",                                         # a press-fitted pin (FORCE_FIT)
            "groove_from_end": "length", "groove_width": "length", "groove_depth": "length",  # a grooved peg end
            "lugs": "count", "lug_width": "length", "lug_height": "length", "lug_radial": "length",  # a bayonet spigot
            **_MATERIAL},
    "hole": {"joint_stiffness": "stiffness", "shear_strength": "pressure",  # a threaded hole (SCREW)
             "bush_diameter": "length",                                   # a press-fit bore (FORCE_FIT)
             "hooks": "count", "hook_length": "length", "hook_thickness": "length", "hook_width": "length",
             "lead_angle": "angle", "retention_angle": "angle",
             "permissible_strain": "count",                               # a snap clip's hooks (PEG_RETAIN)
             "slot_depth": "length", "detent": "length", "spring_start": "length", "spring_rate": "stiffness",
             "spring_preload": "force",                                   # a bayonet socket (PUSH_TWIST)
             **_MATERIAL},
    "face": {},
}
SHAPES = ("cylinder", "box")
STATIONS = ("", "flip")          # what a fixed object may be besides a part (runtime/flip.py)


@dataclass(frozen=True)
class Side:
    name: str
    obj: str
    kind: str                      # end | hole | face
    pose: Frame                    # in the object frame, z out of the material
    diameter_mm: float = 0.0       # end, hole
    depth_mm: float = 0.0          # hole: usable depth
    chamfer_mm: float = 0.0        # hole: 45° chamfer size
    thread_pitch_mm: float = 0.0   # threaded end or hole
    size_mm: tuple[float, float] = (0.0, 0.0)  # face
    pattern_mm: tuple[tuple[float, float], ...] = ()  # several pins/holes: offsets in the side frame
    twist_deg: float = 0.0         # bayonet: the twist that locks it
    contact: tuple[tuple[str, float], ...] = ()   # the contact model's geometry and materials (CONTACT_KEYS)

    @property
    def count(self) -> int:
        return max(1, len(self.pattern_mm))

    def param(self, key: str, default: float | None = None) -> float | None:
        """A contact-model value of this side (CONTACT_KEYS, internal units), or `default`."""
        return dict(self.contact).get(key, default)


@dataclass(frozen=True)
class Location:
    kind: str                      # fixed | presented | assembled
    frame: str = "B"               # fixed: "S" or "B"; presented: "C"
    pose: Frame = Frame()          # fixed/presented: pose of the object frame
    noise_mm: float = 0.0          # presented: lateral uncertainty of the vision system
    noise_deg: float = 0.0
    assembled_in: str = ""         # assembled: the side it starts in (e.g. a locating pin)
    depth_mm: float | None = None  # assembled: how deep it sits (None: on the hole's floor)


@dataclass(frozen=True)
class Obj:
    name: str
    shape: str
    diameter_mm: float
    length_mm: float
    size_mm: tuple[float, float, float]
    mass_kg: float
    friction: float
    location: Location
    grasp: Frame                   # gripper frame {G} in the object frame when held
    sides: dict[str, Side]
    interference_ok: bool = False  # press fits: the part is meant to be larger than its hole
    station: str = ""              # a fixed object that is a station of the cell: "flip" (FLIP_OVER)

    @property
    def height_mm(self) -> float:
        return self.length_mm if self.shape == "cylinder" else self.size_mm[2]


@dataclass(frozen=True)
class Sensor:
    kind: str                      # one of SENSOR_KINDS
    force_range_n: float
    torque_range_nm: float
    force_resolution_n: float      # the smallest force a threshold may be (ur5e-ft: its precision)
    torque_resolution_nm: float
    rate_hz: float
    mount: str = "fixture"         # "fixture": frame {S} is T_S_B, under the fixture; "flange": {S} is the flange
    force_precision_n: float | None = None    # 1σ noise of a reading (ur5e-ft; the FS6-120A's is its resolution)
    torque_precision_nm: float | None = None
    force_accuracy_n: float | None = None     # worst error of a reading against the true load
    torque_accuracy_nm: float | None = None
    noise_counts: float = 0.0      # gauge noise, σ in resolution counts, every channel (fs6-120a)
    drift_counts: float = 0.0      # bias drift after RB: up to ± this many counts per channel (fs6-120a)

    @property
    def on_flange(self) -> bool:
        return self.mount == "flange"


# What each sensor kind takes: its keys with their defaults (None: required),
# and where it may be mounted. The FS6-120A (thesis §3.2.3) stands under the
# fixture; the UR5e's built-in sensor is read at the flange, or (a cell's
# choice) the same figures for a sensor plate under the fixture.
SENSOR_KINDS: dict[str, dict] = {
    "fs6-120a": {"mounts": ("fixture",),
                 "keys": {"force_range": ("force", 200.0), "torque_range": ("torque", 4.0),
                          "force_resolution": ("force", 0.1), "torque_resolution": ("torque", 0.002),
                          "rate": ("frequency", 240.0), "noise_counts": ("count", 0.0),
                          "drift_counts": ("count", 0.0)}},
    "ur5e-ft": {"mounts": ("flange", "fixture"),
                "keys": {"force_range": ("force", 50.0), "torque_range": ("torque", 10.0),
                         "force_precision": ("force", 3.5), "torque_precision": ("torque", 0.2),
                         "force_accuracy": ("force", 4.0), "torque_accuracy": ("torque", 0.3),
                         "rate": ("frequency", 500.0)}},
}


ON_FAILURE = ("stop", "skip")     # after a task's last failed try: stop the run, or skip what depends on it
CONVEYOR_MODES = ("track", "stop_at_end")     # the arm tracks a moving part (§2.2), or the part waits at the end (§6)
ON_MISS = ("fall_off", "recirculate")         # a part nobody grasped at the end of the belt


@dataclass(frozen=True)
class Conveyor:
    """The object presentation system's belt (§2.2, §6; runtime/conveyor.py). `given` is False when
    the cell model has no [conveyor] table: parts are then presented at the end of the belt at once
    (no belt time), as before the belt was modelled."""
    given: bool = False
    mode: str = "stop_at_end"
    speed_mm_s: float = 50.0       # belt speed
    length_mm: float = 600.0       # from the feeder to the pick point
    run_out_mm: float = 60.0       # belt beyond the pick point: a part past it falls off the end
    capacity: int = 1              # parts on the belt at once (fed, riding, waiting at the end)
    feed_interval_s: float = 2.0   # mean time from REQ until the part is on the belt (exponential, seeded)
    sense_at_mm: float = 200.0     # the presence sensor, this far before the pick point (track)
    locate_time_s: float = 0.5     # the vision system's latency: image to GNT
    scatter_mm: float = 10.0       # where across the belt a part arrives (uniform, ±)
    scatter_deg: float = 10.0      # and its turn about the belt's normal (uniform, ±)
    velocity_noise_mm_s: float = 1.0   # the vision's velocity error (a disc of this radius)
    time_noise_s: float = 0.005    # the timestamp's error (uniform, ±)
    on_miss: str = "fall_off"

    @property
    def moving(self) -> bool:
        return self.given and self.mode == "track"


@dataclass(frozen=True)
class Lines:
    """The serial lines of the arm and the sensor (baud): they bound the
    control loop's rate (runtime.control.loop_rate)."""
    arm_baud: float = 9600       # whole numbers (bounds.py); floats so a bad value stays NaN
    sensor_baud: float = 9600


@dataclass(frozen=True)
class Gripper:
    """How the fingers hold a part (runtime/sim/compliance.py models it): two flat
    pads pressed on it with `grip_force_n` along `pad_length_mm` of the part, with
    Coulomb friction `pad_friction` and an elastic tilt stiffness of the pads."""
    grip_force_n: float
    pad_length_mm: float
    pad_friction: float
    pad_stiffness_nm_deg: float


@dataclass(frozen=True)
class Rcc:
    """A remote-centre compliance device between the wrist and the gripper
    (Whitney and Nevins, Draper Lab): lateral and angular stiffness about a
    centre `centre_mm` beyond the gripper frame {G} along its approach, with
    its travel. `fitted` false: described, not mounted."""
    fitted: bool
    lateral_stiffness_n_mm: float
    angular_stiffness_nm_deg: float
    centre_mm: float
    lateral_travel_mm: float
    angular_travel_deg: float
    damping_ratio: float


@dataclass(frozen=True)
class Defaults:
    insertion_force_n: float       # Fz_th1 when FORCETHR is not given
    speed_mm_s: float              # free-motion speed
    guarded_speed_mm_s: float      # speed of guarded and mating motion
    timeout_s: float               # TOUT of §6 when TIMEOUT is not given
    max_rep: int                   # repetitions of the correction loop (Appendix G: 3)
    max_depth_mm: float            # insertion depth cap (§5.4.1: 20 mm)
    approach_mm: float             # least free-space clearance above a target before contact motion
    angular_error_deg: float       # expected tilt at the start of mating (§5.2), for Whitney's thresholds
    press_force_n: float           # FORCE_FIT / PEG_RETAIN / CRIP_SHT force without FORCETHR
    contact_force_n: float         # guarded placing: the contact force that ends the motion
    force_limit_n: float           # stop at once beyond this force (safety, any verb)
    torque_limit_nm: float         # stop at once beyond this torque
    screw_torque_nm: float         # SCREW tightening torque without TORQTHR
    weld_time_s: float             # WELD_SOLD hold time without DWELL
    crimp_time_s: float            # CRIP_SHT hold time without DWELL
    # a hold press (CRIP_SHT, WELD_SOLD) may drive this far past first contact to build its force
    # through the arm's servo compliance (a stiff press needs less; the planner adds the location noise)
    hold_travel_mm: float = 1.0
    # the task scheduler (§6, runtime/scheduler): tries of a task without MAXTRY, what follows its last
    # failed try (stop | skip), and the assumed duration of a changeover between products (--repeat)
    max_tries: int = 1
    on_failure: str = "stop"
    unload_time_s: float = 0.0
    setup_time_s: float = 0.0
    # what an insertion that names no STRATEGY runs here ("": runtime.control's DEFAULT_STRATEGY):
    # the strategy that fits the cell's arm and sensor (thesis_ur5e.toml says why its own)
    strategy: str = ""


@dataclass(frozen=True)
class CellModel:
    name: str
    path: str
    robot_kind: str
    tool: Frame                    # gripper frame {G} in the wrist frame {W}
    sensor: Sensor
    T_S_B: Frame
    T_C_B: Frame
    defaults: Defaults
    objects: dict[str, Obj]
    sides: dict[str, Side] = field(default_factory=dict)   # every side by name
    lines: Lines = Lines()
    conveyor: Conveyor = Conveyor()
    # [strategies.NAME]: a strategy's parameters in this cell (runtime.control.strategy_params; tal tune writes them)
    strategies: dict[str, dict[str, float]] = field(default_factory=dict)
    grip_force_n: float = 0.0      # the jaws' closing force: [gripper] grip_force (0: no gripper table)
    gripper: Gripper | None = None     # None: a rigid grasp (the part welded to the hand)
    rcc: Rcc | None = None             # None: no RCC described

    @functools.cached_property
    def robot(self) -> Robot:
        """The arm of `[robot] kind`, from the robots registry (asked once: it reads
        the installed entry points, milliseconds a call)."""
        return registry.robot_for(self.robot_kind)

    # ---- frames of §4.2 -------------------------------------------------
    def frame_matrix(self, name: str) -> np.ndarray:
        return {"B": np.eye(4), "S": self.T_S_B.matrix(), "C": self.T_C_B.matrix()}[name]

    def object_in_base(self, obj: str) -> np.ndarray:
        """Nominal pose of an object frame in {B} (a presented part: where it is presented)."""
        o = self.objects[obj]
        loc = o.location
        if loc.kind == "assembled":
            # seated `depth` below the entrance (default: pushed home to the hole's floor)
            host = self.sides[loc.assembled_in]
            seat = geometry.translate(0, 0, -(loc.depth_mm if loc.depth_mm is not None else host.depth_mm))
            return self.side_in_base(host.name) @ seat @ geometry.FLIP @ geometry.inverse(o.sides[_first_end(o)].pose.matrix())
        return self.frame_matrix(loc.frame) @ loc.pose.matrix()

    def on_sensor(self, obj: str) -> bool:
        """Whether the sensor under the fixture carries this object: fixed in {S} and standing on or above it (§3.2.2 ii).

        Only the load of such parts (and of what is assembled into them) is measured.
        """
        o = self.objects[obj]
        if self.sensor.on_flange or o.location.kind != "fixed" or o.location.frame != "S":
            return False
        t = o.location.pose.matrix()
        half = np.abs(t[:3, :3]) @ (np.array(o.size_mm) / 2.0)
        return float(t[2, 3] - half[2]) > -1e-6

    def side_in_base(self, side: str) -> np.ndarray:
        s = self.sides[side]
        return self.object_in_base(s.obj) @ s.pose.matrix()

    def T_P_W(self, side: str) -> np.ndarray:
        """The peg/tool frame {P} (an object's side) in the wrist frame, while held."""
        s = self.sides[side]
        o = self.objects[s.obj]
        return self.tool.matrix() @ geometry.inverse(o.grasp.matrix()) @ s.pose.matrix()

    def T_H_S(self, side: str) -> np.ndarray:
        return geometry.inverse(self.T_S_B.matrix()) @ self.side_in_base(side)


def _first_end(o: Obj) -> str:
    return next((n for n, s in o.sides.items() if s.kind == "end"), next(iter(o.sides)))


# ---------------------------------------------------------------------------
# reading and validation

_T = TypeVar("_T")


class _Bad(Exception):
    """A problem that makes the rest of its table meaningless (already recorded)."""


class _Reader:
    """Reads the TOML data, recording every problem (a bad value does not stop the rest).

    A bad number is recorded and read as NaN, so the checks that compare it
    with others are false and add nothing; a problem of structure (a missing
    table, an unknown kind) skips the rest of its table.
    """

    def __init__(self, path: str, text: str):
        self.path = path
        self.lines = key_lines(text)
        self.problems: list[CellProblem] = []
        self.env: dict[str, float] = {}     # values read so far, for bounds that depend on them
        self.variant: str | None = None     # the sensor kind whose own bounds apply while reading [sensor]

    def problem(self, key: str, message: str) -> None:
        self.problems.append(CellProblem(self.path, key, message, line_of(self.lines, key)))

    def fail(self, key: str, message: str) -> NoReturn:
        self.problem(key, message)
        raise _Bad(key)

    def guard(self, read: Callable[[], _T], fallback: _T) -> _T:
        """read(), or `fallback` when it meets a problem of structure."""
        try:
            return read()
        except _Bad:
            return fallback

    # typed getters ------------------------------------------------------
    def table(self, data: dict, key: str, path: str, required: bool = True) -> dict:
        if key not in data:
            if required:
                self.fail(_join(path, key), "missing table")
            return {}
        v = data[key]
        if not isinstance(v, dict):
            self.fail(_join(path, key), f"must be a table, not {_tname(v)}")
        return v

    def known(self, data: dict, path: str, allowed: set[str]) -> None:
        for k in data:
            if k not in allowed:
                hint = _nearest(k, allowed)
                self.problem(_join(path, k), "unknown key" + (f" (did you mean '{hint}'?)" if hint else f"; expected one of {', '.join(sorted(allowed))}"))

    def string(self, data: dict, key: str, path: str, default: str | None = None,
               choices: Sequence[str] | None = None) -> str:
        if key not in data:
            if default is None:
                self.fail(_join(path, key), "missing key")
            return default
        v = data[key]
        if not isinstance(v, str):
            self.fail(_join(path, key), f"must be a string, not {_tname(v)}")
        if choices and v not in choices:
            self.fail(_join(path, key), f"'{v}' is not one of {', '.join(choices)}")
        return v

    def number(self, data: dict, key: str, path: str, quantity: str, default: float | None = None,
               carried: bool = False) -> float:
        full = _join(path, key)
        if key not in data:
            if default is None:
                self.problem(full, "missing key")
                return math.nan
            self.env[full] = float(default)
            return float(default)
        v = self.quantity(data[key], full, quantity, carried)
        self.env[full] = v
        return v

    def quantity(self, v: object, key: str, quantity: str, carried: bool = False) -> float:
        """A value in TAL's unit for `quantity`, within its bound; NaN (recorded) when it is not."""
        x = self._value(v, key, quantity)
        if math.isnan(x) and not (isinstance(v, float) and math.isnan(v)):
            return x         # already recorded
        b = bounds.cell_bound(key, carried, self.variant)
        why = bounds.violation(b, x, self.env) if b else \
            (None if math.isfinite(x) else bounds.Violation("finite", "must be a finite number"))
        if why is not None:
            unit = f" {b.unit}" if b and b.unit else ""
            source = f" ({b.source})" if b and math.isfinite(x) else ""
            shown = _shown(v, x, unit)
            self.problem(key, f"{shown} {why.phrase}{source}" if why.names_limit else f"{why.phrase}, got {shown}{source}")
            return math.nan
        return x

    def _value(self, v: object, key: str, quantity: str) -> float:
        if isinstance(v, bool):
            self.problem(key, "must be a number, not a boolean")
            return math.nan
        if isinstance(v, (int, float)):
            try:
                return float(v)
            except OverflowError:           # a TOML integer too large for a float
                return math.inf
        if isinstance(v, str):
            m = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\s\d].*?)?\s*", v)
            if not m:
                self.problem(key, f"'{v}' is not a number with an optional unit")
                return math.nan
            try:
                return to_internal(float(m.group(1)), m.group(2), quantity)
            except UnitError as exc:
                self.problem(key, str(exc))
                return math.nan
        self.problem(key, f"must be a number, not {_tname(v)}")
        return math.nan

    def vector(self, data: dict, key: str, path: str, n: int, quantity: str,
               default: Iterable[float] | None = None) -> tuple[float, ...]:
        full = _join(path, key)
        if key not in data:
            if default is None:
                self.problem(full, "missing key")
                return (math.nan,) * n
            return tuple(float(x) for x in default)
        v = data[key]
        if not isinstance(v, list) or len(v) != n:
            self.problem(full, f"must be a list of {n} numbers")
            return (math.nan,) * n
        return tuple(self.quantity(x, f"{full}[{i}]", quantity) for i, x in enumerate(v))

    def frame(self, data: dict, key: str, path: str, required: bool = True) -> Frame:
        if key not in data and not required:
            return Frame()
        t = self.table(data, key, path)
        p = _join(path, key)
        self.known(t, p, {"xyz", "rpy"})
        return Frame(self.vector3(t, "xyz", p, "length", (0, 0, 0)), self.vector3(t, "rpy", p, "angle", (0, 0, 0)))

    def vector3(self, data: dict, key: str, path: str, quantity: str,
                default: Iterable[float] | None = None) -> Vec3:
        return cast(Vec3, self.vector(data, key, path, 3, quantity, default))


def _shown(raw: object, x: float, unit: str) -> str:
    """The value as the user wrote it (TOML's nan and inf, a string with its unit)."""
    if isinstance(raw, str):
        return f"'{raw}'" + (f" = {x:g}{unit}" if math.isfinite(x) else "")
    if isinstance(raw, float) and not math.isfinite(raw):
        return str(raw)
    if isinstance(raw, int) and abs(raw) > 10 ** 15:
        return f"an integer of {len(str(abs(raw)))} digits"
    return f"{x:g}{unit}"


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _tname(v: object) -> str:
    return {dict: "a table", list: "a list", str: "a string", bool: "a boolean", int: "a number", float: "a number"}.get(type(v), type(v).__name__)


def _nearest(word: str, choices: Iterable[str]) -> str | None:
    import difflib
    m = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return m[0] if m else None


def load_cell(path: str | Path) -> CellModel:
    p = Path(path)
    shown = str(path)
    try:
        text = read_source(p, "cell model")
    except FileNotFoundError:
        raise CellModelError(shown, "", "file not found", file="missing") from None
    except SourceFileError as exc:
        raise CellModelError(shown, "", f"cannot read the file: {exc.reason}", file="unreadable") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CellModelError(shown, "", f"cannot read the file ({exc.__class__.__name__}: {exc})",
                             file="unreadable") from None
    return loads_cell(text, shown)


def loads_cell(text: str, path: str) -> CellModel:
    """The CellModel of a cell model's TOML text (a file's, or an editor's unsaved buffer); CellModelError
    listing every problem found."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        # Python < 3.14 has no exc.lineno: the position is only in the message
        msg = str(exc)
        m = re.search(r"\s*\(at line (\d+), column (\d+)\)", msg)
        line = int(m.group(1)) if m else getattr(exc, "lineno", None)
        if m:
            msg = msg[: m.start()] + f" (column {m.group(2)})"
        raise CellModelError(path, "", f"TOML syntax error: {msg}", line, syntax=True) from None
    except ValueError as exc:
        # tomllib turns an integer of over 4300 digits into int() and lets its ValueError out
        raise CellModelError(path, "", f"TOML value error: {exc}".split("; use sys.")[0], syntax=True) from None
    return parse_cell(data, path, text)


def parse_cell(data: dict, path: str, text: str = "") -> CellModel:
    """The CellModel of TOML data, or a CellModelError listing every problem found."""
    r = _Reader(path, text)
    r.known(data, "", {"cell", "robot", "sensor", "frames", "defaults", "objects", "lines", "conveyor",
                       "strategies", "gripper", "rcc"})
    name = r.guard(lambda: _cell_name(r, data), "")
    robot_kind, tool = r.guard(lambda: _robot(r, data), ("sir1", Frame()))
    sensor = r.guard(lambda: _sensor(r, data), None)
    on_flange = sensor is not None and sensor.on_flange
    T_S_B, T_C_B = r.guard(lambda: _frames(r, data, on_flange), (Frame(), Frame()))
    defaults = r.guard(lambda: _defaults(r, data), None)
    robot_read = isinstance(data.get("robot"), dict) and data["robot"].get("kind") == robot_kind
    if defaults is not None and defaults.strategy and robot_read:
        r.guard(lambda: _strategy_fits(r, robot_kind, defaults.strategy), None)
    none: tuple[dict[str, Obj], dict[str, Side]] = ({}, {})
    objects, sides = r.guard(lambda: _objects(r, data), none)
    if on_flange:
        for oname, obj in objects.items():
            if obj.location.kind == "fixed" and obj.location.frame == "S":
                r.problem(f"objects.{oname}.location.fixed_in",
                          "the sensor is at the flange ([sensor] mount = \"flange\"): nothing is fixed in {S}")
    lines = r.guard(lambda: _lines(r, data), Lines())
    conveyor = r.guard(lambda: _conveyor(r, data), Conveyor())
    gripper = r.guard(lambda: _gripper(r, data), None)
    grip = gripper.grip_force_n if gripper is not None else 0.0   # one gripper, one force
    rcc = r.guard(lambda: _rcc(r, data), None)
    for oname, obj in objects.items():
        r.guard(lambda: _check_assembled(r, oname, obj, objects, sides), None)
        _check_contact_lengths(r, oname, obj)
    strategies: dict[str, dict[str, float]] = r.guard(lambda: _strategies(r, data), {})
    if r.problems:
        raise CellModelError.of(r.problems)
    # a guard's None fallback comes with a recorded problem, raised just above
    assert sensor is not None and defaults is not None
    return CellModel(name, path, robot_kind, tool, sensor, T_S_B, T_C_B, defaults, objects, sides, lines, conveyor,
                strategies, grip, gripper, rcc)


def _conveyor(r: _Reader, data: dict) -> Conveyor:
    if "conveyor" not in data:
        return Conveyor()
    ct = r.table(data, "conveyor", "")
    d = Conveyor()
    keys = {"mode": None, "on_miss": None, "speed": ("speed", d.speed_mm_s), "length": ("length", d.length_mm),
            "run_out": ("length", d.run_out_mm), "capacity": ("count", d.capacity),
            "feed_interval": ("time", d.feed_interval_s), "sense_at": ("length", d.sense_at_mm),
            "locate_time": ("time", d.locate_time_s), "scatter": ("length", d.scatter_mm),
            "scatter_angle": ("angle", d.scatter_deg), "velocity_noise": ("speed", d.velocity_noise_mm_s),
            "time_noise": ("time", d.time_noise_s)}
    r.known(ct, "conveyor", set(keys))
    v = {k: r.number(ct, k, "conveyor", q, default) for k, (q, default) in
         ((k, spec) for k, spec in keys.items() if spec is not None)}
    mode = r.guard(lambda: r.string(ct, "mode", "conveyor", d.mode, choices=CONVEYOR_MODES), d.mode)
    on_miss = r.guard(lambda: r.string(ct, "on_miss", "conveyor", d.on_miss, choices=ON_MISS), d.on_miss)
    if v["sense_at"] >= v["length"]:          # false when either is already reported (NaN)
        r.problem("conveyor.sense_at", f"{v['sense_at']:g} mm: the presence sensor must stand on the belt "
                                       f"(less than its length, {v['length']:g} mm)")
    cap = v["capacity"]
    return Conveyor(True, mode, v["speed"], v["length"], v["run_out"], int(cap) if math.isfinite(cap) else 0,
                    v["feed_interval"], v["sense_at"], v["locate_time"], v["scatter"], v["scatter_angle"],
                    v["velocity_noise"], v["time_noise"], on_miss)


def _strategies(r: _Reader, data: dict) -> dict[str, dict[str, float]]:
    from runtime.control.strategy_params import check_table
    t = data.get("strategies", {})
    if not isinstance(t, dict):
        r.problem("strategies", "a table of [strategies.NAME] tables")
        return {}
    out = {}
    for name, table in t.items():
        if not isinstance(table, dict):
            r.problem(f"strategies.{name}", "a table of parameter = number")
            continue
        bad = check_table(name, table)
        for key, why in bad:
            r.problem(f"strategies.{name}" + (f".{key}" if key else ""), why)
        if not bad:
            out[name] = dict(table)
    return out


def _gripper(r: _Reader, data: dict) -> Gripper | None:
    if "gripper" not in data:
        return None
    t = r.table(data, "gripper", "")
    r.known(t, "gripper", {"grip_force", "pad_length", "pad_friction", "pad_stiffness"})
    return Gripper(r.number(t, "grip_force", "gripper", "force"),
                   r.number(t, "pad_length", "gripper", "length"),
                   r.number(t, "pad_friction", "gripper", "count"),
                   r.number(t, "pad_stiffness", "gripper", "count"))


def _rcc(r: _Reader, data: dict) -> Rcc | None:
    if "rcc" not in data:
        return None
    t = r.table(data, "rcc", "")
    r.known(t, "rcc", {"fitted", "lateral_stiffness", "angular_stiffness", "centre", "lateral_travel",
                       "angular_travel", "damping_ratio"})
    fitted = t.get("fitted", False)
    if not isinstance(fitted, bool):
        r.problem("rcc.fitted", f"must be true or false, not {_tname(fitted)}")
        fitted = False
    return Rcc(fitted,
               r.number(t, "lateral_stiffness", "rcc", "stiffness"),
               r.number(t, "angular_stiffness", "rcc", "count"),
               r.number(t, "centre", "rcc", "length"),
               r.number(t, "lateral_travel", "rcc", "length"),
               r.number(t, "angular_travel", "rcc", "angle"),
               r.number(t, "damping_ratio", "rcc", "count"))


def _lines(r: _Reader, data: dict) -> Lines:
    lt = r.table(data, "lines", "", required=False)
    r.known(lt, "lines", {"arm_baud", "sensor_baud"})
    return Lines(r.number(lt, "arm_baud", "lines", "count", 9600),
                 r.number(lt, "sensor_baud", "lines", "count", 9600))


def _cell_name(r: _Reader, data: dict) -> str:
    cell_t = r.table(data, "cell", "")
    r.known(cell_t, "cell", {"name", "description"})
    return r.string(cell_t, "name", "cell")


def _robot(r: _Reader, data: dict) -> tuple[str, Frame]:
    robot_t = r.table(data, "robot", "")
    r.known(robot_t, "robot", {"kind", "tool", "grip_force"})
    if "grip_force" in robot_t:     # it was here in round 2's first cells: say where it went
        r.problem("robot.grip_force", "the jaws' force is [gripper] grip_force (one gripper, one force); "
                                      "move it there")
    kind = r.guard(lambda: _robot_kind(r, robot_t), "sir1")
    return kind, r.frame(robot_t, "tool", "robot")


def _robot_kind(r: _Reader, robot_t: dict) -> str:
    """A kind the robots registry knows and can load; its tip speed bounds the cell's speeds."""
    kind = r.string(robot_t, "kind", "robot")
    try:
        robot = registry.robot_for(kind)
    except registry.UnknownRobot as exc:
        r.fail("robot.kind", f"unknown robot kind '{kind}'; known kinds: {', '.join(exc.known)}")
    except RobotDataError as exc:
        r.fail("robot.kind", f"robot kind '{kind}' cannot be loaded: {exc}")
    r.env.update(bounds.robot_env(robot))
    return kind


def _sensor(r: _Reader, data: dict) -> Sensor:
    st = r.table(data, "sensor", "")
    kind = r.guard(lambda: r.string(st, "kind", "sensor", choices=tuple(SENSOR_KINDS)), None)
    if kind is None:
        return Sensor("fs6-120a", math.nan, math.nan, math.nan, math.nan, math.nan)
    spec = SENSOR_KINDS[kind]
    r.known(st, "sensor", {"kind", "mount", *spec["keys"]})
    mount = r.guard(lambda: r.string(st, "mount", "sensor", spec["mounts"][0], choices=spec["mounts"]),
                    spec["mounts"][0])
    r.variant = kind           # the sensor's own bounds (its datasheet)
    try:
        v = {key: r.number(st, key, "sensor", quantity, default)
             for key, (quantity, default) in spec["keys"].items()}
    finally:
        r.variant = None
    return Sensor(
        kind=kind, mount=mount,
        force_range_n=v["force_range"], torque_range_nm=v["torque_range"],
        # a threshold below the noise's 1σ is not a force the sensor tells apart
        force_resolution_n=v["force_resolution" if "force_resolution" in v else "force_precision"],
        torque_resolution_nm=v["torque_resolution" if "torque_resolution" in v else "torque_precision"],
        rate_hz=v["rate"],
        force_precision_n=v.get("force_precision"), torque_precision_nm=v.get("torque_precision"),
        force_accuracy_n=v.get("force_accuracy"), torque_accuracy_nm=v.get("torque_accuracy"),
        noise_counts=v.get("noise_counts", 0.0), drift_counts=v.get("drift_counts", 0.0),
    )


def _frames(r: _Reader, data: dict, sensor_on_flange: bool = False) -> tuple[Frame, Frame]:
    """T_S_B and T_C_B; a sensor at the flange has no T_S_B (its frame moves with the arm)."""
    ft = r.table(data, "frames", "")
    r.known(ft, "frames", {"T_C_B"} if sensor_on_flange else {"T_S_B", "T_C_B"})
    T_S_B = Frame() if sensor_on_flange else r.guard(lambda: r.frame(ft, "T_S_B", "frames"), Frame())
    return T_S_B, r.guard(lambda: r.frame(ft, "T_C_B", "frames"), Frame())


def _defaults(r: _Reader, data: dict) -> Defaults:
    dt = r.table(data, "defaults", "", required=False)
    r.known(dt, "defaults", {"insertion_force", "speed", "guarded_speed", "timeout", "max_rep", "max_depth", "approach",
                             "angular_error", "press_force", "contact_force", "force_limit", "torque_limit",
                             "screw_torque", "weld_time", "crimp_time", "max_tries", "on_failure", "unload_time",
                             "setup_time", "hold_travel", "strategy"})

    def n(key: str, quantity: str, default: float) -> float:
        return r.number(dt, key, "defaults", quantity, default)
    # force_limit and torque_limit first: other bounds refer to them
    force_limit, torque_limit, timeout = n("force_limit", "force", 100.0), n("torque_limit", "torque", 2.0), n("timeout", "time", 60.0)
    max_rep = n("max_rep", "count", 3)
    max_tries = n("max_tries", "count", 1)
    return Defaults(
        insertion_force_n=n("insertion_force", "force", 8.0),
        speed_mm_s=n("speed", "speed", 100.0),
        guarded_speed_mm_s=n("guarded_speed", "speed", 5.0),
        timeout_s=timeout,
        max_rep=int(max_rep) if math.isfinite(max_rep) else 0,
        max_depth_mm=n("max_depth", "length", 20.0),
        approach_mm=n("approach", "length", 20.0),
        angular_error_deg=n("angular_error", "angle", 1.0),
        press_force_n=n("press_force", "force", 50.0),
        contact_force_n=n("contact_force", "force", 5.0),
        force_limit_n=force_limit,
        torque_limit_nm=torque_limit,
        screw_torque_nm=n("screw_torque", "torque", 1.0),
        weld_time_s=n("weld_time", "time", 2.0),
        crimp_time_s=n("crimp_time", "time", 0.5),
        max_tries=int(max_tries) if math.isfinite(max_tries) else 0,
        on_failure=r.guard(lambda: r.string(dt, "on_failure", "defaults", default="stop", choices=ON_FAILURE), "stop"),
        unload_time_s=n("unload_time", "time", 0.0),
        setup_time_s=n("setup_time", "time", 0.0),
        hold_travel_mm=n("hold_travel", "length", 1.0),
        strategy=r.guard(lambda: _default_strategy(r, dt), ""),
    )


def _default_strategy(r: _Reader, dt: dict) -> str:
    from runtime.control import STRATEGIES
    return r.string(dt, "strategy", "defaults", default="", choices=sorted(STRATEGIES))


def _strategy_fits(r: _Reader, robot_kind: str, name: str) -> None:
    from runtime.control import cannot_run
    why = cannot_run(name, registry.robot_for(robot_kind))
    if why:
        r.problem("defaults.strategy", f"{why}; name one it can run (admittance or thesis: they pivot the part in the fingers "
                                          "for the turn the arm cannot make), or leave strategy out")


def _objects(r: _Reader, data: dict) -> tuple[dict[str, Obj], dict[str, Side]]:
    objs_t = r.table(data, "objects", "")
    objects: dict[str, Obj] = {}
    sides: dict[str, Side] = {}
    for oname, ot in objs_t.items():
        op = f"objects.{oname}"
        if not isinstance(ot, dict):
            r.problem(op, f"must be a table, not {_tname(ot)}")
            continue
        if not re.fullmatch(r"[A-Z][A-Z0-9_]*", oname):
            r.problem(op, "object names are upper case letters, digits and '_', starting with a letter")
            continue
        obj = r.guard(lambda: _parse_object(r, oname, ot, op), None)
        if obj is None:
            continue
        for sname, s in obj.sides.items():
            if sname in sides:
                r.problem(f"{op}.sides.{sname}", f"side name already used by object {sides[sname].obj}")
            elif sname in objs_t:
                r.problem(f"{op}.sides.{sname}", "a side cannot have the name of an object")
            else:
                sides[sname] = s
        objects[oname] = obj
    if not objs_t:
        r.problem("objects", "the cell has no objects")
    return objects, sides


def _check_assembled(r: _Reader, oname: str, obj: Obj, objects: dict[str, Obj], sides: dict[str, Side]) -> None:
    loc = obj.location
    if loc.kind != "assembled":
        return
    key = f"objects.{oname}.location.assembled_in"
    host = sides.get(loc.assembled_in)
    if host is None:
        hint = _nearest(loc.assembled_in, sides)
        r.fail(key, f"no side named '{loc.assembled_in}'" + (f" (did you mean {hint}?)" if hint else ""))
    if host.obj == oname:
        r.fail(key, "a part cannot start assembled in one of its own sides")
    if objects[host.obj].location.kind != "fixed":
        r.fail(key, f"{loc.assembled_in} belongs to {host.obj}, which is not fixed in the cell")
    if not any(s.kind == "end" for s in obj.sides.values()):
        r.fail(f"objects.{oname}.sides", "a part that starts assembled needs an 'end' side")
    if host.kind != "hole":
        r.fail(key, f"{loc.assembled_in} is {host.kind!r}: a part starts assembled in a hole")
    if loc.depth_mm is not None and loc.depth_mm > host.depth_mm:
        r.fail(f"objects.{oname}.location.depth", f"{loc.depth_mm:g} mm is deeper than {host.name} ({host.depth_mm:g} mm)")


def _parse_object(r: _Reader, name: str, t: dict, path: str) -> Obj:
    r.known(t, path, {"shape", "diameter", "length", "size", "mass", "friction", "location", "grasp", "sides", "interference_ok",
                      "station", "description"})
    shape = r.string(t, "shape", path, choices=SHAPES)
    if shape == "cylinder":
        diameter = r.number(t, "diameter", path, "length")
        length = r.number(t, "length", path, "length")
        size = (diameter, diameter, length)
        if "size" in t:
            r.problem(f"{path}.size", "a cylinder has 'diameter' and 'length', not 'size'")
    else:
        size = r.vector3(t, "size", path, "length")
        diameter, length = 0.0, size[2]
    loc = r.guard(lambda: _parse_location(r, r.table(t, "location", path), f"{path}.location"), None)
    mass = r.number(t, "mass", path, "mass", carried=loc is not None and loc.kind != "fixed")
    friction = r.number(t, "friction", path, "count")
    grasp = r.guard(lambda: r.frame(t, "grasp", path, required=False), Frame())
    interference_ok = t.get("interference_ok", False)
    if not isinstance(interference_ok, bool):
        r.problem(f"{path}.interference_ok", "must be true or false")
    station = t.get("station", "")
    if station not in STATIONS:
        r.problem(f"{path}.station", f"must be one of {', '.join(repr(k) for k in STATIONS if k)}, not {station!r}")
        station = ""
    elif station and loc is not None and loc.kind != "fixed":
        r.problem(f"{path}.station", "a station is fixed in the cell")
    sides_t = r.table(t, "sides", path)
    if not sides_t:
        r.fail(f"{path}.sides", "an object needs at least one named side")
    sides = {}
    for sname, st in sides_t.items():
        sp = f"{path}.sides.{sname}"
        if not isinstance(st, dict):
            r.problem(sp, f"must be a table, not {_tname(st)}")
        elif not re.fullmatch(r"[A-Z][A-Z0-9_]*", sname):
            r.problem(sp, "side names are upper case letters, digits and '_'")
        else:
            side = r.guard(lambda: _parse_side(r, name, sname, st, sp), None)
            if side is not None:
                sides[sname] = side
    if loc is None or not sides:
        raise _Bad(path)
    return Obj(name, shape, diameter, length, size, mass, friction, loc, grasp, sides, interference_ok, station)


def _pose(r: _Reader, t: dict, path: str) -> Frame:
    return Frame(r.vector3(t, "xyz", path, "length", (0, 0, 0)), r.vector3(t, "rpy", path, "angle", (0, 0, 0)))


def _parse_location(r: _Reader, t: dict, path: str) -> Location:
    kinds = [k for k in ("fixed_in", "presented_on", "assembled_in") if k in t]
    if len(kinds) != 1:
        r.fail(path, "give exactly one of fixed_in = \"S\"|\"B\", presented_on = \"conveyor\", assembled_in = \"<SIDE>\"")
    kind = kinds[0]
    if kind == "fixed_in":
        r.known(t, path, {"fixed_in", "xyz", "rpy", "noise", "noise_angle"})
        frame = r.string(t, "fixed_in", path, choices=("S", "B"))
        # noise: how far the fixture may really be from this pose (unknown to the robot)
        return Location("fixed", frame, _pose(r, t, path),
                        noise_mm=r.number(t, "noise", path, "length", 0.0),
                        noise_deg=r.number(t, "noise_angle", path, "angle", 0.0))
    if kind == "presented_on":
        r.known(t, path, {"presented_on", "xyz", "rpy", "noise", "noise_angle"})
        r.string(t, "presented_on", path, choices=("conveyor",))
        return Location("presented", "C", _pose(r, t, path),
                        noise_mm=r.number(t, "noise", path, "length", 0.0),
                        noise_deg=r.number(t, "noise_angle", path, "angle", 0.0))
    r.known(t, path, {"assembled_in", "depth"})
    depth = r.number(t, "depth", path, "length") if "depth" in t else None
    return Location("assembled", assembled_in=r.string(t, "assembled_in", path), depth_mm=depth)


def _parse_side(r: _Reader, obj: str, name: str, t: dict, path: str) -> Side:
    kind = r.string(t, "kind", path, choices=SIDE_KINDS)
    common = {"kind", "xyz", "rpy", "description"}
    allowed = {"end": {"diameter", "thread_pitch", "pattern", "twist"},
               "hole": {"diameter", "depth", "chamfer", "thread_pitch", "pattern", "twist"},
               "face": {"size"}}[kind]
    r.known(t, path, common | allowed | set(CONTACT_KEYS[kind]))
    pose = _pose(r, t, path)
    kw: dict[str, Any] = {}
    if kind in ("end", "hole"):
        kw["diameter_mm"] = r.number(t, "diameter", path, "length")
        kw["thread_pitch_mm"] = r.number(t, "thread_pitch", path, "length", 0.0)
        kw["twist_deg"] = r.number(t, "twist", path, "angle", 0.0)
        if "pattern" in t:
            pat = t["pattern"]
            if not isinstance(pat, list) or len(pat) < 2 or not all(isinstance(p, list) and len(p) == 2 for p in pat):
                r.problem(f"{path}.pattern", "must be a list of at least two [x, y] offsets (mm)")
            else:
                kw["pattern_mm"] = tuple(tuple(r.quantity(v, f"{path}.pattern[{i}]", "length") for v in p)
                                         for i, p in enumerate(pat))
    if kind == "hole":
        kw["depth_mm"] = r.number(t, "depth", path, "length")
        kw["chamfer_mm"] = r.number(t, "chamfer", path, "length", 0.0)
        if kw["chamfer_mm"] >= kw["depth_mm"]:      # false when either is already reported (NaN)
            r.problem(f"{path}.chamfer", "the chamfer must be smaller than the hole's depth")
    if kind == "face":
        kw["size_mm"] = r.vector(t, "size", path, 2, "length")
    contact = tuple((k, r.number(t, k, path, q)) for k, q in CONTACT_KEYS[kind].items() if k in t)
    if contact:
        kw["contact"] = contact
        _check_contact(r, dict(contact), kw, path)
    return Side(name, obj, kind, pose, **kw)


def _check_contact_lengths(r: _Reader, oname: str, obj: Obj) -> None:
    """What a contact key of an end says along the part must fit in the part's length."""
    for side in obj.sides.values():
        width, start = side.param("groove_width"), side.param("groove_from_end", 0.0) or 0.0
        along = {"thread_length": side.param("thread_length"), "shoulder": side.param("shoulder"),
                 "groove_width": start + width if width is not None else None}
        for key, v in along.items():
            if v is not None and math.isfinite(v) and math.isfinite(obj.height_mm) and v >= obj.height_mm:
                r.problem(f"objects.{oname}.sides.{side.name}.{key}",
                          f"{v:g} mm reaches the end of {oname} ({obj.height_mm:g} mm long)")


def _check_contact(r: _Reader, c: dict[str, float], kw: dict, path: str) -> None:
    """The contact keys against the side's own geometry (the part's length is judged in _check_parts)."""
    d = kw.get("diameter_mm", math.nan)
    depth = kw.get("depth_mm", math.nan)
    # (key, what it is compared with, must it be above (+1) or below (-1), (0: at most), why)
    rules = (
        ("head_diameter", d, +1, "must be more than the side's diameter"),
        ("bush_diameter", d, +1, "must be more than the hole's diameter"),
        ("groove_depth", d / 2, -1, "must be less than the radius"),
        ("tip_chamfer", d / 2, -1, "must be less than the radius"),
        ("hook_thickness", c.get("hook_length", math.nan), -1, "must be less than hook_length"),
        ("slot_depth", depth, 0, "must be at most the socket's depth"),
        ("spring_start", c.get("slot_depth", math.nan), -1, "must be above slot_depth"),
    )
    for key, ref, sense, why in rules:
        v = c.get(key)
        if v is None or not (math.isfinite(v) and math.isfinite(ref)):
            continue                  # absent, or already reported
        ok = v > ref if sense > 0 else v < ref if sense < 0 else v <= ref
        if not ok:
            r.problem(f"{path}.{key}", f"{v:g} {why}")
