"""The CTMC of a GSPN (all timed transitions exponential), its steady state and
the station's figures: throughput, cycle time, utilisations, parts waiting."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix, diags
from scipy.sparse.linalg import spsolve

from runtime.gspn.net import Exponential
from runtime.gspn.phases import last_phase, phase_owner
from runtime.gspn.reach import tangible_graph


class NoSteadyState(RuntimeError):
    pass


@dataclass
class Solution:
    states: int
    pi: np.ndarray
    throughput: dict                  # original timed transition -> firings per second
    mean_tokens: dict                 # original place -> time-average tokens (a firing under way counts as its inputs)
    p_marked: dict                    # original place -> probability of at least one token


def solve(net) -> Solution:
    for t in net.transitions:
        if t.timed and not isinstance(t.dist, Exponential):
            raise ValueError(f"{t.name} is not exponential: expand the net into Erlang phases first")
    g = tangible_graph(net)
    n = len(g.markings)
    stuck = [i for i, en in enumerate(g.enabled) if not en]
    if stuck:
        raise NoSteadyState(f"dead marking {net.show_marking(g.markings[stuck[0]])}: the net deadlocks")
    q = csr_matrix((g.rates, (g.rows, g.cols)), shape=(n, n))
    q = q - diags(np.asarray(q.sum(axis=1)).ravel())
    a = q.T.tolil()
    a[n - 1, :] = np.ones(n)
    b = np.zeros(n)
    b[n - 1] = 1.0
    pi = spsolve(a.tocsc(), b) if n > 1 else np.ones(1)
    if not np.all(np.isfinite(pi)) or pi.min() < -1e-8:
        raise NoSteadyState("the CTMC has no unique steady state (more than one recurrent class)")
    pi = np.clip(pi, 0.0, None)
    pi /= pi.sum()
    # throughput of each timed transition: Σ π(m)·rate over the markings that enable it;
    # a phase chain's throughput is that of its last phase
    thr: dict = {}
    last = [last_phase(t) for t in net.transitions]
    for i, en in enumerate(g.enabled):
        for j, r in en:
            t = net.transitions[j]
            name = t.of or t.name
            if not last[j]:
                continue
            thr[name] = thr.get(name, 0.0) + pi[i] * r
    marks = np.asarray(g.markings, dtype=float)
    per_place = pi @ marks
    names = net.place_names
    owners = phase_owner(net)
    mean_tokens = {p: float(v) for p, v in zip(names, per_place) if p not in owners}
    marked = {p: float(pi @ (marks[:, i] > 0)) for i, p in enumerate(names) if p not in owners}
    held: dict[str, np.ndarray] = {}
    for i, p in enumerate(names):
        for q_, mult in owners.get(p, {}).items():
            mean_tokens[q_] += mult * float(per_place[i])
            held.setdefault(q_, np.zeros(n))
            held[q_] += marks[:, i]
    for q_, extra in held.items():
        col = marks[:, names.index(q_)] + extra
        marked[q_] = float(pi @ (col > 0))
    return Solution(n, pi, thr, mean_tokens, marked)

