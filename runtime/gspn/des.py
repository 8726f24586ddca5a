"""A discrete-event simulation of a net: the token game with a clock.

Immediate transitions fire first (top priority, chosen by weight); then every
enabled timed transition holds a firing time drawn from its own distribution
when it became enabled (enabling memory, single server), and the earliest
fires.  It samples the true laws — deterministic TOUT, measured times — so it
is the reference for the Erlang-k approximation, and it shares no code with
the reachability graph or the CTMC solver, so it checks them too.

Written by hand rather than with simpy: a Petri net's simulation is this one
loop over enabled transitions; simpy's processes and events would add a layer
without doing any of it.

The figures come with a confidence interval by batch means: the run after a
warm-up is cut into equal batches of simulated time, and the batches'
throughputs give a Student-t interval.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats


@dataclass
class SimResult:
    throughput: float                 # firings per second of the counted transition
    half_width: float                 # of the confidence interval, same unit
    confidence: float
    batches: int
    firings: int                      # of the counted transition, after the warm-up
    sim_time_s: float
    mean_tokens: dict                 # place -> time-average tokens

    @property
    def rel_half_width(self) -> float:
        return self.half_width / self.throughput if self.throughput else math.inf


def simulate(net, count: str, horizon_s: float, warmup_s: float = 0.0, batches: int = 30, seed: int = 1,
             confidence: float = 0.99) -> SimResult:
    rng = np.random.default_rng(seed)
    uniform = rng.random
    pre, post = net.arcs()
    ts = net.transitions
    nt = len(ts)
    timed = [t.timed for t in ts]
    prio = [t.priority for t in ts]
    weight = [t.weight for t in ts]
    dists = [t.dist for t in ts]
    consumers: list[list[int]] = [[] for _ in net.places]
    for j in range(nt):
        for i, _ in pre[j]:
            consumers[i].append(j)
    target = next(j for j, t in enumerate(ts) if t.name == count)
    m = list(net.initial_marking())
    npl = len(m)
    area = [0.0] * npl                # ∫ m dt after the warm-up, per place
    since = [warmup_s] * npl          # when m[i] last changed (or the warm-up's end)

    def is_enabled(j):
        for i, k in pre[j]:
            if m[i] < k:
                return False
        return True

    en_imm, clock = set(), {}        # enabled immediate transitions; enabled timed ones -> firing time
    t_now = 0.0

    def enable(j):
        if timed[j]:
            if j not in clock:
                clock[j] = t_now + dists[j].sample(rng)
        else:
            en_imm.add(j)

    def disable(j):
        if timed[j]:
            clock.pop(j, None)        # disabled: its drawn time is forgotten (enabling memory)
        else:
            en_imm.discard(j)

    for j in range(nt):
        if is_enabled(j):
            enable(j)
    end = warmup_s + horizon_s
    width = horizon_s / batches
    counts = [0] * batches
    while True:
        if en_imm:
            cand = list(en_imm)
            if len(cand) > 1:
                top = max(prio[j] for j in cand)
                cand = [j for j in cand if prio[j] == top]
            if len(cand) == 1:
                j = cand[0]
            else:
                cand.sort()                              # the draw must not depend on set order
                total = sum(weight[j] for j in cand)
                u = uniform() * total
                for j in cand:
                    u -= weight[j]
                    if u <= 0:
                        break
        else:
            if not clock:
                raise RuntimeError(f"the net deadlocks at t = {t_now:.3f} s in {net.show_marking(m)}")
            j = min(clock, key=clock.__getitem__)
            if clock[j] > end:
                break
            t_now = clock.pop(j)
        changed = []
        for i, k in pre[j]:
            changed.append(i)
        for i, k in post[j]:
            changed.append(i)
        if t_now > warmup_s:
            for i in set(changed):
                area[i] += m[i] * (t_now - since[i])
                since[i] = t_now
        for i, k in pre[j]:
            m[i] -= k
        for i, k in post[j]:
            m[i] += k
        if j == target and t_now >= warmup_s:
            counts[min(int((t_now - warmup_s) / width), batches - 1)] += 1
        if not timed[j] and not is_enabled(j):
            en_imm.discard(j)
        for i in set(changed):
            for u in consumers[i]:
                if is_enabled(u):
                    enable(u)
                else:
                    disable(u)
    for i in range(npl):
        area[i] += m[i] * (end - max(since[i], warmup_s))
    per_batch = np.asarray(counts, dtype=float) / width
    mean = float(per_batch.mean())
    sd = float(per_batch.std(ddof=1))
    half = float(stats.t.ppf(0.5 + confidence / 2, batches - 1) * sd / math.sqrt(batches))
    return SimResult(mean, half, confidence, batches, int(sum(counts)), horizon_s,
                     {p.name: float(a / horizon_s) for p, a in zip(net.places, area)})
