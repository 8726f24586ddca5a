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

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from tal.trace_reader import TraceError, read_trace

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
    "dwell": "#fcc5c0",
    "done": "#ffffff",
}
_SPARE_COLOURS = ("#a1d99b", "#fcbba1", "#bcbddc", "#9ecae1", "#fdae6b", "#d4b9da")
SERIES_COLOURS = {"Fx": "tab:blue", "Fy": "tab:orange", "Fz": "tab:green", "Mx": "tab:red", "My": "tab:purple"}


MAX_ROWS = 8                  # instructions in one figure (a row each): a few seconds to draw
ROW_HEIGHT_IN = 3.4
MAX_PIXELS = 60_000_000       # an 8-row figure (16 x 28 in) at 300 dpi is 40 Mpx


MAX_PHASES = 16               # phase names with a colour of their own
OTHER_PHASES = "other phases"



def phase_spans(t, phases) -> list[tuple[str, float, float]]:
    """(phase, t_start, t_end) of each run of consecutive cycles in one phase; a span
    ends where the next begins, the last one cycle after its last sample."""
    out: list[tuple[str, float, float]] = []
    n = len(phases)
    if n == 0:
        return out
    dt = float(np.median(np.diff(t))) if n > 1 else 0.0
    dt = dt if math.isfinite(dt) else 0.0
    start = 0
    for i in range(1, n + 1):
        if i == n or phases[i] != phases[start]:
            end = float(t[i]) if i < n else float(t[-1]) + dt
            out.append((phases[start], float(t[start]), end))
            start = i
    return out

class LineNotInTrace(TraceError):
    """--line N names a line the trace has nothing to draw for."""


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
    dwells: list = field(default_factory=list)      # (s from t0, seconds, action) of each DWELL
    thresholds: dict = field(default_factory=dict)  # the `insert` event's, by trace key

    def t_end(self) -> float:
        """The last moment drawn (s from t0): the last cycle or the end of the last dwell."""
        ends = ([float(self.t[-1])] if len(self.t) else []) + [a + s for a, s, _ in self.dwells]
        return max(ends, default=0.0)

    @property
    def is_insertion(self) -> bool:
        return "INSERT" in self.prims

    def spans(self) -> list[tuple[str, float, float]]:
        return phase_spans(self.t, self.phases)

    def title(self) -> str:
        head = f"line {self.line}"
        if self.source:
            head += f": {self.source}"
        r = self.result or {}
        bits = []
        if self.strategy:
            bits.append(self.strategy)
        if r:
            state = r.get("robstate") or ""
            if r.get("failure"):
                state += f" ({r['failure']})"
            bits.append(state)
            if r.get("depth_mm") is not None:
                bits.append(f"depth {r['depth_mm']:.2f} mm")
            corr = ", ".join(f"{k} {v:g}" for k, v in (r.get("corrections") or {}).items() if v)
            if corr:
                bits.append(f"corrections: {corr}")
        return _text(head, 150) + ("\n" + _text(" — ".join(bits), 150) if bits else "")


def _text(s: str, limit: int = 40) -> str:
    """Trace text as matplotlib shows it literally: printable, `$` not mathtext, cut to `limit`."""
    s = "".join(c if c.isprintable() else "?" for c in str(s))
    s = s if len(s) <= limit else s[: limit - 1] + "…"
    return s.replace("$", r"\$")


# ------------------------------------------------------------------ reading
def load_trace(path: str | Path) -> list[dict]:
    """The good records of a trace file (plain or gzip). OSError when it cannot be opened;
    TraceError when no record of it is usable. Bad records are skipped: use
    trace_reader.read_trace to know how many."""
    return read_trace(path).records


def all_matings(records: list[dict]) -> list[Mating]:
    """One Mating per executed instruction that has control cycles or a dwell, in trace
    order. A `task` record starts an instruction (so a line run twice, as in the REPL,
    gives two); a trace without them is split where the line number changes.
    The records must be good ones (trace_reader.record_problem)."""
    groups: list[Mating] = []
    cur: Mating | None = None
    cols: dict[str, list] = {}

    def close():
        if cur is None or not (cols["t"] or cur.dwells):
            return
        t = np.array(cols["t"], dtype=float)
        cur.t0 = float(t[0]) if len(t) else min(a for a, _, _ in cur.dwells)
        cur.t = t - cur.t0
        cur.wrench = np.array(cols["w"], dtype=float).reshape(-1, 6)
        cur.depth = np.array(cols["d"], dtype=float)
        cur.phases, cur.prims = cols["phase"], cols["prim"]
        cur.dwells = [(a - cur.t0, s, what) for a, s, what in cur.dwells]
        groups.append(cur)

    def start(rec: dict) -> Mating:
        nonlocal cur, cols
        close()
        cur = Mating(line=rec["line"], source=rec.get("source") or "")
        cols = {"t": [], "w": [], "d": [], "phase": [], "prim": []}
        return cur

    for rec in records:
        ev, ln = rec["event"], rec["line"]
        if ev == "task" or cur is None or (ln != cur.line and ev != "result"):
            cur = start(rec)
        if ev == "cycle":
            cols["t"].append(rec["t"])
            cols["w"].append(rec["wrench"][:6])
            d = rec.get("depth_mm")
            cols["d"].append(math.nan if d is None else d)
            cols["phase"].append(rec.get("phase") or rec.get("prim") or "?")
            cols["prim"].append(rec.get("prim") or "")
        elif ev == "dwell":
            cur.dwells.append((rec["t"], rec["seconds"], rec.get("action") or ""))
        elif ev == "insert":
            cur.strategy = rec.get("strategy") or cur.strategy
            cur.thresholds = {k: v for k, v in (rec.get("thresholds") or {}).items() if v is not None}
        elif ev == "result" and ln == cur.line:
            cur.result = rec
            cur.source = cur.source or rec.get("source") or ""
            cur.strategy = cur.strategy or rec.get("strategy") or ""
    close()
    return groups


def matings(records: list[dict], line: int | None = None) -> list[Mating]:
    """What `tal plot` draws: every instruction with control cycles or a dwell (insertions,
    presses, pulls, screws, dwells), in trace order; with `line`, only those on that line."""
    groups = all_matings(records)
    return groups if line is None else [m for m in groups if m.line == line]


def describe(records: list[dict]) -> str:
    """The lines that can be drawn, for an error message: '6 (pull), 7 (insertion)'."""
    parts = []
    for m in all_matings(records):
        kind = "insertion" if m.is_insertion else "/".join(dict.fromkeys(m.phases + ["dwell"] * bool(m.dwells)))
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
    """One collection of spans per phase (a trace may switch phase every cycle)."""
    by_name: dict[str, list] = {}
    for name, a, b in spans:
        if name != "done":
            by_name.setdefault(_legend_name(name, colours), []).append((a, b - a))
    for name, ranges in by_name.items():
        ax.broken_barh(ranges, (0, 1), transform=ax.get_xaxis_transform(), color=colours[name], alpha=0.45,
                       lw=0, zorder=0, gid=f"phase:{name}")


def _legend_name(name: str, colours: dict) -> str:
    return name if name in colours else OTHER_PHASES


def figure_size(ms: list[Mating]) -> tuple[float, float]:
    """Inches: one instruction stacks its panels (900 x 1050 at 100 dpi for an insertion);
    several get a row each, panels side by side."""
    if len(ms) == 1:
        return (9.0, 10.5 if _has_depth(ms[0]) else 7.0)
    return (16.0, ROW_HEIGHT_IN * len(ms) + 0.8)


def _has_depth(m: Mating) -> bool:
    return m.is_insertion and bool(np.isfinite(m.depth).any())


def trace_figure(ms: list[Mating]) -> Figure:
    """One figure of the instructions `ms`: a row (a subfigure) each. Axes carry gids
    'forces', 'moments', 'fz_depth'; series lines are labelled Fx … My and Fz; phase spans
    are patches with gid 'phase:NAME', dwells 'dwell', INSERT thresholds lines with gid
    'threshold:NAME'."""
    if not ms:
        raise TraceError("nothing to draw")
    fig = Figure(figsize=figure_size(ms), layout="constrained")
    FigureCanvasAgg(fig)
    spare: dict = {}
    names = [n for m in ms for n in [p for p, _, _ in m.spans()] + ["dwell"] * bool(m.dwells)]
    names = list(dict.fromkeys(names))
    if len(names) > MAX_PHASES:           # a legend stays readable: the rest share one colour
        names = names[:MAX_PHASES - 1] + [OTHER_PHASES]
    colours = {n: _phase_colour(n, spare) for n in names}
    rows = [fig] if len(ms) == 1 else list(fig.subfigures(len(ms), 1, squeeze=False)[:, 0])
    for m, row in zip(ms, rows):
        _draw_instruction(row, m, colours, stacked=len(ms) == 1)
    seen = [n for n in colours if n != "done"]
    if seen:
        fig.legend(handles=[Patch(color=colours[n], alpha=0.6, label=_text(n.replace("_", " "))) for n in seen],
                   loc="outside upper center" if len(ms) > 1 or _has_depth(ms[0]) else "outside lower center",
                   ncol=min(len(seen), 6), fontsize=8, title="phases", title_fontsize=8)
    return fig


def mating_figure(m: Mating) -> Figure:
    """The figure of one instruction (three panels for an insertion, two for other motions)."""
    return trace_figure([m])


def _draw_instruction(fig, m: Mating, colours: dict, stacked: bool) -> None:
    depth = _has_depth(m)
    n = 3 if depth else 2
    if stacked:
        gs = fig.add_gridspec(n, 1, height_ratios=[1, 1, 1.25][:n])
    else:
        gs = fig.add_gridspec(1, n)
    ax_f = fig.add_subplot(gs[0])
    ax_m = fig.add_subplot(gs[1], sharex=ax_f)
    ax_f.set_gid("forces")
    ax_m.set_gid("moments")
    spans = m.spans()
    t_end = m.t_end()
    for ax, names, unit in ((ax_f, FORCES, "N"), (ax_m, MOMENTS, "N·m")):
        _shade(ax, spans, colours)
        if m.dwells:
            ax.broken_barh([(a, secs) for a, secs, _ in m.dwells], (0, 1), transform=ax.get_xaxis_transform(),
                           color=colours.get("dwell", PHASE_COLOURS["dwell"]), alpha=0.45, lw=0, zorder=0, gid="dwell")
        for name in names:
            ax.plot(m.t, m.wrench[:, SERIES.index(name)], lw=1.0, label=name, color=SERIES_COLOURS[name])
        _thresholds(ax, m, FORCE_THRESHOLDS if unit == "N" else MOMENT_THRESHOLDS)
        if _failure(m):
            ax.axvline(t_end, color="red", lw=1.2, ls="--", zorder=4, gid="failure")
        ax.axhline(0.0, color="black", lw=0.5, zorder=1)
        ax.set_ylabel(f"{'force' if unit == 'N' else 'moment'} ({unit})")
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.legend(loc="upper right", fontsize=7 if not stacked else 8, ncol=len(names))
        if not len(m.t):
            ax.text(0.5, 0.5, "no control cycles recorded", transform=ax.transAxes, ha="center", fontsize=8)
    if stacked:
        ax_f.tick_params(labelbottom=False)
        ax_f.set_title(m.title(), fontsize=9, loc="left")
    else:
        ax_f.set_xlabel("time (s)")
        fig.suptitle(m.title(), fontsize=9, x=0.01, ha="left")
    ax_m.set_xlabel("time from the start of the mating (s)" if stacked else "time (s)")
    t_min = min(0.0, float(m.t.min())) if len(m.t) else 0.0
    ax_f.set_xlim(t_min, max(1.01 * t_end, t_min + 1e-3))   # room for the failure line
    if depth:
        _fz_depth(fig.add_subplot(gs[2]), m, colours)


# (trace key, series it bounds, sign): the thesis compares the push -Fz with FZTH1/FZTH2
# and |Fx|, |Fy|, |Mx|, |My| with their thresholds (runtime/control/thesis.py)
FORCE_THRESHOLDS = (("fz_th1_n", "Fz", (-1,)), ("fz_th2_n", "Fz", (-1,)),
                    ("fx_th_n", "Fx", (1, -1)), ("fy_th_n", "Fy", (1, -1)))
MOMENT_THRESHOLDS = (("mx_th_nm", "Mx", (1, -1)), ("my_th_nm", "My", (1, -1)))
THRESHOLD_NAMES = {"fz_th1_n": "FZTH1", "fz_th2_n": "FZTH2", "fx_th_n": "FXTH", "fy_th_n": "FYTH",
                   "mx_th_nm": "MXTH", "my_th_nm": "MYTH"}


def _thresholds(ax, m: Mating, which) -> None:
    """The INSERT primitive's thresholds (the trace's `insert` event) as dashed lines."""
    for key, series, signs in which:
        v = m.thresholds.get(key)
        if v is None:
            continue
        for k, sign in enumerate(signs):
            ax.axhline(sign * v, color=SERIES_COLOURS[series], lw=0.8, ls=(0, (4, 3)), alpha=0.8, zorder=2,
                       gid=f"threshold:{key}", label=f"{THRESHOLD_NAMES[key]} {v:g}" if k == 0 else "_")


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
    _thresholds(ax, m, FORCE_THRESHOLDS[:2])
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
    return f"{r.get('robstate') or 'failed'} {r.get('failure') or ''}".strip()


def _mark_failure(ax, m: Mating, x, y) -> None:
    """A red cross where a failed instruction stopped, named as its result record names it."""
    what = _failure(m)
    if what is None or x is None:
        return
    ax.plot([x], [y], marker="X", ms=11, color="red", mec="black", mew=0.6, ls="none", zorder=5,
            label=f"stopped: {_text(what, 60)}", gid="failure")


def pixels(ms: list[Mating], dpi: int) -> int:
    w, h = figure_size(ms)
    return int(w * dpi) * int(h * dpi)


def save_figure(fig: Figure, path: str | Path, dpi: int = 100) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=dpi, format="png")
    return path


def select(trace: str | Path, line: int | None = None, dpi: int = 100, warn=lambda text: None) -> list[Mating]:
    """The instructions of a trace one figure draws (at most MAX_ROWS). `warn(text)` receives
    the warnings (bad records skipped, instructions left out); TraceError when there is
    nothing to draw (LineNotInTrace for --line) or the figure would be too large."""
    read = read_trace(trace)
    for w in read.warnings(str(trace)):
        warn(w)
    ms = matings(read.records, line)
    if not ms:
        where = f" on line {line}" if line is not None else ""
        raise (TraceError if line is None else LineNotInTrace)(
            f"{trace} has nothing to draw{where}: no control cycles or dwells; lines with some: "
            f"{describe(read.records)}")
    if len(ms) > MAX_ROWS:
        warn(f"{trace}: {len(ms)} instructions to draw; the figure shows the first {MAX_ROWS} "
                      f"(draw others with --line N)")
        ms = ms[:MAX_ROWS]
    if pixels(ms, dpi) > MAX_PIXELS:
        raise TraceError(f"a {len(ms)}-row figure at {dpi} dpi is beyond {MAX_PIXELS // 10**6} megapixels: "
                         f"lower --dpi or draw one --line")
    return ms


def _warn_stderr(text: str) -> None:
    print(f"plot: warning: {text}", file=sys.stderr)


def plot_trace(trace: str | Path, out: str | Path, line: int | None = None, dpi: int = 100,
               warn=_warn_stderr) -> list[Path]:
    """Draw what a trace holds (or the instruction on `line`) into exactly `out`; [out].
    Warnings (bad records, instructions left out) go to stderr unless `warn` takes them."""
    save_figure(trace_figure(select(trace, line, dpi, warn)), out, dpi)
    return [Path(out)]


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


def plot_campaign(rows, path: str | Path, dpi: int = 110, cell_values: dict | None = None) -> Path:
    """`tal bench report --plot`: success (with its 95 % interval) and median time against each swept variable, one column each."""
    from runtime.campaign_report import marginal, swept, value_order
    variables = swept(rows) or ["lateral_mm"]
    fig = Figure(figsize=(4.2 * len(variables), 6.5), layout="constrained")
    axes = fig.subplots(2, len(variables), squeeze=False)
    for j, var in enumerate(variables):
        m = marginal(rows, var)
        cell = cell_values or {}

        def order(v, var=var):              # "cell" where its value puts it on the axis (18.6 Hz before 41)
            return value_order(cell[var] if v == "cell" and var in cell else v)
        values = [str(v) for v in sorted({v for s in m.values() for v, _ in s}, key=order)]
        pos = {v: i for i, v in enumerate(values)}
        shown = [f"cell ({cell[var]:.3g})" if v == "cell" and var in cell else v for v in values]
        for k, (strategy, series) in enumerate(sorted(m.items())):
            series = sorted(series, key=lambda vs: order(vs[0]))
            x = [pos[str(v)] + 0.08 * (k - (len(m) - 1) / 2) for v, _ in series]
            p = [100 * s["success_rate"] for _, s in series]
            lo = [100 * (s["success_rate"] - s["ci95"][0]) for _, s in series]
            hi = [100 * (s["ci95"][1] - s["success_rate"]) for _, s in series]
            axes[0][j].errorbar(x, p, yerr=[lo, hi], marker="o", capsize=3, label=strategy)
            t = [s["median_time_s"] if s["median_time_s"] is not None else math.nan for _, s in series]
            axes[1][j].plot(x, t, marker="o", label=strategy)
        for ax in axes[:, j]:
            ax.set_xticks(range(len(values)), shown)
            ax.set_xlabel(var)
            ax.grid(alpha=0.3)
        axes[0][j].set_ylim(-2, 102)
        axes[0][j].set_ylabel("success % (95 % Wilson CI)")
        axes[1][j].set_ylabel("median time of successes (s)")
    axes[0][0].legend()
    fig.suptitle(f"{len(rows)} trials; each point pools the other variables")
    return save_figure(fig, path, dpi)
