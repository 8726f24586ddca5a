"""Figures of a run: the forces of each mating (thesis Fig 5.8–5.12) and bench results.

A mating figure has three panels, like the thesis's two kinds of result (§5.4.2):

* Fx, Fy, Fz against time (Fig 5.8/5.9, forces),
* Mx, My against time (the same figures' moments),
* Fz against the insertion depth (Fig 5.10–5.12), where a wedge shows as the
  force falling while the depth goes back: "the peg is pulled in the Z+
  direction until Fz becomes small enough".

The time axis starts at the first control cycle of the instruction (the
guarded approach before the insertion), as the thesis's starts just before
contact. The algorithm's phases are shaded spans on both time panels, named
in a legend; on the Fz-depth panel the cycles spent correcting (lateral,
angular, wedge recovery, search) are marked points, coloured as their phase.

Forces are plotted as the trace has them (the sensor's readings, Fz < 0 when
the peg pushes down, as in the thesis's figures).

matplotlib is used through its Agg canvas only: no display, no pyplot state.
"""
from __future__ import annotations

import gzip
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

FORCES = ("Fx", "Fy", "Fz")
MOMENTS = ("Mx", "My")
SERIES = FORCES + MOMENTS                 # the five the thesis plots (Mz is not in its figures)
CORRECTIONS = ("lateral_correction", "angular_correction", "wedge_recovery", "search")
# a shape each, so corrections made at the same depth stay visible on top of each other
CORRECTION_MARKERS = {"lateral_correction": "s", "angular_correction": "^", "wedge_recovery": "o", "search": "D"}

# Phase colours: moving phases pale, corrections saturated, so corrections stand out.
PHASE_COLOURS = {
    "contact": "#d9d9d9",
    "approach": "#bdbdbd",
    "guarded_descent": "#c6dbef",
    "compliant_insertion": "#c7e9c0",
    "lateral_correction": "#fd8d3c",
    "angular_correction": "#9e9ac8",
    "wedge_recovery": "#e31a1c",
    "search": "#fed976",
    "press": "#c6dbef",
    "pull": "#fdd0a2",
    "hold": "#dadaeb",
    "done": "#ffffff",
}
_SPARE_COLOURS = ("#a1d99b", "#fcbba1", "#bcbddc", "#9ecae1", "#fdae6b", "#d4b9da")
SERIES_COLOURS = {"Fx": "tab:blue", "Fy": "tab:orange", "Fz": "tab:green", "Mx": "tab:red", "My": "tab:purple"}


class TraceError(Exception):
    """The file is not a trace, or holds nothing to plot."""


@dataclass
class Mating:
    """The control cycles of one instruction: what a figure is drawn from."""
    line: int
    source: str = ""
    strategy: str = ""
    t0: float = 0.0                       # cell time of the first cycle (s)
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))          # s from t0
    wrench: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))  # Fx Fy Fz N, Mx My Mz N·m
    depth: np.ndarray = field(default_factory=lambda: np.zeros(0))      # mm, NaN outside INSERT
    phases: list = field(default_factory=list)
    prims: list = field(default_factory=list)
    result: dict | None = None            # the instruction's `result` record

    @property
    def is_insertion(self) -> bool:
        return "INSERT" in self.prims

    def spans(self) -> list[tuple[str, float, float]]:
        """(phase, t_start, t_end) of each run of consecutive cycles in one phase; a span
        ends where the next begins, the last one cycle after its last sample."""
        out = []
        n = len(self.phases)
        if n == 0:
            return out
        dt = float(np.median(np.diff(self.t))) if n > 1 else 0.0
        start = 0
        for i in range(1, n + 1):
            if i == n or self.phases[i] != self.phases[start]:
                end = float(self.t[i]) if i < n else float(self.t[-1]) + dt
                out.append((self.phases[start], float(self.t[start]), end))
                start = i
        return out

    def title(self) -> str:
        head = f"line {self.line}"
        if self.source:
            head += f": {self.source}"
        r = self.result or {}
        bits = []
        if self.strategy:
            bits.append(self.strategy)
        if r:
            state = r.get("robstate", "")
            if r.get("failure"):
                state += f" ({r['failure']})"
            bits.append(state)
            if r.get("depth_mm") is not None:
                bits.append(f"depth {r['depth_mm']:.2f} mm")
            corr = ", ".join(f"{k} {v}" for k, v in (r.get("corrections") or {}).items() if v)
            if corr:
                bits.append(f"corrections: {corr}")
        return head + ("\n" + " — ".join(bits) if bits else "")


# ------------------------------------------------------------------ reading
def load_trace(path: str | Path) -> list[dict]:
    """The records of a trace file (.gz: gzip-compressed). OSError when it cannot be read;
    TraceError when it is not a trace (a torn last line, from a crash, is skipped as the
    executor's reader does)."""
    records, bad = [], 0
    opener = gzip.open if str(path).endswith(".gz") else open
    try:
        with opener(path, "rt", encoding="utf-8") as f:
            for text in f:
                if not text.strip():
                    continue
                try:
                    rec = json.loads(text)
                except json.JSONDecodeError:
                    bad += 1
                    continue
                if isinstance(rec, dict) and "event" in rec and "t" in rec:
                    records.append(rec)
                else:
                    bad += 1
    except (UnicodeDecodeError, gzip.BadGzipFile, EOFError):
        raise TraceError(f"{path} is not a trace: not UTF-8 (or gzip) text") from None
    if not records:
        why = "it is empty" if bad == 0 else "no line of it is a trace record (JSON with `t` and `event`)"
        raise TraceError(f"{path} is not a trace: {why}")
    return records


def _float(v) -> float:
    return float("nan") if v is None else float(v)


def matings(records: list[dict], line: int | None = None) -> list[Mating]:
    """The insertions of a trace (instructions with INSERT cycles), in trace order; with
    `line`, whatever instruction ran on that line and has control cycles."""
    groups = all_matings(records)
    if line is not None:
        return [m for m in groups if m.line == line]
    return [m for m in groups if m.is_insertion]


def all_matings(records: list[dict]) -> list[Mating]:
    """One Mating per executed instruction that has control cycles, in trace order.
    A `task` record starts an instruction (so a line run twice, as in the REPL, gives two);
    a trace without them is split where the line number changes."""
    groups: list[Mating] = []
    cur: Mating | None = None
    cols: dict[str, list] = {}

    def close():
        if cur is not None and cols["t"]:
            t = np.array(cols["t"], dtype=float)
            cur.t0 = float(t[0])
            cur.t = t - t[0]
            cur.wrench = np.array(cols["w"], dtype=float).reshape(-1, 6)
            cur.depth = np.array(cols["d"], dtype=float)
            cur.phases, cur.prims = cols["phase"], cols["prim"]
            groups.append(cur)

    def start(rec):
        nonlocal cur, cols
        close()
        cur = Mating(line=int(rec.get("line", 0)), source=rec.get("source", "") or "")
        cols = {"t": [], "w": [], "d": [], "phase": [], "prim": []}

    for rec in records:
        ev = rec.get("event")
        ln = rec.get("line")
        if ev == "task" or cur is None or (ln != cur.line and ev != "result"):
            start(rec)
        if ev == "cycle":
            w = rec.get("wrench")
            if not isinstance(w, list) or len(w) < 6:
                continue
            cols["t"].append(_float(rec["t"]))
            cols["w"].append([_float(x) for x in w[:6]])
            cols["d"].append(_float(rec.get("depth_mm")))
            cols["phase"].append(str(rec.get("phase") or rec.get("prim") or "?"))
            cols["prim"].append(rec.get("prim", ""))
        elif ev == "insert":
            cur.strategy = rec.get("strategy", "") or cur.strategy
        elif ev == "result" and ln == cur.line:
            cur.result = rec
            cur.source = cur.source or rec.get("source", "")
            cur.strategy = cur.strategy or rec.get("strategy", "")
    close()
    return groups


def describe(records: list[dict]) -> str:
    """The lines that have control cycles, for an error message: '6 (pull), 7 (insertion)'."""
    parts = []
    for m in all_matings(records):
        kind = "insertion" if m.is_insertion else "/".join(dict.fromkeys(m.phases))
        parts.append(f"{m.line} ({kind})")
    return ", ".join(parts) or "none"


# ------------------------------------------------------------------ drawing
def _phase_colour(name: str, spare: dict) -> str:
    if name in PHASE_COLOURS:
        return PHASE_COLOURS[name]
    if name not in spare:
        spare[name] = _SPARE_COLOURS[len(spare) % len(_SPARE_COLOURS)]
    return spare[name]


def _shade(ax, spans, colours) -> None:
    for name, a, b in spans:
        if name == "done":
            continue
        ax.axvspan(a, b, color=colours[name], alpha=0.45, lw=0, zorder=0, gid=f"phase:{name}")


def mating_figure(m: Mating) -> Figure:
    """The figure of one mating (three panels for an insertion, two for other motions).
    Axes carry gids 'forces', 'moments', 'fz_depth'; series lines are labelled Fx … My and
    Fz; phase spans are patches with gid 'phase:NAME'."""
    insertion = m.is_insertion and np.isfinite(m.depth).any()
    fig = Figure(figsize=(9.0, 10.5 if insertion else 7.0), layout="constrained")
    FigureCanvasAgg(fig)
    rows = 3 if insertion else 2
    gs = fig.add_gridspec(rows, 1, height_ratios=[1, 1, 1.25][:rows])
    ax_f = fig.add_subplot(gs[0])
    ax_m = fig.add_subplot(gs[1], sharex=ax_f)
    ax_f.set_gid("forces")
    ax_m.set_gid("moments")
    spare: dict = {}
    spans = m.spans()
    colours = {name: _phase_colour(name, spare) for name, _, _ in spans}
    for ax, names, unit in ((ax_f, FORCES, "N"), (ax_m, MOMENTS, "N·m")):
        _shade(ax, spans, colours)
        for name in names:
            ax.plot(m.t, m.wrench[:, SERIES.index(name)], lw=1.0, label=name, color=SERIES_COLOURS[name])
        if len(m.t) and _failure(m):
            ax.axvline(float(m.t[-1]), color="red", lw=1.2, ls="--", zorder=4, gid="failure")
        ax.axhline(0.0, color="black", lw=0.5, zorder=1)
        ax.set_ylabel(f"{'force' if unit == 'N' else 'moment'} ({unit})")
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.legend(loc="upper right", fontsize=8, ncol=len(names))
    ax_f.tick_params(labelbottom=False)
    ax_m.set_xlabel("time from the start of the mating (s)")
    ax_f.set_xlim(0.0, max(1.01 * float(m.t[-1]) if len(m.t) else 1.0, 1e-3))   # room for the failure line
    ax_f.set_title(m.title(), fontsize=9, loc="left")
    # one legend of the phases, in the order they first occur
    seen = [n for n in dict.fromkeys(name for name, _, _ in spans) if n != "done"]
    fig.legend(handles=[Patch(color=colours[n], alpha=0.6, label=n.replace("_", " ")) for n in seen],
               loc="outside lower center" if not insertion else "outside upper center",
               ncol=min(len(seen), 5), fontsize=8, title="phases", title_fontsize=8)
    if insertion:
        _fz_depth(fig.add_subplot(gs[2]), m, colours)
    return fig


def _fz_depth(ax, m: Mating, colours) -> None:
    ax.set_gid("fz_depth")
    ok = np.isfinite(m.depth)
    d, fz = m.depth[ok], m.wrench[ok, 2]
    phases = [p for p, k in zip(m.phases, ok) if k]
    ax.plot(d, fz, lw=0.8, color=SERIES_COLOURS["Fz"], label="Fz")
    for name in CORRECTIONS:
        sel = np.array([p == name for p in phases], bool)
        if sel.any():
            big = name == "wedge_recovery"
            ax.scatter(d[sel], fz[sel], s=30 if big else 16, marker=CORRECTION_MARKERS[name],
                       color=colours.get(name, PHASE_COLOURS[name]), edgecolors="black",
                       linewidths=0.4, zorder=2 if big else 3, label=f"{name.replace('_', ' ')} ({int(sel.sum())} cycles)",
                       gid=f"corr:{name}")
    _mark_failure(ax, m, d[-1] if len(d) else None, fz[-1] if len(d) else None)
    ax.axhline(0.0, color="black", lw=0.5)
    ax.set_xlabel("insertion depth (mm)")
    ax.set_ylabel("Fz (N)")
    ax.set_title("Fz against depth (wedging and corrections marked)", fontsize=9, loc="left")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(loc="best", fontsize=8)


def _failure(m: Mating) -> str | None:
    r = m.result or {}
    if r.get("ok", True) and not r.get("failure"):
        return None
    return f"{r.get('robstate', 'failed')} {r.get('failure') or ''}".strip()


def _mark_failure(ax, m: Mating, x, y) -> None:
    """A red cross where a failed instruction stopped, named as its result record names it."""
    what = _failure(m)
    if what is None or x is None:
        return
    ax.plot([x], [y], marker="X", ms=11, color="red", mec="black", mew=0.6, ls="none", zorder=5,
            label=f"stopped: {what}", gid="failure")


def save_figure(fig: Figure, path: str | Path, dpi: int = 100) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=dpi, format="png")
    return path


def output_paths(out: str | Path, ms: list[Mating]) -> list[Path]:
    """FILE.png for one figure; FILE-lineN.png each for several (FILE-lineN-2.png for a line run twice)."""
    out = Path(out)
    if len(ms) == 1:
        return [out]
    paths, used = [], {}
    for m in ms:
        used[m.line] = used.get(m.line, 0) + 1
        tag = f"-line{m.line}" + (f"-{used[m.line]}" if used[m.line] > 1 else "")
        paths.append(out.with_name(out.stem + tag + out.suffix))
    return paths


def plot_trace(trace: str | Path, out: str | Path, line: int | None = None, dpi: int = 100) -> list[Path]:
    """Draw every insertion of a trace (or the instruction on `line`); the files written."""
    records = load_trace(trace)
    ms = matings(records, line)
    if not ms:
        if line is not None:
            raise TraceError(f"{trace} has no control cycles on line {line}; lines with cycles: {describe(records)}")
        raise TraceError(f"{trace} has no insertion to plot; lines with cycles: {describe(records)} (use --line N)")
    paths = output_paths(out, ms)
    for m, p in zip(ms, paths):
        save_figure(mating_figure(m), p, dpi)
    return paths


# ------------------------------------------------------------------ bench
def _pct(values: list) -> tuple[float, list]:
    """Scale to percent: fractions (all ≤ 1) are multiplied by 100, percentages left."""
    finite = [v for v in values if v is not None and math.isfinite(v)]
    k = 100.0 if finite and max(finite) <= 1.0 else 1.0
    return k, [None if v is None else v * k for v in values]


def bench_figure(result: dict) -> Figure:
    """Success rate (95 % CI error bars) and insertion time (median, p95) per strategy."""
    strategies = result.get("strategies") or []
    if not strategies:
        raise TraceError("the bench result has no strategies")
    names = [str(s.get("name", f"#{i}")) for i, s in enumerate(strategies)]
    rate = [s.get("success_rate") for s in strategies]
    ci = [s.get("ci95") or [None, None] for s in strategies]
    k, rate_pct = _pct(rate + [c[0] for c in ci] + [c[1] for c in ci])
    rate_pct = rate_pct[: len(rate)]
    x = np.arange(len(names))
    fig = Figure(figsize=(max(7.0, 2.2 * len(names) + 3.0), 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax_s, ax_t = fig.subplots(1, 2)
    ax_s.set_gid("success")
    ax_t.set_gid("time")
    h = [0.0 if v is None else v for v in rate_pct]
    lo = [0.0 if (v is None or c[0] is None) else max(0.0, v - c[0] * k) for v, c in zip(rate_pct, ci)]
    hi = [0.0 if (v is None or c[1] is None) else max(0.0, c[1] * k - v) for v, c in zip(rate_pct, ci)]
    bars = ax_s.bar(x, h, color="tab:blue", alpha=0.75, label="success rate")
    ax_s.errorbar(x, h, yerr=[lo, hi], fmt="none", ecolor="black", capsize=5, lw=1.2, label="95 % CI")
    for b, s, v in zip(bars, strategies, rate_pct):
        fails = ", ".join(f"{kind} {n}" for kind, n in sorted((s.get("failures") or {}).items()) if n)
        text = ("n/a" if v is None else f"{v:.0f} %") + (f"\n{fails}" if fails else "")
        ax_s.annotate(text, (b.get_x() + b.get_width() / 2, 2), ha="center", va="bottom", fontsize=7, color="white"
                      if (v or 0) > 25 else "black")
    ax_s.set_xticks(x, names)
    ax_s.set_ylim(0, 105)
    ax_s.set_ylabel("success rate (%)")
    ax_s.set_title("success (bars: 95 % CI; failures by kind)", fontsize=9)
    ax_s.grid(True, axis="y", lw=0.3)
    w = 0.38
    med = [s.get("median_time_s") for s in strategies]
    p95 = [s.get("p95_time_s") for s in strategies]
    ax_t.bar(x - w / 2, [v or 0.0 for v in med], w, color="tab:green", label="median")
    ax_t.bar(x + w / 2, [v or 0.0 for v in p95], w, color="tab:olive", label="p95")
    ax_t.set_xticks(x, names)
    ax_t.set_ylabel("insertion time (s)")
    ax_t.set_title("insertion time", fontsize=9)
    ax_t.legend(fontsize=8)
    ax_t.grid(True, axis="y", lw=0.3)
    rtf = result.get("rtf")
    if isinstance(rtf, (int, float)):
        fig.suptitle(f"bench — simulation real-time factor {rtf:.2f}", fontsize=10)
    return fig


def plot_bench(result_json: dict, path: str | Path, dpi: int = 100) -> Path:
    """`tal bench --plot`: the bench result (its JSON, as a dict) drawn into a PNG."""
    return save_figure(bench_figure(result_json), path, dpi)
