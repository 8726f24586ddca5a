"""A generalized stochastic Petri net: places, immediate and timed transitions, arcs.

Timed transitions carry a firing-time distribution: exponential (a GSPN
transition proper), deterministic (TOUT: the net is then a DSPN) or fitted to
measured times (mean and coefficient of variation).  `runtime.gspn.phases`
turns the non-exponential ones into Erlang-k chains so that the net becomes a
GSPN again, isomorphic to a CTMC.

Every place and transition carries `cite`: the sentence of the thesis (or of
the design) it stands for.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

IMMEDIATE, TIMED = "immediate", "timed"


# ---------------------------------------------------------------- distributions
@dataclass(frozen=True)
class Exponential:
    mean: float

    @property
    def cv(self) -> float:
        return 1.0

    def sample(self, rng: np.random.Generator) -> float:
        return float(rng.exponential(self.mean))

    def describe(self) -> str:
        return f"exponential, mean {self.mean:.4g} s"


@dataclass(frozen=True)
class Deterministic:
    mean: float

    @property
    def cv(self) -> float:
        return 0.0

    def sample(self, rng: np.random.Generator) -> float:
        return self.mean

    def describe(self) -> str:
        return f"deterministic {self.mean:.4g} s"


@dataclass(frozen=True)
class Erlang:
    """k exponential phases of mean mean/k each in series (what the CTMC sees)."""
    mean: float
    k: int

    @property
    def cv(self) -> float:
        return 1.0 / math.sqrt(self.k)

    def sample(self, rng: np.random.Generator) -> float:
        return float(rng.gamma(self.k, self.mean / self.k))

    def describe(self) -> str:
        return f"Erlang-{self.k}, mean {self.mean:.4g} s"


@dataclass(frozen=True)
class Fitted:
    """Measured times: mean and CV, a lognormal family for sampling; with the
    measured samples themselves when they were available (then resampled)."""
    mean: float
    cv: float
    samples: tuple = ()

    def sample(self, rng: np.random.Generator) -> float:
        if self.samples:
            return float(self.samples[rng.integers(len(self.samples))])
        if self.cv <= 0:
            return self.mean
        s2 = math.log(1.0 + self.cv ** 2)
        return float(rng.lognormal(math.log(self.mean) - s2 / 2, math.sqrt(s2)))

    def describe(self) -> str:
        kind = f"empirical ({len(self.samples)} samples)" if self.samples else "lognormal"
        return f"{kind}, mean {self.mean:.4g} s, CV {self.cv:.3g}"


Distribution = Exponential | Deterministic | Erlang | Fitted


def phase_count(dist, k_deterministic: int, k_max: int = 100) -> int:
    """Erlang phases that match the distribution's CV (1/CV² rounded, at most k_max: CV 0.1), k_deterministic
    for CV = 0.

    A CV above 1 cannot be matched by an Erlang: one phase (the exponential) is used."""
    if isinstance(dist, Exponential):
        return 1
    if isinstance(dist, Erlang):
        return dist.k
    if dist.cv <= 1e-9:
        return k_deterministic
    return int(min(k_max, max(1, round(1.0 / dist.cv ** 2))))


# ---------------------------------------------------------------- the net
@dataclass
class Place:
    name: str
    tokens: int = 0
    cite: str = ""
    group: str = ""           # "task:<line>", "station", "resource"
    holds: str = ""           # a phase place: the transition whose firing under way it holds


@dataclass
class Transition:
    name: str
    kind: str                 # IMMEDIATE | TIMED
    inputs: dict = field(default_factory=dict)    # place name -> multiplicity
    outputs: dict = field(default_factory=dict)
    dist: Distribution | None = None   # timed: a distribution above
    weight: float = 1.0       # immediate: relative probability among the enabled ones
    priority: int = 1         # immediate: higher fires first; timed transitions have 0
    cite: str = ""
    group: str = ""
    param: str = ""           # the parameter (runtime.gspn.params) that gives its time or weight
    of: str = ""              # a phase of an expanded transition: the original's name

    @property
    def timed(self) -> bool:
        return self.kind == TIMED

    @property
    def rate(self) -> float:
        if self.dist is None:
            raise ValueError(f"{self.name} is immediate: it has no rate")
        return 1.0 / self.dist.mean


class NetError(ValueError):
    pass


@dataclass
class Net:
    name: str
    places: list = field(default_factory=list)
    transitions: list = field(default_factory=list)
    terminal: dict = field(default_factory=dict)      # name -> {place: tokens}: intended end markings

    def place(self, name, tokens=0, cite="", group="", holds="") -> str:
        if any(p.name == name for p in self.places):
            raise NetError(f"place {name} defined twice")
        self.places.append(Place(name, tokens, cite, group, holds))
        return name

    def immediate(self, name, inputs, outputs, weight=1.0, priority=1, cite="", group="", param="") -> Transition:
        return self._add(Transition(name, IMMEDIATE, dict(inputs), dict(outputs), None, weight, priority, cite,
                                    group, param))

    def timed(self, name, inputs, outputs, dist, cite="", group="", param="") -> Transition:
        if dist.mean <= 0:
            raise NetError(f"{name}: a timed transition needs a mean time > 0 (got {dist.mean:g})")
        return self._add(Transition(name, TIMED, dict(inputs), dict(outputs), dist, 1.0, 0, cite, group, param))

    def _add(self, t: Transition) -> Transition:
        names = {p.name for p in self.places}
        for p in list(t.inputs) + list(t.outputs):
            if p not in names:
                raise NetError(f"{t.name}: unknown place {p}")
        if any(u.name == t.name for u in self.transitions):
            raise NetError(f"transition {t.name} defined twice")
        self.transitions.append(t)
        return t

    # -- indexed views, for the analyses
    @property
    def place_names(self) -> list[str]:
        return [p.name for p in self.places]

    def initial_marking(self) -> tuple:
        return tuple(p.tokens for p in self.places)

    def marking(self, tokens: dict) -> tuple:
        idx = self.place_index()
        m = [0] * len(self.places)
        for k, v in tokens.items():
            m[idx[k]] = v
        return tuple(m)

    def place_index(self) -> dict:
        return {p.name: i for i, p in enumerate(self.places)}

    def transition(self, name: str) -> Transition:
        for t in self.transitions:
            if t.name == name:
                return t
        raise KeyError(name)

    def arcs(self) -> tuple[list, list]:
        """Per transition, ((place index, multiplicity), ...) of its inputs and of its outputs."""
        idx = self.place_index()
        pre = [tuple((idx[p], m) for p, m in t.inputs.items()) for t in self.transitions]
        post = [tuple((idx[p], m) for p, m in t.outputs.items()) for t in self.transitions]
        return pre, post

    def incidence(self) -> np.ndarray:
        """C[p, t] = tokens t puts into p minus tokens it takes (places × transitions)."""
        c = np.zeros((len(self.places), len(self.transitions)), dtype=np.int64)
        pre, post = self.arcs()
        for j in range(len(self.transitions)):
            for i, m in pre[j]:
                c[i, j] -= m
            for i, m in post[j]:
                c[i, j] += m
        return c

    def show_marking(self, m) -> str:
        """The marked places of a marking, e.g. `ASMFREE, BELT_FREE×2` (ω for unbounded)."""
        out = []
        for p, n in zip(self.places, m):
            if n:
                out.append(p.name if n == 1 else f"{p.name}×{'ω' if n == math.inf else n}")
        return ", ".join(out) or "(empty)"
