"""Force-controlled mating strategies, selectable by name.

    from runtime.control import get_strategy
    result = get_strategy("thesis").run(io, insert_params, hook)

A strategy has a ``name`` and ``run(io, params, hook=None) -> MatingResult``;
``io`` is a MatingIO (io.py), ``params`` carries the plan Insert's fields
(params.py), ``hook`` gets a CycleSample every control cycle.
"""
from __future__ import annotations

from .admittance import AdmittanceInsert
from .io import MatingIO, StaleSensorError
from .params import InsertParams
from .result import FAILURES, PHASES, CycleSample, MatingResult
from .thesis import ThesisInsert
from .wrist import WristInsert

STRATEGIES = {
    "thesis": ThesisInsert,          # §5.3.3, Fig 5.5/5.6, Appendix G
    "admittance": AdmittanceInsert,  # compliant insertion, tilt alignment, search
    "wrist": WristInsert,            # a six-joint arm with a noisy flange sensor (the UR5e)
}

# What a plan's strategy "auto" means.
DEFAULT_STRATEGY = "admittance"


def resolve(name: str, cell_default: str = "", pins: int = 1) -> str:
    """The registry name an insertion runs: its own STRATEGY, else ("auto") the cell model's
    [defaults] strategy, else DEFAULT_STRATEGY; a pin pattern (pins > 1) runs the cell's only
    when it turns about the hole's axis (PIN_PATTERNS), else DEFAULT_STRATEGY (the yaw rule)."""
    key = (name or "auto").lower()
    if key != "auto":
        return key
    key = (cell_default or DEFAULT_STRATEGY).lower()
    if pins > 1 and not getattr(STRATEGIES.get(key), "PIN_PATTERNS", True):
        return DEFAULT_STRATEGY
    return key


def cannot_run(name: str, robot) -> str | None:
    """Why this arm cannot run the strategy (a sentence), or None when it can."""
    need = getattr(STRATEGIES.get(name.lower()), "MIN_JOINTS", 0)
    if robot.joint_count >= need:
        return None
    return (f"the {name.lower()} strategy turns the part about both axes of the hole, which takes "
            f"{need} joints: the {robot.name} has {robot.joint_count}, so one of those turns is out of "
            f"its reach (a 5-joint SIR-1 cannot turn the hand about its x axis)")


def get_strategy(name: str):
    """A fresh strategy object by registry name ("auto" = the default)."""
    key = DEFAULT_STRATEGY if name == "auto" else name
    try:
        return STRATEGIES[key]()
    except KeyError:
        raise KeyError(f"unknown mating strategy {name!r}; "
                       f"known: {', '.join(sorted(STRATEGIES))}") from None


__all__ = ["STRATEGIES", "DEFAULT_STRATEGY", "get_strategy", "resolve", "cannot_run", "MatingIO", "StaleSensorError",
           "InsertParams", "MatingResult", "CycleSample", "FAILURES", "PHASES",
           "ThesisInsert", "AdmittanceInsert", "WristInsert"]
