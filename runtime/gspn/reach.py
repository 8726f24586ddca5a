"""Reachability of a GSPN under its firing rule, and what it says about the net.

The firing rule: in a marking where an immediate transition is enabled, only
the immediate transitions of the highest enabled priority may fire (the
marking is *vanishing*: no time is spent in it); otherwise the enabled timed
transitions race (a *tangible* marking).

* `explore` — every reachable marking with the first firing sequence that
  reaches it (breadth first, so the shortest), the dead markings, and, where
  the net is not bounded by its P-invariants, Karp–Miller's acceleration: a
  marking that strictly covers one of its ancestors puts ω in the places that
  grew (the coverability graph), and the firing sequence is kept as evidence.
  With priorities the ω is a warning, not a proof: covering an ancestor does
  not always let the same sequence fire again when a higher-priority
  transition becomes enabled on the way.
* `properties` — boundedness, deadlock freedom (with the intended terminal
  markings of a single-product run told apart), liveness (every transition
  fires again from every reachable marking: each bottom strongly connected
  component contains all transitions), reversibility.
* `tangible_graph` — the tangible reachability graph with the vanishing
  markings eliminated on the fly: rates of timed transitions times the
  probabilities of the immediate choices (weights among the enabled ones of
  the top priority) that lead to each tangible marking.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

OMEGA = math.inf


class StateSpaceTooLarge(RuntimeError):
    pass


class TimelessTrap(RuntimeError):
    """A cycle of vanishing markings: immediate transitions fire forever, time stops."""


class Firing:
    """The firing rule of a net, on markings as tuples."""

    def __init__(self, net):
        self.net = net
        self.pre, self.post = net.arcs()
        self.timed = [t.timed for t in net.transitions]
        self.prio = [t.priority if not t.timed else 0 for t in net.transitions]
        self.weight = [t.weight for t in net.transitions]
        self.consumers = [[] for _ in net.places]
        self.sourceless = []                     # transitions with no input place: always enabled
        for j, pre in enumerate(self.pre):
            if not pre:
                self.sourceless.append(j)
            for i, _ in pre:
                self.consumers[i].append(j)

    def enabled(self, m) -> list[int]:
        """The transitions that may fire in m, priorities applied."""
        cand = set(self.sourceless)
        for i, v in enumerate(m):
            if v:
                cand.update(self.consumers[i])
        pre = self.pre
        en = sorted(j for j in cand if all(m[i] >= k for i, k in pre[j]))
        imm = [j for j in en if not self.timed[j]]
        if imm:
            top = max(self.prio[j] for j in imm)
            return [j for j in imm if self.prio[j] == top]
        return en

    def fire(self, m, j):
        m = list(m)
        for i, k in self.pre[j]:
            m[i] -= k
        for i, k in self.post[j]:
            m[i] += k
        return tuple(m)

    def vanishing(self, en) -> bool:
        return bool(en) and not self.timed[en[0]]


@dataclass
class Exploration:
    markings: list                     # index -> marking
    index: dict                        # marking -> index
    parent: list                       # index -> (parent index, transition index) or None
    edges: list                        # (from, to, transition)
    dead: list                         # indices of dead markings
    unbounded: dict = field(default_factory=dict)   # place name -> index of the marking where it became ω
    structurally_bounded: bool = True

    def sequence(self, net, i) -> list[str]:
        out = []
        while self.parent[i] is not None:
            i, j = self.parent[i]
            out.append(net.transitions[j].name)
        return out[::-1]


def explore(net, limit: int = 200_000, structurally_bounded: bool | None = None) -> Exploration:
    if structurally_bounded is None:
        from runtime.gspn.invariants import p_invariants
        inv, complete = p_invariants(net)
        covered = {p for y in inv for p in y}
        structurally_bounded = complete and covered >= set(net.place_names)
    f = Firing(net)
    m0 = net.initial_marking()
    ex = Exploration([m0], {m0: 0}, [None], [], [], {}, structurally_bounded)
    queue = deque([0])
    while queue:
        i = queue.popleft()
        m = ex.markings[i]
        en = f.enabled(m)
        if not en:
            ex.dead.append(i)
        for j in en:
            m2 = f.fire(m, j)
            if not structurally_bounded:
                m2 = _accelerate(ex, i, m2, net, j)
            k = ex.index.get(m2)
            if k is None:
                k = len(ex.markings)
                if k >= limit:
                    raise StateSpaceTooLarge(f"more than {limit} reachable markings")
                ex.markings.append(m2)
                ex.index[m2] = k
                ex.parent.append((i, j))
                queue.append(k)
                for p, v in zip(net.place_names, m2):
                    if v == OMEGA and p not in ex.unbounded:
                        ex.unbounded[p] = k
            ex.edges.append((i, k, j))
    return ex


def _accelerate(ex, i, m2, net, j):
    """Karp–Miller: ω where m2 strictly covers an ancestor on its path (m2's parent is i)."""
    a = i
    cand = m2
    while a is not None:
        anc = ex.markings[a]
        if all(x >= y for x, y in zip(cand, anc)) and cand != anc:
            cand = tuple(OMEGA if x > y else x for x, y in zip(cand, anc))
        par = ex.parent[a]
        a = par[0] if par is not None else None
    return cand


@dataclass
class Properties:
    markings: int
    tangible: int
    vanishing: int
    bounded: bool
    bounds: dict                       # place -> largest token count reached (inf = ω)
    safe: bool
    deadlocks: list                    # [{"marking": str, "sequence": [...]}]
    terminal: list                     # dead markings that are an intended terminal marking
    live: bool
    dead_transitions: list             # never fire at all
    not_live: list                     # fire, but not from every reachable marking
    reversible: bool
    unbounded: list                    # [{"place", "marking", "sequence"}]

    def to_dict(self) -> dict:
        return {k: (v if not isinstance(v, dict) else {p: (None if b == OMEGA else b) for p, b in v.items()})
                for k, v in self.__dict__.items()}


def properties(net, ex: Exploration | None = None) -> Properties:
    ex = ex or explore(net)
    f = Firing(net)
    n = len(ex.markings)
    arr = np.asarray(ex.markings, dtype=float)
    bounds = {p: float(arr[:, i].max()) for i, p in enumerate(net.place_names)}
    bounds = {p: (OMEGA if v == OMEGA else int(v)) for p, v in bounds.items()}
    vanishing = sum(1 for m in ex.markings if f.vanishing(f.enabled(m)))
    terminal_ms = {name: net.marking(tok) for name, tok in net.terminal.items()}
    deadlocks, terminal = [], []
    for i in ex.dead:
        m = ex.markings[i]
        hit = [name for name, tm in terminal_ms.items() if tm == m]
        rec = {"marking": net.show_marking(m), "sequence": ex.sequence(net, i)}
        if hit:
            terminal.append({"name": hit[0], **rec})
        else:
            deadlocks.append(rec)
    # liveness from the bottom strongly connected components of the graph
    fired = set()
    if ex.edges:
        src, dst, lab = (np.asarray(v) for v in zip(*ex.edges))
        g = csr_matrix((np.ones(len(src)), (src, dst)), shape=(n, n))
        ncomp, comp = connected_components(g, directed=True, connection="strong")
        leaves = np.ones(ncomp, dtype=bool)
        leaves[np.unique(comp[src[comp[src] != comp[dst]]])] = False
        fired = set(lab.tolist())
        per_bottom = [set(lab[(comp[src] == c) & (comp[dst] == c)].tolist()) for c in np.flatnonzero(leaves)]
    else:
        ncomp, per_bottom, leaves = n, [set()], np.ones(n, dtype=bool)
    everyone = set(range(len(net.transitions)))
    live_everywhere = set.intersection(*per_bottom) if per_bottom else set()
    names = [t.name for t in net.transitions]
    dead_t = sorted(names[j] for j in everyone - fired)
    not_live = sorted(names[j] for j in (fired - live_everywhere))
    reversible = ncomp == 1 or (int(leaves.sum()) == 1 and bool(ex.edges) and comp[0] == np.flatnonzero(leaves)[0])
    unb = [{"place": p, "marking": net.show_marking(ex.markings[k]), "sequence": ex.sequence(net, k)}
           for p, k in ex.unbounded.items()]
    return Properties(n, n - vanishing, vanishing, not ex.unbounded, bounds,
                      all(v <= 1 for v in bounds.values()), deadlocks, terminal,
                      not ex.unbounded and not ex.dead and not dead_t and not not_live,
                      dead_t, not_live, bool(reversible), unb)


@dataclass
class TangibleGraph:
    markings: list                     # tangible markings
    rows: list
    cols: list
    rates: list
    enabled: list                      # per tangible marking: [(transition index, rate)]
    initial: dict                      # tangible index -> probability at time 0


def tangible_graph(net, limit: int = 500_000) -> TangibleGraph:
    f = Firing(net)
    index: dict = {}                  # marking -> its tangible index
    markings: list = []
    queue: deque[int] = deque()
    memo: dict = {}

    def closure(m, stack=()):
        """Tangible markings reached from m through immediate firings, with their probabilities."""
        got = memo.get(m)
        if got is not None:
            return got
        en = f.enabled(m)
        if not f.vanishing(en):
            return {m: 1.0}
        if m in stack:
            raise TimelessTrap(f"immediate transitions cycle without end from {net.show_marking(m)}")
        total = sum(f.weight[j] for j in en)
        out: dict = {}
        for j in en:
            p = f.weight[j] / total
            if p == 0:
                continue
            for mt, q in closure(f.fire(m, j), stack + (m,)).items():
                out[mt] = out.get(mt, 0.0) + p * q
        memo[m] = out
        return out

    def idx(m):
        k = index.get(m)
        if k is None:
            k = len(markings)
            if k >= limit:
                raise StateSpaceTooLarge(f"more than {limit} tangible markings")
            index[m] = k
            markings.append(m)
            queue.append(k)
        return k

    initial = {idx(mt): p for mt, p in closure(net.initial_marking()).items()}
    rows, cols, rates = [], [], []
    enabled: list[list[tuple[int, float]] | None] = []
    while queue:
        i = queue.popleft()
        m = markings[i]
        en = f.enabled(m)
        here = []
        for j in en:
            r = net.transitions[j].rate
            here.append((j, r))
            for mt, p in closure(f.fire(m, j)).items():
                k = idx(mt)
                if k != i:
                    rows.append(i)
                    cols.append(k)
                    rates.append(r * p)
        while len(enabled) <= i:
            enabled.append(None)
        enabled[i] = here
    return TangibleGraph(markings, rows, cols, rates, enabled, initial)
