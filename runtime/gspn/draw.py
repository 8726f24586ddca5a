"""A picture of the net, with matplotlib only (no Graphviz: its `dot` binary is
not on a fresh machine of this project, and a system package cannot be assumed).

Layered by hand, as the thesis would draw it: one column per task of the
program (its subnet, in program order), the flow of a task from top to bottom
by its distance from the task's scheduler place, alternatives (OBJFAIL,
MATFAIL) side by side in their layer; the shared resources (arm, belt, vision)
in a row above, their arcs drawn light.  Transitions in the thesis's notation
(§6): immediate — a bold bar; deterministic — a cross-hatched box; exponential
— an empty box; a measured law (Erlang phases in the CTMC) — a dotted box.
"""
from __future__ import annotations

from collections import defaultdict, deque

from runtime.gspn.net import Deterministic, Exponential

COL_W = 5.2        # inches per task column
ROW_H = 0.52       # inches per layer


def layout(net) -> dict:
    """node name -> (x, y) in inches."""
    groups = defaultdict(list)
    for p in net.places:
        groups[p.group].append(p.name)
    for t in net.transitions:
        groups[t.group].append(t.name)
    tasks = [g for g in groups if g.startswith("task:")]
    succ = defaultdict(list)
    for t in net.transitions:
        for p in t.inputs:
            succ[p].append(t.name)
        for p in t.outputs:
            succ[t.name].append(p)
    pos = {}
    for c, g in enumerate(tasks):
        members = groups[g]
        inside = set(members)
        start = next(n for n in members if n.startswith("SCHED_"))
        # longest path from the scheduler place, arcs back to a SCHED place left out (the reschedulings)
        depth = {start: 0}
        order = _topological(start, succ, inside)
        for n in order:
            for m in succ[n]:
                if m in inside and not m.startswith("SCHED_"):
                    depth[m] = max(depth.get(m, 0), depth[n] + 1)
        for n in members:
            depth.setdefault(n, max(depth.values()) + 1)
        used: defaultdict[tuple, int] = defaultdict(int)   # (depth, lane) -> nodes placed there
        for n in members:
            lane = _lane(n)
            key = (depth[n], lane)
            pos[n] = (c * COL_W + 1.4 + lane * 1.3 + used[key] * 1.1, -(depth[n] + 2) * ROW_H)
            used[key] += 1
    res = groups.get("resource", [])
    width = max(len(tasks), 1) * COL_W
    for i, n in enumerate(res):
        pos[n] = ((i + 0.5) * width / max(len(res), 1), 0.0)
    for i, n in enumerate(groups.get("station", [])):
        pos[n] = (width + 0.6, -(2 + i * 2) * ROW_H)
    return pos


def draw(net, path: str, title: str = "") -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, FancyArrowPatch, Rectangle

    pos = layout(net)
    xs = [x for x, _ in pos.values()]
    ys = [y for _, y in pos.values()]
    w, h = max(xs) - min(xs) + 2.0, max(ys) - min(ys) + 1.6
    fig = plt.figure(figsize=(w, h))
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(min(xs) - 1.0, max(xs) + 1.0)
    ax.set_ylim(min(ys) - 0.8, max(ys) + 0.8)
    ax.set_aspect("equal")
    ax.axis("off")
    resources = {p.name for p in net.places if p.group == "resource"}
    group = {n.name: n.group for n in list(net.places) + list(net.transitions)}
    r = 0.13
    for t in net.transitions:
        for a, b in [(p, t.name) for p in t.inputs] + [(t.name, p) for p in t.outputs]:
            light = a in resources or b in resources
            (x0, y0), (x1, y1) = pos[a], pos[b]
            back = y1 > y0 + 1e-9 and not light
            between = not light and group[a] != group[b]
            color = "#cccccc" if light else ("#3060c0" if between else "#333333")
            ax.add_patch(FancyArrowPatch((x0, y0), (x1, y1), arrowstyle="-|>", mutation_scale=7,
                                         lw=0.4 if light else 0.8, color=color,
                                         connectionstyle="arc3,rad=-0.35" if back else "arc3,rad=0",
                                         shrinkA=6, shrinkB=6, zorder=1))
    for p in net.places:
        x, y = pos[p.name]
        ax.add_patch(Circle((x, y), r, fc="white", ec="black", lw=1, zorder=3))
        if p.tokens:
            ax.text(x, y, "•" if p.tokens == 1 else str(p.tokens), ha="center", va="center", fontsize=8, zorder=4)
        ax.text(x + r + 0.04, y, _short(p.name), ha="left", va="center", fontsize=5.5, zorder=4)
    for t in net.transitions:
        x, y = pos[t.name]
        if not t.timed:
            ax.add_patch(Rectangle((x - 0.16, y - 0.03), 0.32, 0.06, fc="black", ec="black", zorder=3))
        else:
            hatch = "xxxx" if isinstance(t.dist, Deterministic) else ("" if isinstance(t.dist, Exponential) else "....")
            ax.add_patch(Rectangle((x - 0.16, y - 0.08), 0.32, 0.16, fc="white", ec="black", lw=1, hatch=hatch, zorder=3))
        ax.text(x + 0.2, y, _short(t.name), ha="left", va="center", fontsize=5.5, style="italic", zorder=4)
    for g in dict.fromkeys(p.group for p in net.places):
        if g.startswith("task:"):
            first = next(p.name for p in net.places if p.group == g and p.name.startswith("SCHED_"))
            x, y = pos[first]
            ax.text(x - 0.4, y + 0.3, f"line {g[5:]}", fontsize=8, weight="bold")
    ax.text(min(xs) - 0.8, max(ys) + 0.55, title or net.name, fontsize=9, weight="bold")
    ax.text(min(xs) - 0.8, min(ys) - 0.6, "bar: immediate   hatched box: deterministic   empty box: exponential   "
            "dotted box: measured law (Erlang phases)   grey: arcs of the shared resources   blue: to the next task", fontsize=6)
    fig.savefig(path, dpi=90)
    plt.close(fig)


PRESENTATION = ("REQ", "feed", "ONBELT_L", "convey", "ATEND", "sense", "LOCATING", "locate", "GNT")
FAILURE = ("objfail", "OBJFAIL", "resched", "mate_slow", "TOUT", "mate_bad", "FAILING", "fail_", "MATFAIL",
           "put_away", "ONBELT_OUT", "carry_off")


def _lane(name: str) -> int:
    """-1: the object presentation system's part of a task, +1: failures and put-away, 0: the arm's flow."""
    if name.startswith(PRESENTATION):
        return -1
    if name.startswith(FAILURE):
        return 1
    return 0


def _topological(start, succ, inside) -> list:
    """Nodes reachable from start inside the group, in an order where each comes after its predecessors
    (arcs into SCHED places, the cycles of rescheduling, left out)."""
    indeg: defaultdict[str, int] = defaultdict(int)
    seen, q = {start}, deque([start])
    while q:
        n = q.popleft()
        for m in succ[n]:
            if m in inside and not m.startswith("SCHED_"):
                indeg[m] += 1
                if m not in seen:
                    seen.add(m)
                    q.append(m)
    out, q = [], deque([start])
    while q:
        n = q.popleft()
        out.append(n)
        for m in succ[n]:
            if m in inside and not m.startswith("SCHED_"):
                indeg[m] -= 1
                if indeg[m] == 0:
                    q.append(m)
    return out


def _short(name: str) -> str:
    """A task's own nodes without the _L<line> suffix (the column says which task)."""
    head, _, tail = name.rpartition("_L")
    return head if head and tail.isdigit() else name
