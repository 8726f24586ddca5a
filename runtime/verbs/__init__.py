"""The fastening verbs' execution, one module each, called by the executor for their primitives.

* `screw`      — SCREW: wrist-roll strokes with an axial feed, to TORQTHR in the depth window;
* `force_fit`  — FORCE_FIT: a guarded press to the shoulder, stopped at FORCETHR;
* `peg_retain` — PEG_RETAIN: a press until the snap (the force drops), then a pull check;
* `push_twist` — PUSH_TWIST: push to the slot depth, twist to the stop, let the spring lock it, a pull check.

They run on a cell that has `fastening_io()` (the simulator, with its contact models,
runtime/sim/contacts/mount.py). `run()` returns False for a primitive that is not theirs;
the guarded contact move before a fastening primitive couples the part to its model first.
"""
from __future__ import annotations

import importlib

from runtime import plan as P

_PRESSES = {"press_fit": "force_fit", "retain": "peg_retain", "seat": "push_twist"}


def fastening_kind(prim) -> str | None:
    """The fastening verb a primitive belongs to (screw | force_fit | peg_retain | push_twist), or None."""
    if type(prim) is P.Screw:
        return "screw"
    if type(prim) is P.Twist:
        return "push_twist"
    if type(prim) is P.Press:
        return _PRESSES.get(prim.why)
    return None


def run(ex, prim, r, nxt) -> bool:
    """Execute `prim` if it is a fastening verb's (True), else leave it to the executor (False)."""
    if not hasattr(ex.cell, "fastening_io"):
        return False                          # the backend refuses them in its preflight
    from runtime.verbs import common
    next_kind = fastening_kind(nxt)
    if type(prim) is P.MoveGuarded and prim.why == "contact" and next_kind:
        common.start(ex, next_kind, getattr(nxt, "hole_side", None))
        return False                          # the contact itself is the executor's guarded move
    kind = fastening_kind(prim)
    if kind is None:
        return False
    module = importlib.import_module(f"runtime.verbs.{kind}")
    if kind == "push_twist":
        (module.twist if type(prim) is P.Twist else module.seat)(ex, prim, r)
    else:
        module.run(ex, prim, r)
    return True
