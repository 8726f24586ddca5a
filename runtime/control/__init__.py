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


def get_strategy(name: str):
    """A fresh strategy object by registry name ("auto" = the default)."""
    key = DEFAULT_STRATEGY if name == "auto" else name
    try:
        return STRATEGIES[key]()
    except KeyError:
        raise KeyError(f"unknown mating strategy {name!r}; "
                       f"known: {', '.join(sorted(STRATEGIES))}") from None


__all__ = ["STRATEGIES", "DEFAULT_STRATEGY", "get_strategy", "MatingIO", "StaleSensorError",
           "InsertParams", "MatingResult", "CycleSample", "FAILURES", "PHASES",
           "ThesisInsert", "AdmittanceInsert", "WristInsert"]
