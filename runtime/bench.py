"""Monte-Carlo insertion bench: seeded trials of mating strategies from random
initial errors, with the statistics that say whether a strategy is good.

    report = run_trials(SimTrialFactory(), InsertParams(), ["thesis", "admittance"],
                        trials=200, seed=1, workers=2)
    print(format_report(report))

Each trial draws a lateral error uniform in ±lateral_mm and a tilt uniform in
±tilt_deg, each about {H} x and y independently, and from the cell model a
grasp error along the part's axis (± the vision noise of the part) and the
fixture's location error (± its `noise`, `noise_angle`); every strategy meets
the same draws (a paired comparison). On the MuJoCo cell every one of them is
realised: what the 5-DOF arm cannot make (the tilt about {H} x at
BLOCKS_SIDE4) is a tilt of the part in the fingers, unknown to the
controller, and each trial records the error it really started from
(TrialOutcome.realised; BenchReport.realised_summary()).  ``make_io(spec)`` builds the cell for one
trial; in worker processes it must pickle (a module-level function or an
instance of a module-level class, like the two factories below).

Importing this module imports neither MuJoCo nor multiprocessing workers: it
has no side effects.
"""
from __future__ import annotations

import functools
import math
import os
import time
from collections import Counter, OrderedDict
from dataclasses import asdict, dataclass, field, replace
from typing import Callable, Optional, Sequence

import numpy as np

from runtime.control import get_strategy

Z95 = 1.959963984540054          # two-sided 95 % normal quantile


# -- statistics ---------------------------------------------------------------
def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (95 % by default).

    Unlike p ± z·sqrt(p(1-p)/n) it stays inside [0, 1] and is honest at
    p = 0 or 1, which is where a good strategy lives."""
    if n <= 0:
        return (0.0, 1.0)
    if not 0 <= successes <= n:
        raise ValueError("need 0 <= successes <= n")
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def percentile(values: Sequence[float], q: float) -> float:
    """The q-th percentile (0..100), linear between order statistics
    (numpy's default, R type 7); NaN for no values."""
    if len(values) == 0:
        return math.nan
    return float(np.percentile(np.asarray(values, dtype=float), q))


# -- trials -------------------------------------------------------------------
@dataclass(frozen=True)
class TrialSpec:
    """The initial error of one trial, and its seed for anything else random."""
    index: int
    seed: int
    offset_mm: tuple          # (x, y) in {H}
    tilt_deg: tuple           # (about x, about y) in {H}
    grasp_axial_mm: float = 0.0       # the part deeper in the fingers than believed (+: tip lower)
    fixture_mm: tuple = (0.0, 0.0)    # the fixture's (so the hole's) true offset, x, y in {H}
    fixture_deg: tuple = (0.0, 0.0)   # and tilt about {H} x, y
    yaw_deg: float = 0.0              # a pin pattern turned in the fingers about {H} z (MULT_PEG_IN_HOLE)

    def total_offset_mm(self) -> tuple:
        """The tip's offset from the true hole axis: the robot's error less the fixture's."""
        return (self.offset_mm[0] - self.fixture_mm[0], self.offset_mm[1] - self.fixture_mm[1])

    def total_tilt_deg(self) -> tuple:
        return (self.tilt_deg[0] - self.fixture_deg[0], self.tilt_deg[1] - self.fixture_deg[1])


def draw_trials(trials: int, seed: int, lateral_mm: float = 1.0, tilt_deg: float = 1.0,
                axial_mm: float = 0.0, fixture_mm: float = 0.0,
                fixture_deg: float = 0.0, yaw_deg: float = 0.0) -> list[TrialSpec]:
    """The same seed gives the same trials, whatever the number of workers.
    The grasp and fixture errors come from a second stream, so the lateral
    and tilt draws of a seed stay what they were."""
    rng = np.random.default_rng(seed)
    more = np.random.default_rng([seed, 1])
    yaws = np.random.default_rng([seed, 2])          # a third stream: the other draws stay
    out = []
    for i in range(trials):
        off = rng.uniform(-lateral_mm, lateral_mm, 2)
        tilt = rng.uniform(-tilt_deg, tilt_deg, 2)
        ax = more.uniform(-axial_mm, axial_mm)
        fx = more.uniform(-fixture_mm, fixture_mm, 2)
        ft = more.uniform(-fixture_deg, fixture_deg, 2)
        out.append(TrialSpec(i, int(rng.integers(0, 2**31 - 1)),
                             (float(off[0]), float(off[1])),
                             (float(tilt[0]), float(tilt[1])), float(ax),
                             (float(fx[0]), float(fx[1])), (float(ft[0]), float(ft[1])),
                             float(yaws.uniform(-yaw_deg, yaw_deg)) if yaw_deg else 0.0))
    return out


@dataclass(frozen=True)
class TrialOutcome:
    strategy: str
    index: int
    ok: bool
    failure: Optional[str]    # a MatingResult failure, or "error" (an exception)
    time_s: float             # simulated seconds of the attempt
    depth_mm: float
    peak_force_n: float
    peak_torque_nm: float
    wall_s: float             # wall seconds the attempt took in its worker
    corrections: dict = field(default_factory=dict)
    detail: str = ""
    offset_mm: tuple = ()     # the trial's drawn errors (TrialSpec), to see which error led to which failure
    tilt_deg: tuple = ()      # (what the cell really started from is in `realised`)
    realised: dict = field(default_factory=dict)   # the error the trial really started from
    max_axial_speed_mm_s: float = math.nan         # commanded, in contact
    max_lateral_speed_mm_s: float = math.nan
    # a fastening verb's torque about its axis (peak_torque_nm is |M| at the sensor); None for an insertion.
    # Not NaN: two equal trials must compare equal (NaN != NaN), and JSON has no NaN.
    peak_axis_torque_nm: float | None = None


@dataclass(frozen=True)
class StrategyStats:
    strategy: str
    trials: int
    successes: int
    success_rate: float
    ci_low: float             # 95 % Wilson interval of the success rate
    ci_high: float
    median_time_s: float      # over successful trials (simulated seconds)
    p95_time_s: float
    p99_peak_force_n: float   # over all trials
    failures: dict            # kind -> count
    real_time_factor: float   # simulated seconds per wall second, in the workers
    sim_s: float
    wall_s: float
    max_axial_speed_mm_s: float = math.nan     # the largest over the trials, in contact
    max_lateral_speed_mm_s: float = math.nan


def summarise(strategy: str, outcomes: Sequence[TrialOutcome]) -> StrategyStats:
    n = len(outcomes)
    ok = [o for o in outcomes if o.ok]
    lo, hi = wilson_interval(len(ok), n)
    times = [o.time_s for o in ok]
    sim_s = sum(o.time_s for o in outcomes)
    wall_s = sum(o.wall_s for o in outcomes)
    return StrategyStats(
        strategy=strategy, trials=n, successes=len(ok),
        success_rate=len(ok) / n if n else math.nan, ci_low=lo, ci_high=hi,
        median_time_s=percentile(times, 50), p95_time_s=percentile(times, 95),
        p99_peak_force_n=percentile([o.peak_force_n for o in outcomes], 99),
        failures=dict(sorted(Counter(o.failure for o in outcomes if not o.ok).items())),
        real_time_factor=sim_s / wall_s if wall_s > 0 else math.nan,
        sim_s=sim_s, wall_s=wall_s,
        max_axial_speed_mm_s=_nanmax(o.max_axial_speed_mm_s for o in outcomes),
        max_lateral_speed_mm_s=_nanmax(o.max_lateral_speed_mm_s for o in outcomes))


def _nanmax(values) -> float:
    v = [x for x in values if not math.isnan(x)]
    return max(v) if v else math.nan


@dataclass(frozen=True)
class BenchReport:
    seed: int
    trials: int
    lateral_mm: float
    tilt_deg: float
    workers: int
    params: dict
    stats: tuple              # StrategyStats, in the order asked
    outcomes: tuple           # TrialOutcome, by strategy then index
    wall_s: float             # the whole bench, parent process
    conditions: dict = field(default_factory=dict)   # what the cell was (rate, noise, errors drawn)

    def realised_summary(self) -> dict:
        """min/max/std of each realised error component, over the first
        strategy's trials (every strategy meets the same draws)."""
        rows = [o.realised for o in self.outcomes if o.realised and o.strategy == self.stats[0].strategy]
        out = {}
        for k in (rows[0] if rows else {}):
            v = np.array([r[k] for r in rows], float)
            out[k] = {"min": float(v.min()), "max": float(v.max()), "std": float(v.std())}
        return out

    def by_strategy(self, name: str) -> StrategyStats:
        for s in self.stats:
            if s.strategy == name:
                return s
        raise KeyError(name)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["stats"] = [asdict(s) for s in self.stats]
        d["outcomes"] = [asdict(o) for o in self.outcomes]
        d["realised"] = self.realised_summary()
        return d


def run_one(make_io: Callable, params, strategy, spec: TrialSpec) -> TrialOutcome:
    """One trial: build the cell, run the strategy, never raise. The outcome keeps the trial's errors."""
    return replace(_attempt(make_io, params, strategy, spec), offset_mm=spec.offset_mm, tilt_deg=spec.tilt_deg)


def _attempt(make_io: Callable, params, strategy, spec: TrialSpec) -> TrialOutcome:
    strat = get_strategy(strategy) if isinstance(strategy, str) else strategy
    name = getattr(strat, "name", str(strategy))
    p = replace(params, strategy=name) if _is_dataclass_instance(params) else params
    try:
        io = make_io(spec)
    except Exception as exc:                       # the cell itself failed
        return TrialOutcome(name, spec.index, False, "error", 0.0, math.nan, 0.0, 0.0, 0.0,
                            detail=f"make_io: {type(exc).__name__}: {exc}")
    realised = dict(getattr(io, "realised", None) or {})
    io = SpeedProbe(io)
    t0_sim = io.time_s()
    t0 = time.perf_counter()
    try:
        r = strat.run(io, p)
    except Exception as exc:
        wall = time.perf_counter() - t0
        r = getattr(exc, "mating_result", None)
        if r is None:
            return TrialOutcome(name, spec.index, False, "error", io.time_s() - t0_sim,
                                math.nan, 0.0, 0.0, wall,
                                detail=f"{type(exc).__name__}: {exc}", realised=realised,
                                max_axial_speed_mm_s=io.max_axial, max_lateral_speed_mm_s=io.max_lateral)
    else:
        wall = time.perf_counter() - t0
    return TrialOutcome(name, spec.index, r.ok, r.failure, r.time_s, r.depth_mm,
                        r.peak_force_n, r.peak_torque_nm, wall,
                        r.corrections.as_dict(), r.detail, realised=realised,
                        max_axial_speed_mm_s=io.max_axial, max_lateral_speed_mm_s=io.max_lateral)


class SpeedProbe:
    """The MatingIO a strategy gets in a trial: passes everything through and
    keeps the largest commanded tip speed along and across the hole's axis
    over the cycles in contact (the last reading's |F| at least `contact_n`,
    ten sensor counts: above the noise). Rotations are about the tip and add
    no tip speed."""

    def __init__(self, io, contact_n: float = 1.0):
        self._io = io
        self._contact_n = contact_n
        self._touching = False
        self.max_axial = 0.0
        self.max_lateral = 0.0

    def __getattr__(self, name):
        return getattr(self._io, name)

    def wrench(self):
        w = self._io.wrench()
        self._touching = float(np.linalg.norm(np.asarray(w, float)[:3])) >= self._contact_n
        return w

    def move(self, dx_mm, dy_mm, dz_mm, drx_deg=0.0, dry_deg=0.0, **turn):
        if self._touching:
            dt = self._io.cycle_s
            self.max_axial = max(self.max_axial, abs(dz_mm) / dt)
            self.max_lateral = max(self.max_lateral, math.hypot(dx_mm, dy_mm) / dt)
        return self._io.move(dx_mm, dy_mm, dz_mm, drx_deg, dry_deg, **turn)


def _is_dataclass_instance(x) -> bool:
    return hasattr(x, "__dataclass_fields__") and not isinstance(x, type)


def _run_task(task):
    return run_one(*task)


def collect(engine, fn, tasks, progress=None, own: bool = False) -> list:
    """Every task's outcome as it finishes (`progress` told of each); the engine closed after,
    when this run started it (`own`)."""
    outcomes = []
    try:
        for o in engine.imap_unordered(fn, tasks):
            outcomes.append(o)
            if progress:
                progress(o)
    finally:
        if own:
            engine.close()
    return outcomes


def run_trials(make_io: Callable[[TrialSpec], object], params, strategies: Sequence,
               trials: int, seed: int, lateral_mm: float = 1.0, tilt_deg: float = 1.0,
               workers: int = 1, mp_context: str = "spawn",
               progress: Optional[Callable[[TrialOutcome], None]] = None,
               axial_mm: float | None = None, fixture_mm: float | None = None,
               fixture_deg: float | None = None, engine=None, yaw_deg: float = 0.0) -> BenchReport:
    """Run `trials` seeded trials of each strategy (names from the registry,
    or strategy objects) and summarise them per strategy.

    workers > 1 runs trials in that many processes; `make_io`, `params` and
    the strategies must then pickle. `engine` (runtime.bench_engines) runs
    them elsewhere, e.g. on Ray; the factory then carries the cell model's
    contents (with_contents), not a path on this disk."""
    if trials < 1:
        raise ValueError("need at least one trial")
    if workers < 1:
        raise ValueError("need at least one worker")
    from runtime.bench_engines import LocalEngine
    own = engine is None
    engine = engine or LocalEngine(min(workers, trials * len(strategies)), mp_context)
    if engine.name != "local" and hasattr(make_io, "with_contents"):
        make_io = make_io.with_contents()
    cond = dict(make_io.conditions()) if hasattr(make_io, "conditions") else {}
    # the grasp and fixture errors: the cell's (the factory says), unless given
    axial_mm = cond.get("grasp_axial_mm", 0.0) if axial_mm is None else axial_mm
    fixture_mm = cond.get("fixture_mm", 0.0) if fixture_mm is None else fixture_mm
    fixture_deg = cond.get("fixture_deg", 0.0) if fixture_deg is None else fixture_deg
    cond.update(lateral_mm=lateral_mm, tilt_deg=tilt_deg, grasp_axial_mm=axial_mm,
                fixture_mm=fixture_mm, fixture_deg=fixture_deg)
    if yaw_deg:
        cond["yaw_deg"] = yaw_deg
    specs = draw_trials(trials, seed, lateral_mm, tilt_deg, axial_mm, fixture_mm, fixture_deg, yaw_deg)
    tasks = [(make_io, params, s, spec) for s in strategies for spec in specs]
    t0 = time.perf_counter()
    outcomes = collect(engine, _run_task, tasks, progress, own)
    workers = engine.workers
    wall = time.perf_counter() - t0
    names = [s if isinstance(s, str) else getattr(s, "name", str(s)) for s in strategies]
    order = {n: k for k, n in enumerate(names)}
    outcomes.sort(key=lambda o: (order.get(o.strategy, len(order)), o.index))
    stats = tuple(summarise(n, [o for o in outcomes if o.strategy == n]) for n in names)
    pdict = asdict(params) if _is_dataclass_instance(params) else dict(vars(params))
    return BenchReport(seed, trials, lateral_mm, tilt_deg, workers, pdict, stats,
                       tuple(outcomes), wall, cond)


def format_conditions(c: dict) -> str:
    """One line that names the conditions, the idealised ones by name."""
    if not c:
        return "conditions: not stated by the cell"
    parts = []
    if "rate_hz" in c:
        parts.append(f"loop {c['rate_hz']:.1f} Hz ({c.get('rate_source', '')})")
    if "noise_counts" in c:
        parts.append(f"sensor noise σ {c['noise_counts']:g} {c.get('noise_unit', 'counts')}, "
                     f"drift ±{c.get('drift_counts', 0):g} counts")
    parts.append(f"grasp ±{c.get('grasp_axial_mm', 0):g} mm along the part, "
                 f"fixture ±{c.get('fixture_mm', 0):g} mm ±{c.get('fixture_deg', 0):g}°")
    if c.get("x_tilt"):
        parts.append(f"tilt about x {c['x_tilt']}")
    if c.get("yaw_deg"):
        parts.append(f"yaw ±{c['yaw_deg']:g}° about the hole axis, in the grasp")
    if "grasp" in c:
        parts.append(f"grasp {c['grasp']}; RCC {c.get('rcc', 'none')}")
    ideal = c.get("idealised") or []
    head = "IDEALISED conditions (" + ", ".join(ideal) + "): " if ideal else "conditions: "
    return head + "; ".join(parts)


# -- how long a bench will take ------------------------------------------------
@dataclass(frozen=True)
class Estimate:
    """The wall time of a bench, from one calibration trial per strategy in this process."""
    setup_s: float            # building the cell (each worker does it once, side by side)
    trial_s: dict             # strategy -> wall seconds of its calibration trial
    trials: int               # per strategy
    workers: int
    parallel: float           # how many of them really run side by side: at most the cores not busy

    def total_s(self) -> float:
        return self.setup_s + sum(self.trial_s.values()) * self.trials / self.parallel


def estimate(make_io: Callable, params, strategies: Sequence, trials: int, seed: int,
             lateral_mm: float = 1.0, tilt_deg: float = 1.0, workers: int = 1) -> Estimate:
    """Time the cell's construction and the bench's first draw once per strategy, here.
    Trials that fail (a timeout, a wedge) take longer than most: it is an estimate."""
    spec = draw_trials(1, seed, lateral_mm, tilt_deg)[0]
    t0 = time.perf_counter()
    try:
        make_io(spec)
    except Exception:          # the trials will say what is wrong with the cell
        pass
    setup = time.perf_counter() - t0
    per = {}
    for s in strategies:
        t0 = time.perf_counter()
        out = run_one(make_io, params, s, spec)
        per[out.strategy] = time.perf_counter() - t0
    return Estimate(setup, per, trials, workers, free_cores(min(workers, trials * len(per))))


def free_cores(wanted: int) -> float:
    """Of `wanted` processes, how many can run side by side now: the cores, less the load of
    the last minute that is not this process's own (a machine shared with other jobs)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    try:
        others = max(0.0, os.getloadavg()[0] - 1.0)
    except OSError:                                   # no load average on this system
        others = 0.0
    return max(1.0, min(float(wanted), cores - others))


def format_report(report: BenchReport) -> str:
    """A plain table, one line per strategy, then the failure breakdown."""
    lines = [f"{report.trials} trials per strategy, seed {report.seed}, "
             f"lateral ±{report.lateral_mm:g} mm, tilt ±{report.tilt_deg:g}°, "
             f"{report.workers} worker(s), {report.wall_s:.1f} s wall",
             format_conditions(report.conditions)]
    real = report.realised_summary()
    if real:
        lines.append("realised error: " + ", ".join(
            f"{k} [{v['min']:+.3f}, {v['max']:+.3f}] σ {v['std']:.3f}" for k, v in real.items()))
    lines.append(f"{'strategy':<12} {'success':>8} {'95% CI':>15} {'median s':>9} {'p95 s':>7} "
                 f"{'p99 |F| N':>10} {'v_z mm/s':>9} {'v_xy':>6} {'RTF':>6}")
    for s in report.stats:
        lines.append(f"{s.strategy:<12} {100 * s.success_rate:7.1f}% "
                     f"[{100 * s.ci_low:5.1f}, {100 * s.ci_high:5.1f}]% "
                     f"{s.median_time_s:9.2f} {s.p95_time_s:7.2f} {s.p99_peak_force_n:10.1f} "
                     f"{s.max_axial_speed_mm_s:9.2f} {s.max_lateral_speed_mm_s:6.2f} "
                     f"{s.real_time_factor:6.1f}")
    for s in report.stats:
        if s.failures:
            kinds = ", ".join(f"{k} {v}" for k, v in s.failures.items())
            lines.append(f"  {s.strategy} failures: {kinds}")
    return "\n".join(lines)


# -- cells for the trials -----------------------------------------------------
@dataclass(frozen=True)
class QuasiStaticTrialFactory:
    """Trials on the quasi-static fake (runtime.control.quasistatic)."""
    start_height_mm: float = 1.0

    def __call__(self, spec: TrialSpec):
        from runtime.control.quasistatic import QuasiStaticPegHole
        return QuasiStaticPegHole(offset_mm=spec.offset_mm, tilt_deg=spec.tilt_deg,
                                  start_height_mm=self.start_height_mm, seed=spec.seed)


@dataclass(frozen=True)
class SimTrialFactory:
    """Trials on the MuJoCo cell: the peg held `height_mm` above the hole with
    the trial's error (runtime.sim.scenes.peg_over_hole).  The cell is built
    once per process and reset for every trial.

    By default the cell's real conditions: the sensor's noise and drift from
    the cell model (the UR5e's sensor: its datasheet precision as 1σ), the
    control loop at the rate the cell's serial lines allow
    (runtime.control.loop_rate; an arm without them, the UR5e, at its
    sensor's rate), the tilt about {H} x that a 5-joint arm cannot make
    realised in the grasp (a 6-joint arm makes both tilts). `rate_hz`
    overrides the loop rate; `ideal_sensor` drops the noise and drift; both
    are named in conditions().

    A trial is a pure function of the factory's fields and the TrialSpec:
    `cell_text` carries the cell model's contents (what a worker on another
    machine gets: with_contents()), `clearance_mm` and `friction` change the
    insertion's parts (runtime.cell_variants), `reduced` cuts only the bench's
    hole (the other holes stay solid: the reduced scene, faster)."""
    cell_path: str = ""                 # "" = the thesis cell shipped in programs/cells
    peg: str = "PEG3_SIDE1"             # d = 25.427 mm
    hole_side: str = "BLOCKS_SIDE4"     # D = 25.460 mm
    height_mm: float = 1.0
    rate_hz: float = 0.0                # 0: what the cell's lines give
    ideal_sensor: bool = False
    cell_text: str = ""                 # the cell model's contents; "" = read cell_path
    clearance_mm: Optional[float] = None   # diametral clearance D - d (None: the cell's parts)
    friction: Optional[float] = None       # the peg's and the hole's part (None: the cell's)
    reduced: bool = False
    rcc: Optional[bool] = None          # the cell model's RCC: None as its `fitted` says, True on, False off

    def path(self) -> str:
        return self.cell_path or os.path.join(os.path.dirname(os.path.dirname(__file__)),
                                              "programs", "cells", "thesis.toml")

    def text(self) -> str:
        """The cell model's contents (read from cell_path unless carried)."""
        if self.cell_text:
            return self.cell_text
        from runtime import cellmodel
        try:
            with open(self.path(), encoding="utf-8") as f:
                return f.read()
        except FileNotFoundError:
            raise cellmodel.CellModelError(self.path(), "", "file not found", file="missing") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise cellmodel.CellModelError(self.path(), "", f"cannot read the file ({type(exc).__name__})",
                                           file="unreadable") from None

    def with_contents(self) -> "SimTrialFactory":
        """The same factory carrying the cell model's text, not only its path:
        what goes to workers that cannot read the driver's disk."""
        return self if self.cell_text else replace(self, cell_text=self.text())

    def cell(self):
        """The cell model of the trials, with the factory's clearance and friction."""
        return _variant_cell(self.text(), replace(self, cell_text=""))

    def conditions(self) -> dict:
        return dict(_conditions(self.text(), replace(self, cell_text="")))

    def __call__(self, spec: TrialSpec):
        from runtime.sim import scenes
        sim, cond = _sim_cell(self)
        sim.reset(spec.seed)                     # the trial's own sensor noise
        # A 5-joint arm makes the tilt about {H} y (its pitch plane); the tilt
        # about x goes into the grasp (turned about the tip, through {P} x = {H} x).
        # A 6-joint arm makes both.
        tx, ty = spec.total_tilt_deg()
        arm_tilt, grasp_tilt = ((tx, ty), (0.0, 0.0)) if cond["arm_tilts_both"] else ((0.0, ty), (tx, 0.0))
        io = scenes.peg_over_hole(sim, self.peg, self.hole_side, height_mm=self.height_mm,
                                  offset_mm=spec.total_offset_mm(), tilt_deg=arm_tilt,
                                  grasp_error_mm=(0.0, 0.0, spec.grasp_axial_mm),
                                  grasp_tilt_deg=grasp_tilt, grasp_yaw_deg=spec.yaw_deg,
                                  cycle_s=1.0 / cond["rate_hz"])
        if cond["drift_counts"]:
            sim.sensor.drift(sim.rng.uniform(-cond["drift_counts"], cond["drift_counts"], 6))
        io.realised = scenes.realised_error(io, self.height_mm)
        return io


@functools.lru_cache(maxsize=64)
def _variant_cell(text: str, f: "SimTrialFactory"):
    from runtime import cellmodel
    from runtime.cell_variants import with_clearance, with_friction
    cell = cellmodel.loads_cell(text, f.path())
    if f.clearance_mm is not None:
        cell = with_clearance(cell, f.peg, f.hole_side, f.clearance_mm)
    if f.friction is not None:
        cell = with_friction(cell, f.peg, f.hole_side, f.friction)
    return cell


@functools.lru_cache(maxsize=64)
def _conditions(text: str, f: "SimTrialFactory") -> dict:
    """The conditions of a factory's trials (cached: a campaign asks for them per grid cell, often)."""
    from runtime.control.loop_rate import control_rate
    cell = _variant_cell(text, f)
    lines = control_rate(cell, f.rate_hz)          # the loop the sim backend runs at too
    rate, source, ideal = lines["rate_hz"], lines["rate_source"], list(lines["idealised"])
    obj = cell.sides[f.peg].obj if f.peg in cell.sides else f.peg
    fixture = cell.objects[cell.sides[f.hole_side].obj].location
    from runtime.sim.fs6 import real_noise
    noise, drift, unit = real_noise(cell.sensor)
    if f.ideal_sensor:
        ideal.append("noise-free sensor (no noise, no drift)")
        noise = drift = 0.0
    both = cell.robot.joint_count >= 6
    from runtime.sim.compliance import describe
    out = {"cell": cell.name, "robot": cell.robot.name, "rate_hz": rate, "rate_source": source,
           **describe(cell, f.rcc),
           "line_bound_hz": lines["bound_hz"], "paced_hz": lines["paced_hz"],
           "arm_baud": lines["arm_baud"], "sensor_baud": lines["sensor_baud"],
           "noise_counts": noise, "noise_unit": unit, "drift_counts": drift,
           "grasp_axial_mm": cell.objects[obj].location.noise_mm,
           "fixture_mm": fixture.noise_mm, "fixture_deg": fixture.noise_deg,
           "arm_tilts_both": both,
           "x_tilt": ("made by the arm (six joints)" if both else
                      "realised as a tilt of the part in the grasp (the 5-DOF arm cannot make it)"),
           "idealised": ideal}
    hole = cell.sides[f.hole_side]
    out["clearance_mm"] = hole.diameter_mm - cell.objects[obj].diameter_mm
    out["friction"] = max(cell.objects[obj].friction, cell.objects[hole.obj].friction)
    if f.reduced:
        out["scene"] = f"reduced: only {obj} and the hole {f.hole_side}"
    return out


# Built cells of this process, most recently used last. The key is everything
# that goes into the model or the trial's conditions: the cell model's text
# (not its path: a file edited between two trials is another cell) and every
# field of the factory. A campaign sweeps clearance and friction, so a few are kept.
_SIM_CACHE: "OrderedDict" = OrderedDict()
SIM_CACHE_SIZE = 4


def _sim_cell(f: SimTrialFactory):
    key = (f.text(), replace(f, cell_text=""))
    hit = _SIM_CACHE.get(key)
    if hit is None:
        from runtime.sim.cell import SimCell
        cell = f.cell()
        cond = f.conditions()
        obj = cell.sides[f.peg].obj if f.peg in cell.sides else f.peg
        sim = SimCell.from_cell(cell, 0, objects=[obj], holes=[f.hole_side] if f.reduced else None,
                                sensor_noise_counts=cond["noise_counts"], rcc=f.rcc)
        hit = _SIM_CACHE[key] = (sim, cond)
        while len(_SIM_CACHE) > SIM_CACHE_SIZE:
            _SIM_CACHE.popitem(last=False)
    else:
        _SIM_CACHE.move_to_end(key)
    return hit
