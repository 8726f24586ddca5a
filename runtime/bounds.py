"""The lower and upper bound of every number a program or a cell model may give.

One table, the single source: the checker judges constraints by it, the cell
model reader judges every quantity by it, and the README's table is made from
it (`markdown()`; a test keeps the two equal). Values are in TAL's internal
units (mm, deg, N, N·m, mm/s, s, kg, Hz). A bound is a number or the name of
another value it depends on ("sensor.force_range", "TIMEOUT"), resolved where
the value is judged.
"""
from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass

from runtime.units import DEFAULT_UNIT

SIR1_PAYLOAD_KG = 2.0           # thesis §2.4: "the pay-load of the arm is 2 kg"

Limit = float | str


@dataclass(frozen=True)
class Bound:
    key: str                # a constraint name, or a cell-model key path ('*': any name, '**': any path, '[]': any index)
    quantity: str           # runtime.units quantity, or "count"
    low: Limit
    high: Limit
    source: str
    low_open: bool = False  # the low value itself is not allowed (x > low)
    integer: bool = False
    nonzero: bool = False
    nonzero_why: str = ""
    low_what: str = ""      # how a message names the low bound ("the FS6-120A's force resolution")
    high_what: str = ""

    @property
    def unit(self) -> str:
        if self.quantity == "torque":
            return "N·m"
        return DEFAULT_UNIT.get(self.quantity, "") if self.quantity != "count" else ""


_F, _T, _L, _A = "force", "torque", "length", "angle"
MAX_TRIES = 10
_TRIES = ("assumed: §6 gives no number; a task that fails 10 times has a cause that "
          "rescheduling does not remove")
_THESIS_SENSOR = "thesis §3.2.3: the FS6-120A measures 200 N and 4 N·m, to 0.1 N and 0.002 N·m"
_UR5E_SENSOR = ("UR5e datasheet: the built-in F/T sensor measures 50 N and 10 N·m, precision 3.5 N / 0.2 N·m, "
                "accuracy 4.0 N / 0.3 N·m")

CONSTRAINTS: dict[str, Bound] = {b.key: b for b in (
    Bound("FORCETHR", _F, "sensor.force_resolution", "sensor.force_range",
          "the cell's sensor (FS6-120A: " + _THESIS_SENSOR + "; ur5e-ft: its precision is the resolution)",
          low_what="the sensor's force resolution", high_what="the sensor's force range"),
    Bound("TORQTHR", _T, "sensor.torque_resolution", "defaults.torque_limit",
          "the cell's sensor (thesis §3.2.3 for the FS6-120A); the cell's torque_limit: a larger moment stops the motion first",
          low_what="the sensor's torque resolution", high_what="the cell's torque_limit"),
    Bound("DEPTH", _L, 0.0, "hole.depth", "the hole's depth in the cell model (and what stands out below the fingers)",
          low_open=True, high_what="the hole's depth"),
    Bound("SPEED", "speed", 0.1, "robot.max_tip_speed",
          "low: assumed (slower, a 20 mm insertion takes over 3 min); high: the cell's robot's tip speed "
          "(SIR-1: thesis §2.4, 460 mm/s; UR5e: its datasheet's 1 m/s)",
          low_what="the slowest mating speed", high_what="the robot's top speed at the finger tip"),
    Bound("TIMEOUT", "time", 0.1, 3600.0, "assumed: a mating needs at least a few control cycles; an hour is a stuck cell",
          low_what="the shortest TOUT", high_what="an hour"),
    Bound("MAXREP", "count", 1, 100, "assumed: Appendix G repeats 3 times; past 100 the part is jammed", integer=True,
          low_what="one repetition", high_what="the most repetitions"),
    Bound("ANGLE", _A, "-robot.roll_sweep", "robot.roll_sweep",
          "the range of the robot's last joint, which turns the part (SIR-1: Table 4.1's 350° wrist roll; UR5e: 720°)",
          nonzero=True, nonzero_why="nothing would twist",
          low_what="the range of the robot's last joint", high_what="the range of the robot's last joint"),
    Bound("DWELL", "time", 0.0, "TIMEOUT", "assumed: the hold is part of the mating, which TOUT bounds",
          low_open=True, high_what="the task's TIMEOUT"),
    Bound("MAXTRY", "count", 1, MAX_TRIES, _TRIES, integer=True, low_what="one try", high_what="the most tries"),
)}

_ASSUMED_CELL = "assumed: larger than any part of a bench-top cell"
_POSE = "assumed: the cell fits in 4 m around the base"

CELL: tuple[Bound, ...] = (
    Bound("robot.tool.xyz[]", _L, -500.0, 500.0, "assumed: longer than the SIR-1's forearm (Table 4.1) makes no tool"),
    Bound("**.rpy[]", _A, -360.0, 360.0, "one turn either way"),
    Bound("sensor.force_range (fs6-120a)", _F, 0.0, 200.0, _THESIS_SENSOR, low_open=True),
    Bound("sensor.torque_range (fs6-120a)", _T, 0.0, 4.0, _THESIS_SENSOR, low_open=True),
    Bound("sensor.force_resolution (fs6-120a)", _F, 0.0, "sensor.force_range", _THESIS_SENSOR, low_open=True),
    Bound("sensor.torque_resolution (fs6-120a)", _T, 0.0, "sensor.torque_range", _THESIS_SENSOR, low_open=True),
    Bound("sensor.rate (fs6-120a)", "frequency", 1.8, 240.0, "thesis §3.2.3: the data rate is programmable from 1.8 to 240 Hz"),
    Bound("sensor.force_range (ur5e-ft)", _F, 0.0, 50.0, _UR5E_SENSOR, low_open=True),
    Bound("sensor.torque_range (ur5e-ft)", _T, 0.0, 10.0, _UR5E_SENSOR, low_open=True),
    Bound("sensor.force_precision (ur5e-ft)", _F, 0.0, "sensor.force_range", _UR5E_SENSOR, low_open=True),
    Bound("sensor.torque_precision (ur5e-ft)", _T, 0.0, "sensor.torque_range", _UR5E_SENSOR, low_open=True),
    Bound("sensor.force_accuracy (ur5e-ft)", _F, 0.0, "sensor.force_range", _UR5E_SENSOR, low_open=True),
    Bound("sensor.torque_accuracy (ur5e-ft)", _T, 0.0, "sensor.torque_range", _UR5E_SENSOR, low_open=True),
    Bound("sensor.rate (ur5e-ft)", "frequency", 1.0, 500.0,
          "UR's RTDE guide: e-Series outputs are read at 1 to 500 Hz"),
    Bound("sensor.noise_counts (fs6-120a)", "count", 0.0, 10.0,
          "assumed: the thesis and the FS6-120A manual of App. B give no noise figure; "
          "half a count (σ) is the emulators' figure, a gauge is never quiet"),
    Bound("sensor.drift_counts (fs6-120a)", "count", 0.0, 20.0,
          "assumed: no drift figure in the thesis or App. B; a residual of a count after RB "
          "(temperature, the fixture settling) is the least a strain gauge shows"),
    Bound("lines.arm_baud", "count", 300, 38400, "thesis App. B: the FS6-120A's lines run 300..38400 baud; "
          "the host program's listings open both lines at 9600", integer=True),
    Bound("lines.sensor_baud", "count", 300, 38400, "thesis App. B: X = 1..8 selects 38400..300 baud", integer=True),
    Bound("gripper.grip_force", _F, 0.0, 500.0, "assumed: more than a small electric gripper closes with", low_open=True),
    Bound("gripper.pad_length", _L, 0.0, 200.0, "assumed: longer than any finger of a bench-top cell", low_open=True),
    Bound("gripper.pad_friction", "count", 0.0, 2.0, "Coulomb μ of pad on part: rubber on steel is at most ~1.5",
          low_open=True),
    Bound("gripper.pad_stiffness", "count", 0.0, 1000.0, "N·m/deg; assumed: above it the pads are as rigid as "
          "the weld of a rigid grasp", low_open=True),
    Bound("rcc.lateral_stiffness", "stiffness", 0.0, 1000.0, "assumed: an RCC stiffer than the arm (15-50 N/mm "
          "at the hand) adds no compliance", low_open=True),
    Bound("rcc.angular_stiffness", "count", 0.0, 100.0, "N·m/deg; assumed, as lateral_stiffness", low_open=True),
    Bound("rcc.centre", _L, -500.0, 500.0, "as robot.tool.xyz: the compliance centre beyond the gripper frame"),
    Bound("rcc.lateral_travel", _L, 0.0, 20.0, "assumed: RCCs travel a few mm sideways", low_open=True),
    Bound("rcc.angular_travel", _A, 0.0, 10.0, "assumed: RCCs tilt a few degrees", low_open=True),
    Bound("rcc.damping_ratio", "count", 0.0, 2.0, "elastomer loss factors are 0.1-1 (ζ = η/2); 2 is overdamped",
          low_open=True),
    Bound("frames.*.xyz[]", _L, -2000.0, 2000.0, _POSE),
    Bound("defaults.insertion_force", _F, 0.0, "sensor.force_range", _THESIS_SENSOR, low_open=True),
    Bound("defaults.speed", "speed", 0.1, "robot.max_tip_speed", "the robot's tip speed (SIR-1: thesis §2.4); low as SPEED"),
    Bound("defaults.guarded_speed", "speed", 0.1, "robot.max_tip_speed", "as SPEED"),
    Bound("defaults.timeout", "time", 0.1, 3600.0, "as TIMEOUT"),
    Bound("defaults.max_rep", "count", 1, 100, "as MAXREP", integer=True),
    Bound("defaults.max_tries", "count", 1, MAX_TRIES, "as MAXTRY", integer=True),
    Bound("defaults.unload_time", "time", 0.0, 3600.0, "assumed: unloading a product and setting up the next "
          "base part (tal run --repeat) takes under an hour"),
    Bound("defaults.setup_time", "time", 0.0, 3600.0, "as unload_time"),
    Bound("defaults.max_depth", _L, 0.0, 1000.0, _ASSUMED_CELL, low_open=True),
    Bound("defaults.approach", _L, 0.0, 1000.0, _ASSUMED_CELL, low_open=True),
    Bound("defaults.angular_error", _A, 0.0, 45.0, "assumed: a part tilted more than 45° is not being mated", low_open=True),
    Bound("defaults.press_force", _F, 0.0, "sensor.force_range", _THESIS_SENSOR, low_open=True),
    Bound("defaults.contact_force", _F, 0.0, "sensor.force_range", _THESIS_SENSOR, low_open=True),
    Bound("defaults.force_limit", _F, 0.0, "sensor.force_range", _THESIS_SENSOR, low_open=True),
    Bound("defaults.torque_limit", _T, 0.0, "sensor.torque_range", _THESIS_SENSOR, low_open=True),
    Bound("defaults.screw_torque", _T, 0.0, "defaults.torque_limit", "the cell's torque_limit stops a larger torque first",
          low_open=True),
    Bound("defaults.weld_time", "time", 0.0, "defaults.timeout", "as DWELL", low_open=True),
    Bound("defaults.crimp_time", "time", 0.0, "defaults.timeout", "as DWELL", low_open=True),
    Bound("defaults.hold_travel", _L, 0.0, 3.0, "assumed: at most one serial MOVE (3 mm) past contact, so a "
          "missing part is never pressed into", low_open=True),
    # The belt of the object presentation system (§2.2, §6; runtime/conveyor.py).
    Bound("conveyor.speed", "speed", 0.0, 1000.0, "assumed: assembly-line belts run below 1 m/s", low_open=True),
    Bound("conveyor.length", _L, 0.0, 5000.0, "assumed: a bench-top cell's belt", low_open=True),
    Bound("conveyor.run_out", _L, 0.0, 1000.0, "assumed, as length", low_open=True),
    Bound("conveyor.capacity", "count", 1, 100, "assumed: a belt holds at least the part it presents", integer=True),
    Bound("conveyor.feed_interval", "time", 0.0, 600.0, "assumed: a feeder slower than 10 min is stopped"),
    Bound("conveyor.sense_at", _L, 0.0, 5000.0, "and less than the belt's length"),
    Bound("conveyor.locate_time", "time", 0.0, 60.0, "assumed: a vision system slower than a minute is stopped"),
    Bound("conveyor.scatter", _L, 0.0, 100.0, "assumed: on a belt a few cm wide"),
    Bound("conveyor.scatter_angle", _A, 0.0, 180.0, "any turn"),
    Bound("conveyor.velocity_noise", "speed", 0.0, 100.0, "assumed: a vision system worse than 0.1 m/s tracks nothing"),
    Bound("conveyor.time_noise", "time", 0.0, 1.0, "assumed: a timestamp worse than 1 s is no timestamp"),
    Bound("objects.*.diameter", _L, 0.0, 1000.0, _ASSUMED_CELL, low_open=True),
    Bound("objects.*.length", _L, 0.0, 1000.0, _ASSUMED_CELL, low_open=True),
    Bound("objects.*.size[]", _L, 0.0, 1000.0, _ASSUMED_CELL, low_open=True),
    Bound("objects.*.mass", "mass", 0.0, 100.0, "assumed: a fixture a bench can hold", low_open=True),
    Bound("objects.*.mass (a part the arm carries)", "mass", 0.0, SIR1_PAYLOAD_KG, "thesis §2.4: the SIR-1's 2 kg payload",
          low_open=True),
    Bound("objects.*.friction", "count", 0.0, 2.0, "assumed: Coulomb coefficients of real materials", low_open=True),
    Bound("objects.*.location.xyz[]", _L, -2000.0, 2000.0, _POSE),
    Bound("objects.*.location.noise", _L, 0.0, 50.0, "assumed: a vision system (presented) or a fixture's location (fixed) worse than 5 cm locates nothing"),
    Bound("objects.*.location.noise_angle", _A, 0.0, 45.0, "assumed, as angular_error"),
    Bound("objects.*.location.depth", _L, 0.0, 1000.0, "and at most the depth of its hole", ),
    Bound("objects.*.grasp.xyz[]", _L, -1000.0, 1000.0, _ASSUMED_CELL),
    Bound("objects.*.sides.*.xyz[]", _L, -1000.0, 1000.0, _ASSUMED_CELL),
    Bound("objects.*.sides.*.diameter", _L, 0.0, 1000.0, _ASSUMED_CELL, low_open=True),
    Bound("objects.*.sides.*.depth", _L, 0.0, 1000.0, _ASSUMED_CELL, low_open=True),
    Bound("objects.*.sides.*.chamfer", _L, 0.0, 1000.0, "and smaller than the hole's depth"),
    Bound("objects.*.sides.*.thread_pitch", _L, 0.0, 10.0, "assumed: ISO coarse threads stop at 6 mm (M64)"),
    Bound("objects.*.sides.*.twist", _A, "-robot.roll_sweep", "robot.roll_sweep", "as ANGLE"),
    Bound("objects.*.sides.*.pattern[]", _L, -1000.0, 1000.0, _ASSUMED_CELL),
    Bound("objects.*.sides.*.size[]", _L, 0.0, 1000.0, _ASSUMED_CELL, low_open=True),
    # The contact models' geometry and materials (runtime/sim/contacts; cellmodel.CONTACT_KEYS).
    *(Bound(f"objects.*.sides.*.{k}", q, lo, hi, src, low_open=lo_open, integer=q == "count" and k in ("hooks", "lugs"))
      for k, (q, lo, hi, lo_open, src) in {
          "thread_length": (_L, 0.0, 1000.0, True, "and at most the part's length"),
          "head_diameter": (_L, 0.0, 1000.0, True, "and more than the thread's diameter (ISO 4762: d_w)"),
          "tip_chamfer": (_L, 0.0, 1000.0, False, "and less than the radius (ISO 4753: to below the minor diameter)"),
          "joint_stiffness": ("stiffness", 0.0, 1e7, True, "assumed: stiffer than steel bolted joints (~1e6 N/mm) is no joint"),
          "shear_strength": ("pressure", 0.0, 2000.0, True, "assumed: above the strongest bolt steels (ISO 898-1, 12.9)"),
          "shoulder": (_L, 0.0, 1000.0, True, "and less than the part's length"),
          "bush_diameter": (_L, 0.0, 1000.0, True, "and more than the hole's diameter (Lamé's outer diameter)"),
          "youngs_modulus": ("pressure", 1.0, 500000.0, False, "assumed: from soft elastomers to tungsten carbide"),
          "poisson": ("count", 0.0, 0.499, False, "a stable isotropic material has 0 ≤ ν < 0.5"),
          "groove_from_end": (_L, 0.0, 1000.0, True, "and the groove within the part's length"),
          "groove_width": (_L, 0.0, 1000.0, True, "and the groove within the part's length"),
          "groove_depth": (_L, 0.0, 1000.0, True, "and less than the radius"),
          "hooks": ("count", 1, 12, False, "assumed: snap rings have 1 to a dozen hooks"),
          "hook_length": (_L, 0.0, 1000.0, True, _ASSUMED_CELL),
          "hook_thickness": (_L, 0.0, 1000.0, True, "and less than the hook's length (a cantilever, Bayer)"),
          "hook_width": (_L, 0.0, 1000.0, True, _ASSUMED_CELL),
          "lead_angle": (_A, 0.0, 80.0, True, "Bayer: W grows without bound as μ·tan α → 1; 80° is past any design"),
          "retention_angle": (_A, 0.0, 90.0, False, "Bayer: 90° does not come off"),
          "permissible_strain": ("count", 0.0, 0.5, True, "Bayer/BASF tables: a few per cent"),
          "lugs": ("count", 1, 8, False, "assumed: bayonets have 1 to 8 lugs"),
          "lug_width": (_L, 0.0, 1000.0, True, _ASSUMED_CELL),
          "lug_height": (_L, 0.0, 1000.0, True, _ASSUMED_CELL),
          "lug_radial": (_L, 0.0, 1000.0, True, _ASSUMED_CELL),
          "slot_depth": (_L, 0.0, 1000.0, True, "and at most the socket's depth"),
          "detent": (_L, 0.0, 1000.0, False, "the notch's rise at the end of the twist (0: none)"),
          "spring_start": (_L, 0.0, 1000.0, False, "and above the slot's depth"),
          "spring_rate": ("stiffness", 0.0, 1e4, True, "assumed: a bayonet's spring a hand can push"),
          "spring_preload": (_F, 0.0, 1000.0, False, "assumed: a hand's push"),
      }.items()),
)


def cell_bound(key: str, carried: bool = False, variant: str | None = None) -> Bound | None:
    """The bound of a cell-model key path (indices as in 'robot.tool.xyz[0]'); with a
    `variant` (a sensor kind), the bound written for it ("sensor.rate (ur5e-ft)") first."""
    generic = re.sub(r"\[\d+\]", "[]", key)
    if carried and _pattern("objects.*.mass").fullmatch(generic):
        return _CARRIED
    if variant is not None and f"{generic} ({variant})" in _BY_KEY:
        return _BY_KEY[f"{generic} ({variant})"]
    return next((b for b in CELL if " (" not in b.key and _pattern(b.key).fullmatch(generic)), None)


@functools.lru_cache(maxsize=None)
def _pattern(key: str) -> re.Pattern:
    """A key pattern as a regex: '*' is one name (no dots), '**' any path, '[]' any index."""
    return re.compile(re.escape(key).replace(r"\*\*", ".+").replace(r"\*", r"[^.]+"))


_CARRIED = next(b for b in CELL if b.key == "objects.*.mass (a part the arm carries)")
_BY_KEY = {b.key: b for b in CELL}


# How a message names a bound that is another value.
REFERENCES = {
    "sensor.force_range": "the sensor's force range", "sensor.torque_range": "the sensor's torque range",
    "sensor.force_resolution": "the sensor's force resolution", "sensor.torque_resolution": "the sensor's torque resolution",
    "defaults.torque_limit": "the cell's torque_limit", "defaults.timeout": "the cell's default timeout",
    "TIMEOUT": "the task's TIMEOUT", "hole.depth": "the hole's depth",
    "robot.max_tip_speed": "the robot's tip speed",
    "robot.roll_sweep": "the range of the robot's last joint", "-robot.roll_sweep": "the range of the robot's last joint",
}


def robot_env(robot) -> dict[str, float]:
    """The bounds a cell's robot sets: its tip speed, and the sweep of its last joint
    (the one that turns a held part: ANGLE, a hole's twist)."""
    lo, hi = robot.joint_limits_deg[-1]
    return {"robot.max_tip_speed": float(robot.max_tip_speed_mm_s), "robot.roll_sweep": float(hi - lo)}


def resolve(limit: Limit, env: dict[str, float]) -> float | None:
    """A bound's value ("-name": the opposite of name's); None when it depends on something unknown here."""
    if isinstance(limit, str):
        sign = -1.0 if limit.startswith("-") else 1.0
        v = env.get(limit.lstrip("-"))
        return None if v is None or not math.isfinite(v) else sign * float(v)
    return float(limit)


@dataclass(frozen=True)
class Violation:
    """How a value breaks its bound: `kind` (finite | whole | zero | low | high), the `phrase` that
    says it, and whether the phrase names the limit it is compared with (`names_limit`: "is below
    the sensor's force resolution (3.5 N)", read after the value; else "must be at least 2 mm")."""
    kind: str
    phrase: str
    names_limit: bool = False


def violation(b: Bound, x: float, env: dict[str, float]) -> Violation | None:
    """How x breaks the bound, or None when it is within it.

    Written so that NaN (and inf) can never pass: every test is 'not (within)'."""
    unit = f" {b.unit}" if b.unit else ""
    if not math.isfinite(x):
        return Violation("finite", "must be a finite number")
    if b.integer and x != int(x):
        return Violation("whole", "must be a whole number")
    if b.nonzero and x == 0:
        return Violation("zero", "must not be zero")
    lo, hi = resolve(b.low, env), resolve(b.high, env)
    if lo is not None and not (x > lo if b.low_open else x >= lo):
        what = _name(b.low_what, b.low)
        if b.low_open and lo == 0:
            return Violation("low", "must be greater than zero")
        return Violation("low", f"is below {what}({_g(lo)}{unit})", True) if what else \
            Violation("low", f"must be at least {_g(lo)}{unit}")
    if hi is not None and not (x <= hi):
        what = _name(b.high_what, b.high)
        return Violation("high", f"is beyond {what}({_g(hi)}{unit})", True) if what else \
            Violation("high", f"must be at most {_g(hi)}{unit}")
    return None


def _name(what: str, limit: Limit) -> str:
    """'the sensor's force range ' (with its space), or '' for a bound that is a plain number."""
    what = what or (REFERENCES.get(limit, limit) if isinstance(limit, str) else "")
    return f"{what} " if what else ""


def _g(x: float) -> str:
    return f"{x:g}"


def _show(limit: Limit, b: Bound) -> str:
    if isinstance(limit, str):
        return f"`{limit}`"
    if b.integer:
        return str(int(limit))
    return _g(float(limit))


def rows() -> list[tuple[str, str, str, str, str]]:
    """(what, unit, low, high, source) for every bound, constraints first."""
    out = []
    for b in (*CONSTRAINTS.values(), *CELL):
        low = ("> " if b.low_open else "≥ ") + _show(b.low, b)
        high = "≤ " + _show(b.high, b)
        if b.nonzero:
            low += ", ≠ 0"
        what = b.key if b.key.isupper() else f"`{b.key}`"
        out.append((what, b.unit or ("whole number" if b.integer else "—"), low, high, b.source))
    return out


def markdown() -> str:
    lines = ["| value | unit | lower | upper | source |", "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows()]
    return "\n".join(lines) + "\n"
