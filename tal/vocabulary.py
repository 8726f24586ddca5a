"""What each TAL word means: verbs, relations, modifiers, constraints.

The grammar only knows where words stand; this table knows which words exist
and how they combine, so the language grows here (thesis §2.3.2: "not yet
fully specified").
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, replace
from typing import Callable

from runtime.units import DEFAULT_UNIT

RELATIONS = {
    "FIT": "a peg-like side (end) enters a hole (either may be the held part's side)",
    "AGAINST": "two faces in contact, facing each other",
    "COPLANAR": "two faces in one plane, facing the same way",
}

MODIFIERS = {
    "GUARDED": "contact motion is force-guarded: it stops on a force threshold (the default)",
    "FREE_MOVE": "the final motion is position-controlled, with only the safety limits watching the forces",
}


@dataclass(frozen=True)
class ConstraintSpec:
    quantity: str          # runtime.units quantity, or "count" / "name"
    meaning: str
    integer: bool = False

    @property
    def unit(self) -> str:
        return DEFAULT_UNIT.get(self.quantity, "")


CONSTRAINTS = {
    "FORCETHR": ConstraintSpec("force", "force threshold: Fz_th1 of the insertion, or the press / contact / holding force"),
    "TORQTHR": ConstraintSpec("torque", "torque threshold: the tightening torque of SCREW, the twist torque limit of "
                                        "PUSH_TWIST, the moment that stops an insertion"),
    "DEPTH": ConstraintSpec("length", "insertion depth below the hole's entrance"),
    "SPEED": ConstraintSpec("speed", "speed of the guarded and mating motion"),
    "TIMEOUT": ConstraintSpec("time", "TOUT of §6: the mating must end within this time, else MATFAIL"),
    "MAXREP": ConstraintSpec("count", "repetitions of the lateral/angular correction before wedging recovery", integer=True),
    "ANGLE": ConstraintSpec("angle", "twist angle of PUSH_TWIST"),
    "DWELL": ConstraintSpec("time", "hold time of WELD_SOLD and CRIP_SHT"),
    "STRATEGY": ConstraintSpec("name", "the force-control strategy of the mating"),
    "MAXTRY": ConstraintSpec("count", "tries the task scheduler gives the task (§6: it reschedules a task that ends "
                                      "OBJFAIL or MATFAIL); without it, the cell's [defaults] max_tries", integer=True),
}

# Constraints every verb takes: they are the task scheduler's, not the motion's.
SCHEDULING = ("MAXTRY",)

_MATING = ("FORCETHR", "TORQTHR", "DEPTH", "SPEED", "TIMEOUT", "MAXREP", "STRATEGY")
_PLACING = ("FORCETHR", "SPEED")    # a placing's only timed motion is its guarded contact, which has no TOUT
_REMOVING = ("FORCETHR", "SPEED", "TIMEOUT")
# With FREE_MOVE a verb makes no force-guarded motion: these constraints would have nothing to act on.
_GUARDED_ONLY = ("FORCETHR", "SPEED", "TIMEOUT")


@dataclass(frozen=True)
class VerbSpec:
    """One verb, everything TAL knows of it: the checker, the planner, the REPL, the editor's
    completion and hover all read it from here. A new verb is a record given to register() and
    its expansion function (the planner's outline: tal/planner.py)."""
    name: str
    relations: tuple[str, ...]
    # allowed (held side kind, assembly side kind) pairs
    kinds: tuple[tuple[str, str], ...]
    modifiers: tuple[str, ...]
    constraints: tuple[str, ...]
    takes: str             # "presented": the part comes from the conveyor; "assembled": it is in the assembly (a removal)
    meaning: str
    # "module:function" (or the function) that expands a checked task into primitives: fn(ctx)
    expansion: str | Callable
    free_ignores: tuple[str, ...] = ()   # constraints that only a GUARDED execution uses
    placed_by: str | None = None         # a removal: the verb that must have placed the part (None: any)
    # how a peg and its hole may compare: "clearance" (the peg smaller), "interference" (the
    # peg larger: a press fit), "retainer" (larger when the part's interference_ok says it springs over)
    fit: str = "clearance"
    min_pins: int = 1                    # pins the held part must have (several: a pattern at once)
    threaded: bool = False               # both sides need one thread pitch
    twists: bool = False                 # the hole's twist_deg, or ANGLE, gives the twist
    inserts: bool = False                # FORCETHR is an insertion threshold (an Insert primitive)
    # check-time physics of the verb, "module:function"s called as fn(cell, spec, obj, held, asm,
    # params, span, constraint spans) -> [Diagnostic] once the instruction is otherwise clean
    checks: tuple[str | Callable, ...] = ()

    @property
    def removes(self) -> bool:
        """The part leaves the assembly (and goes back to the conveyor)."""
        return self.takes == "assembled"

    def expand(self, ctx) -> None:
        _resolve(self.expansion)(ctx)

    def check_functions(self) -> list[Callable]:
        return [_resolve(c) for c in self.checks]


def _resolve(ref: str | Callable) -> Callable:
    """A registry reference: the function itself, or "module:function" imported when first used
    (the planner imports this module, so the registry cannot import the planner)."""
    if callable(ref):
        return ref
    module, _, attr = ref.partition(":")
    return getattr(importlib.import_module(module), attr)


VERBS: dict[str, VerbSpec] = {}


def register(spec: VerbSpec) -> VerbSpec:
    """Add a verb to the language (it takes the scheduler's constraints too); returns its record."""
    if spec.name in VERBS:
        raise ValueError(f"the verb {spec.name} is already registered")
    unknown = [w for w in spec.relations if w not in RELATIONS] + [w for w in spec.modifiers if w not in MODIFIERS] \
        + [w for w in spec.constraints if w not in CONSTRAINTS]
    if unknown or spec.takes not in ("presented", "assembled") or spec.fit not in ("clearance", "interference", "retainer"):
        raise ValueError(f"verb {spec.name}: unknown words {unknown}, takes {spec.takes!r} or fit {spec.fit!r}")
    spec = replace(spec, constraints=spec.constraints + tuple(c for c in SCHEDULING if c not in spec.constraints))
    VERBS[spec.name] = spec
    return spec


def unregister(name: str) -> None:
    """Take a verb out of the language (a test's toy verb)."""
    VERBS.pop(name)


_PLAN = "tal.planner:"
_FASTENING = "tal.fastening_checks:"

for _spec in (
    VerbSpec("SIMP_PEG_IN_HOLE", ("FIT",), (("end", "hole"),), ("GUARDED",), _MATING, "presented",
             "insert a peg into a hole under force control (§5.3.3)", _PLAN + "simp_peg_in_hole", inserts=True),
    VerbSpec("PUSH_TWIST", ("FIT",), (("end", "hole"),), ("GUARDED",), ("FORCETHR", "TORQTHR", "DEPTH", "SPEED", "TIMEOUT", "ANGLE"),
             "presented", "push a spigot into its socket and twist it to lock (bayonet)", _PLAN + "push_twist",
             twists=True, checks=(_FASTENING + "grip_torque",)),
    VerbSpec("MULT_PEG_IN_HOLE", ("FIT",), (("end", "hole"),), ("GUARDED",), _MATING, "presented",
             "insert several pins of one part into a matching pattern of holes at once", _PLAN + "mult_peg_in_hole",
             min_pins=2, inserts=True),
    VerbSpec("PEG_RETAIN", ("FIT",), (("hole", "end"), ("end", "hole")), ("GUARDED",), ("FORCETHR", "DEPTH", "SPEED", "TIMEOUT"),
             "presented", "push a retainer (clip, retaining pin) onto or into an assembled part", _PLAN + "peg_retain",
             fit="retainer", checks=(_FASTENING + "snap_force",)),
    VerbSpec("SCREW", ("FIT",), (("end", "hole"),), ("GUARDED",), ("FORCETHR", "TORQTHR", "DEPTH", "SPEED", "TIMEOUT"),
             "presented", "drive a threaded part into a threaded hole to a tightening torque", _PLAN + "screw",
             threaded=True, checks=(_FASTENING + "grip_torque",)),
    VerbSpec("FORCE_FIT", ("FIT",), (("end", "hole"),), ("GUARDED",), ("FORCETHR", "DEPTH", "SPEED", "TIMEOUT"),
             "presented", "press a part into an interference fit", _PLAN + "force_fit",
             fit="interference", checks=(_FASTENING + "press_force",)),
    VerbSpec("RMV_LOC_PIN", ("FIT",), (("end", "hole"),), ("GUARDED", "FREE_MOVE"), _REMOVING,
             "assembled", "pull a locating pin out of its hole and take it away", _PLAN + "rmv_loc_pin", _GUARDED_ONLY),
    VerbSpec("FLIP_OVER", ("AGAINST", "COPLANAR"), (("face", "face"),), ("GUARDED", "FREE_MOVE"), _PLACING,
             "presented", "turn a part over and place it with its side on a face", _PLAN + "flip_over", _GUARDED_ONLY),
    VerbSpec("PROV_TEMP_SUP", ("AGAINST", "COPLANAR"), (("face", "face"),), ("GUARDED", "FREE_MOVE"), _PLACING,
             "presented", "place a temporary support", _PLAN + "prov_temp_sup", _GUARDED_ONLY),
    VerbSpec("CRIP_SHT", ("AGAINST",), (("face", "face"),), ("GUARDED",), ("FORCETHR", "SPEED", "TIMEOUT", "DWELL"),
             "presented", "lay a sheet on a face and crimp it down with a force", _PLAN + "crip_sht"),
    VerbSpec("RMV_TEMP_SUP", ("AGAINST", "COPLANAR"), (("face", "face"),), ("GUARDED", "FREE_MOVE"), _REMOVING,
             "assembled", "take a temporary support away", _PLAN + "rmv_temp_sup", _GUARDED_ONLY,
             placed_by="PROV_TEMP_SUP"),
    VerbSpec("WELD_SOLD", ("AGAINST", "COPLANAR"), (("face", "face"),), ("GUARDED", "FREE_MOVE"), ("FORCETHR", "SPEED", "TIMEOUT", "DWELL"),
             "presented", "hold a part in place on a face while it is welded or soldered", _PLAN + "weld_sold"),
):
    register(_spec)

# Force-control strategies a mating may ask for (STRATEGY.EQ. NAME); AUTO lets
# the command line or the executor choose. Kept equal to runtime.control's
# registry by tests/test_vocabulary_control.py.
STRATEGIES = ("AUTO", "THESIS", "ADMITTANCE", "WRIST")
