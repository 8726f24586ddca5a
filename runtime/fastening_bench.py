"""Monte-Carlo bench of a fastening task (SCREW, FORCE_FIT, PEG_RETAIN, PUSH_TWIST): seeded trials
of the verb from the insertion bench's errors, with the insertion bench's statistics.

Each trial draws, as runtime.bench.draw_trials does, a lateral error uniform in ±lateral_mm and a
tilt uniform in ±tilt_deg about the assembly side's x and y, the part's grasp error along its axis
(± the part's vision noise) and the fixture's error (± its noise, noise_angle), and runs the task
from its position pose (runtime.fastening_task) in the cell's real conditions: the sensor's noise
and drift, and the control loop at the rate the cell's serial lines allow (runtime.bench's
conditions, as for an insertion). The arm makes the lateral error; the tilt and the axial error are
the part's in the fingers (the 5-joint arm makes no tilt of its own). Each outcome keeps the error
the trial really started from (the part's true pose against the side)."""
from __future__ import annotations

import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

from runtime import bench as B
from runtime.fastening_task import Errors, run_fastening

# the verb's torque is its signature (the thread's, the bayonet's stop): the table shows it
TORQUE_VERBS = ("SCREW", "PUSH_TWIST")


@dataclass(frozen=True)
class FasteningTrialFactory:
    """Everything one trial depends on besides its TrialSpec (it pickles: trials run in workers)."""
    cell_path: str
    step: object                         # the plan's runtime.plan.Step of the instruction
    verb: str
    sides: tuple                         # (held side, assembly side)
    parts: tuple                         # the parts in the reduced scene
    host: Optional[tuple] = None         # (part, hole side, depth): a part already in its hole
    rate_hz: float = 0.0                 # 0: what the cell's lines give
    ideal_sensor: bool = False

    def _insertion_factory(self) -> B.SimTrialFactory:
        """The insertion bench's factory of the same sides: its conditions are the cell's."""
        return B.SimTrialFactory(cell_path=self.cell_path, peg=self.sides[0], hole_side=self.sides[1],
                                 rate_hz=self.rate_hz, ideal_sensor=self.ideal_sensor)

    def conditions(self) -> dict:
        c = self._insertion_factory().conditions()
        for k in ("clearance_mm", "friction", "x_tilt"):      # an insertion's, not a fastening's
            c.pop(k, None)
        c["x_tilt"] = "both tilts realised as a tilt of the part in the grasp, about its tip"
        c["scene"] = f"reduced: {', '.join(self.parts)}; from the position pose, the part held"
        return c

    def cell(self):
        return self._insertion_factory().cell()


def run_trial(task) -> B.TrialOutcome:
    """One trial; never raises (an exception is the failure kind "error")."""
    f, spec = task
    cond = f.conditions()
    e = Errors(offset_mm=spec.total_offset_mm(), tilt_deg=spec.total_tilt_deg(), axial_mm=spec.grasp_axial_mm)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        try:
            run = run_fastening(f.cell(), f.step, f.sides, list(f.parts), Path(tmp) / "trace.jsonl",
                                seed=spec.seed, host=f.host, errors=e,
                                sensor_noise_counts=cond["noise_counts"], cycle_s=1.0 / cond["rate_hz"],
                                drift_counts=cond["drift_counts"])
        except Exception as exc:
            return B.TrialOutcome(f.verb, spec.index, False, "error", 0.0, math.nan, 0.0, 0.0,
                                  time.perf_counter() - t0, detail=f"{type(exc).__name__}: {exc}",
                                  offset_mm=spec.offset_mm, tilt_deg=spec.tilt_deg)
    r = run.result
    moment, axis = peak_torques(run.records)
    return B.TrialOutcome(f.verb, spec.index, r.ok, None if r.ok else (r.failure or r.robstate), r.time_s,
                          math.nan if r.depth_mm is None else r.depth_mm, r.peak_force_n, moment,
                          time.perf_counter() - t0, detail=r.detail, offset_mm=spec.offset_mm,
                          tilt_deg=spec.tilt_deg, realised=run.realised, peak_axis_torque_nm=axis)


def peak_torques(records) -> tuple[float, float]:
    """(the peak |M| at the sensor, what the cell's torque_limit bounds; the peak torque about the side's
    axis, the verb's signature) over a trial's cycles. The executor's one peak takes |M| in the guarded
    contact and the axis torque in the fastening cycles: two quantities, reported apart."""
    moment, axis = 0.0, 0.0
    for c in records:
        if c.get("event") != "cycle":
            continue
        if "sensor_m_nm" in c:                       # a fastening cycle: its wrench is in the side's frame
            moment = max(moment, c["sensor_m_nm"])
            axis = max(axis, abs(c["axis_torque_nm"]))
        else:                                        # the sensor's reading, moments about its origin
            moment = max(moment, math.hypot(*c["wrench"][3:]))
    return moment, axis


def run_trials(f: FasteningTrialFactory, trials: int, seed: int, lateral_mm: float = 1.0, tilt_deg: float = 1.0,
               workers: int = 1, progress: Optional[Callable] = None, engine=None) -> B.BenchReport:
    """`trials` seeded trials of the factory's task: the same seed, the same trials, whatever the workers."""
    from runtime.bench_engines import LocalEngine
    if trials < 1 or workers < 1:
        raise ValueError("need at least one trial and one worker")
    own = engine is None
    engine = engine or LocalEngine(min(workers, trials))
    cond = f.conditions()
    cond.update(lateral_mm=lateral_mm, tilt_deg=tilt_deg)
    specs = B.draw_trials(trials, seed, lateral_mm, tilt_deg, cond["grasp_axial_mm"], cond["fixture_mm"],
                          cond["fixture_deg"])
    t0 = time.perf_counter()
    outcomes = B.collect(engine, run_trial, [(f, s) for s in specs], progress, own)
    outcomes.sort(key=lambda o: o.index)
    stats = (B.summarise(f.verb, outcomes),)
    return B.BenchReport(seed, trials, lateral_mm, tilt_deg, engine.workers, {"verb": f.verb}, stats,
                         tuple(outcomes), time.perf_counter() - t0, cond)


def p99_sensor_moment_nm(report: B.BenchReport) -> float:
    """p99 of the trials' peak |M| at the sensor (what torque_limit bounds)."""
    return B.percentile([o.peak_torque_nm for o in report.outcomes], 99)


def p99_axis_torque_nm(report: B.BenchReport) -> float:
    """p99 of the trials' peak torque about the side's axis (the thread's, the bayonet's stop)."""
    return B.percentile([o.peak_axis_torque_nm for o in report.outcomes if o.peak_axis_torque_nm is not None], 99)


def format_report(report: B.BenchReport) -> str:
    """The insertion bench's table where its columns apply (no strategies, no commanded speeds in
    contact), with the peak torque about the axis for a verb whose signature is a torque, and |M| at
    the sensor beside it."""
    s = report.stats[0]
    torque = s.strategy in TORQUE_VERBS
    lines = [f"{report.trials} trials, seed {report.seed}, lateral ±{report.lateral_mm:g} mm, "
             f"tilt ±{report.tilt_deg:g}°, {report.workers} worker(s), {report.wall_s:.1f} s wall",
             B.format_conditions(report.conditions)]
    real = report.realised_summary()
    if real:
        lines.append("realised error: " + ", ".join(
            f"{k} [{v['min']:+.3f}, {v['max']:+.3f}] σ {v['std']:.3f}" for k, v in real.items()))
    lines.append(f"{'verb':<12} {'success':>8} {'95% CI':>15} {'median s':>9} {'p95 s':>7} {'p99 |F| N':>10}"
                 + f" {'p99 |M| N·m':>11}" + (f" {'p99 T N·m':>9}" if torque else "") + f" {'RTF':>6}")
    lines.append(f"{s.strategy:<12} {100 * s.success_rate:7.1f}% [{100 * s.ci_low:5.1f}, {100 * s.ci_high:5.1f}]% "
                 f"{s.median_time_s:9.2f} {s.p95_time_s:7.2f} {s.p99_peak_force_n:10.1f}"
                 + f" {p99_sensor_moment_nm(report):11.3f}"
                 + (f" {p99_axis_torque_nm(report):9.3f}" if torque else "") + f" {s.real_time_factor:6.1f}")
    if s.failures:
        lines.append(f"  {s.strategy} failures: " + ", ".join(f"{k} {v}" for k, v in s.failures.items()))
    return "\n".join(lines)

