"""`tal bench PROGRAM`: Monte-Carlo trials of the program's insertion, strategies side by side.

Each trial starts the peg above the hole with a lateral error uniform in
±--lateral mm and a tilt uniform in ±--tilt degrees (about both axes of the
hole frame; what the 5-DOF arm cannot make is a tilt of the part in the
grasp), plus the cell model's grasp error along the part and fixture error,
the same draws for every strategy (a paired comparison), and runs the
strategy on the MuJoCo cell with the INSERT primitive's own thresholds.
By default the cell's real conditions: its sensor's noise and drift, and the
control loop at the rate its serial lines allow. --rate and --ideal change
them, and the output names what was changed.

`--engine ray` runs the trials on Ray (a local cluster, or --address ADDR);
`--campaign FILE.toml` runs a grid of them into a resumable JSONL results
file (runtime.campaign), and `tal bench report RESULTS.jsonl` summarises one.

`tal bench --compiler` measures the compiler instead (python -m tal.bench_compile).
"""
from __future__ import annotations

import json
import math
import os
import sys
import time

from runtime.bench_engines import ENGINES, EngineUnavailable
from tal.cli import UsageError
from tal.cmd_common import (compile_args, failure_json, json_failure, print_json, program_inputs,
                            refuse_input_as_output, summary)
from tal.argtypes import finite_float


HELP = "Monte Carlo benchmark of insertion strategies"


def add_arguments(parser):
    parser.add_argument("program", nargs="?",
                        help="a TAL program with at least one insertion; or `report` RESULTS.jsonl")
    parser.add_argument("results", nargs="?", help=argparse_suppress())
    parser.add_argument("--cell", metavar="PATH", help="cell model; overrides the program's CELL header")
    parser.add_argument("--line", type=int, help="the instruction to bench (default: the first insertion)")
    parser.add_argument("--trials", type=int, default=500, help="trials per strategy (default 500)")
    parser.add_argument("--strategies", default="thesis,admittance",
                        help="comma-separated strategy names (default thesis,admittance)")
    parser.add_argument("--strategy", help=argparse_suppress())
    parser.add_argument("--lateral", type=finite_float, default=1.0, help="lateral error range ± mm (default 1)")
    parser.add_argument("--tilt", type=finite_float, default=1.0, help="tilt range ± degrees (default 1)")
    parser.add_argument("--yaw", type=finite_float, default=None,
                        help="a pin pattern's yaw range ± degrees about the hole axis, in the grasp "
                             "(default: the part's vision noise_angle for MULT_PEG_IN_HOLE, 0 for one peg)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="worker processes (default: the cores)")
    parser.add_argument("--cell-kind", choices=("sim", "quasistatic"), default="sim",
                        help="sim: the MuJoCo cell (default); quasistatic: the fast analytic contact model")
    parser.add_argument("--rate", type=finite_float, metavar="HZ",
                        help="control loop rate (default: what the cell's serial lines allow, e.g. 18.6 Hz "
                             "for the thesis cell at 9600 baud); reported")
    parser.add_argument("--ideal", action="store_true",
                        help="IDEALISED: noise-free sensor and the loop at the sensor's data rate (the FS6-120A's 240 Hz; "
                             "named in the output)")
    parser.add_argument("--ideal-sensor", action="store_true", help="IDEALISED: noise-free, drift-free sensor only")
    parser.add_argument("--reduced", action="store_true",
                        help="the reduced scene: only the inserted part and the bench's hole cut (the other holes "
                             "solid); the same physics, faster; named in the output")
    parser.add_argument("--rcc", choices=("cell", "on", "off"), default="cell",
                        help="mount the cell model's remote-centre compliance ([rcc]): as its `fitted` says "
                             "(cell, the default), on, or off")
    parser.add_argument("--json", action="store_true", help="print the results as one JSON object")
    parser.add_argument("--plot", metavar="FILE.png", help="draw success rate and insertion time per strategy")
    parser.add_argument("--report", metavar="FILE.html",
                        help="an interactive page: success, times, peak forces, failures against the realised errors")
    parser.add_argument("--engine", choices=ENGINES, default="local",
                        help="local: this machine's process pool (default); ray: Ray tasks "
                             "(pip install -e '.[ray]')")
    parser.add_argument("--address", metavar="ADDR",
                        help="--engine ray: join the Ray cluster at ADDR (default: start one here with --workers CPUs)")
    parser.add_argument("--campaign", metavar="FILE.toml",
                        help="run a campaign's grid of trials into its JSONL results file (resumes what is done)")
    parser.add_argument("--where", action="append", default=[], metavar="KEY=VALUE",
                        help="report: only the trials with this key value (e.g. strategy=thesis); repeatable")
    parser.add_argument("--compiler", action="store_true", help="benchmark the compiler instead")
    parser.add_argument("--instructions", type=int, default=10000, help="--compiler: program size")


def argparse_suppress():
    import argparse
    return argparse.SUPPRESS


def main(args) -> int:
    if args.compiler:
        from tal import bench_compile
        return bench_compile.main(["--instructions", str(args.instructions)] + (["--json"] if args.json else []))
    if args.program == "report":
        return report_main(args)
    if args.results:
        raise UsageError(f"one program to bench, not also {args.results!r}")
    if args.where:
        raise UsageError("--where is for tal bench report")
    if args.address and args.engine != "ray":
        raise UsageError("--address is for --engine ray")
    if args.campaign:
        return campaign_main(args)
    if not args.program:
        raise UsageError("give a program to bench (or --campaign FILE, or --compiler)")
    if args.trials < 1 or args.workers < 1:
        raise UsageError("--trials and --workers must be at least 1")
    if args.lateral < 0 or args.tilt < 0 or (args.yaw is not None and args.yaw < 0):
        raise UsageError("--lateral, --tilt and --yaw are ranges: give them ≥ 0")
    if args.line is not None:                     # a fastening verb's line: its own bench
        fastening = _fastening_main(args)
        if fastening is not None:
            return fastening
    from runtime.control import STRATEGIES
    names = [s.strip().lower() for s in (args.strategy or args.strategies).split(",") if s.strip()]
    unknown = [n for n in names if n not in STRATEGIES]
    if unknown or not names:
        raise UsageError(f"unknown strategy {', '.join(unknown) or '(none)'}; known: {', '.join(sorted(STRATEGIES))}")

    if args.report:
        from pathlib import Path
        from tal.cmd_report import check_output
        check_output(Path(args.report))            # before the trials, not after them
    comp = compile_args(args)
    if not comp.ok:
        if args.json:
            print_json(failure_json(comp))
        print(summary(comp), file=sys.stderr)
        return 2
    assert comp.program is not None and comp.cell is not None and comp.plan is not None   # comp.ok
    refuse_input_as_output({"--plot": args.plot}, program_inputs(comp, args))
    from runtime.plan import Insert
    inserts = [p for p in comp.plan.primitives if isinstance(p, Insert)]
    if args.line is not None:
        inserts = [p for p in inserts if p.line == args.line]
    if not inserts:
        where = f" on line {args.line}" if args.line is not None else ""
        print(f"{comp.file}: no insertion{where} to bench (SIMP_PEG_IN_HOLE, MULT_PEG_IN_HOLE, or with --line a "
              f"SCREW, FORCE_FIT, PEG_RETAIN or PUSH_TWIST)", file=sys.stderr)
        json_failure(args, f"no insertion{where} to bench (SIMP_PEG_IN_HOLE, MULT_PEG_IN_HOLE, or with --line a "
                           f"SCREW, FORCE_FIT, PEG_RETAIN or PUSH_TWIST)", comp.file)
        return 2
    ins = inserts[0]
    yaw = _yaw_range(args, comp, ins)

    from runtime import bench
    from runtime.control.loop_rate import check_rate
    sensor = comp.cell.sensor
    if args.rate is not None:
        try:
            check_rate(comp.cell, args.rate)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    factory: bench.SimTrialFactory | bench.QuasiStaticTrialFactory
    if args.cell_kind == "sim":
        rate = args.rate if args.rate is not None else (sensor.rate_hz if args.ideal else 0.0)
        factory = bench.SimTrialFactory(cell_path=os.path.abspath(comp.cell_path), peg=ins.peg_side,
                                        hole_side=ins.hole_side, rate_hz=rate,
                                        ideal_sensor=args.ideal or args.ideal_sensor, reduced=args.reduced,
                                        rcc={"cell": None, "on": True, "off": False}[args.rcc])
        try:
            factory.conditions()
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    else:
        if args.rate is not None or args.ideal or args.ideal_sensor or args.rcc != "cell" or args.reduced:
            raise UsageError("--rate, --ideal, --reduced and --rcc apply to the sim cell; the quasi-static cell has its own fixed model")
        factory = bench.QuasiStaticTrialFactory()
    from runtime.control import cannot_run
    for n in names:
        why = cannot_run(n, comp.cell.robot)
        if why:
            raise UsageError(f"--strategies {n}: {why}; bench admittance or thesis on this cell")
    total = args.trials * len(names)
    workers = min(args.workers, total)
    strategies = _strategies(names, comp.cell)
    engine = _engine(args, workers)              # before the estimate: a missing Ray says so at once
    try:
        est = bench.estimate(factory, ins, strategies, args.trials, args.seed, args.lateral, args.tilt, workers)
    except BaseException:
        engine.close()
        raise
    print(announce(est, names), file=sys.stderr, flush=True)
    progress = _Progress(total, sys.stderr)
    try:
        report = bench.run_trials(factory, ins, strategies, trials=args.trials, seed=args.seed,
                                  lateral_mm=args.lateral, tilt_deg=args.tilt, workers=workers, progress=progress,
                                  engine=engine, yaw_deg=yaw)
    except EngineUnavailable as exc:
        raise UsageError(str(exc)) from None
    finally:
        progress.done()
        engine.close()
    _say_mismatches(engine)
    data = to_json(report, comp.file, ins, args.cell_kind)
    data["engine"] = engine.describe()
    # the [strategies.NAME] tables of the cell model in force (they change what the trials do)
    data["strategy_params"] = {n: comp.cell.strategies[n] for n in names if n in comp.cell.strategies}
    if args.plot:
        from tal.plots import plot_bench
        plot_bench(data, args.plot)
    if args.report:
        _write_report(report, data, args.report)
    if args.json:
        print(json.dumps(data))
    else:
        print(f"{comp.file} line {ins.line}: {ins.obj} {ins.peg_side} into {ins.hole_side}, depth {ins.depth_mm:g} mm, "
              f"on the {args.cell_kind} cell")
        print(bench.format_report(report))
        for n, table in data["strategy_params"].items():
            print(f"{n}: the cell model's [strategies.{n}]: " + ", ".join(f"{k} = {v:g}" for k, v in table.items()))
        print(f"simulator real-time factor {data['rtf']:.1f}x (simulated s per wall s in the workers)")
    return 0


def _fastening_main(args) -> int | None:
    """The bench of a SCREW, FORCE_FIT, PEG_RETAIN or PUSH_TWIST on --line (None: no such line)."""
    from tal import cmd_bench_fastening as F
    comp = compile_args(args)
    if not comp.ok:
        return None                               # the insertion bench's path reports it
    assert comp.plan is not None
    step = F.fastening_step(comp, args.line)
    return None if step is None else F.main(args, comp, step)


def _yaw_range(args, comp, ins) -> float:
    """One peg has no yaw; a pin pattern's is the vision's angle error unless --yaw says."""
    if ins.pins < 2:
        if args.yaw:
            raise UsageError(f"--yaw: line {ins.line} inserts one peg, which has no yaw about the hole axis")
        return 0.0
    if args.yaw is not None:
        return float(args.yaw)
    return float(comp.cell.objects[ins.obj].location.noise_deg)


def announce(est, names: list[str]) -> str:
    """The line printed before the trials start: how many, and about how long."""
    each = ", ".join(f"{n} {est.trial_s.get(n, 0.0):.1f} s" for n in names)
    return (f"bench: {len(names)} × {est.trials} trials ({', '.join(names)}), about {_duration(est.total_s())} "
            f"with {est.workers} worker{'s' if est.workers > 1 else ''} on this machine ({est.parallel:.1f} cores free; "
            f"an estimate, from one "
            f"calibration trial each: {each}; failing trials take longer)")


def _duration(s: float) -> str:
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def num(x):
    """A JSON number: 4 decimals, None for a missing or NaN figure (JSON has no NaN)."""
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else round(float(x), 4)


def conditions_json(report) -> dict:
    """What every bench's JSON states beside its results: the conditions, the errors asked and
    the errors the trials really started from."""
    return {
        "conditions": report.conditions,
        "asked": {"lateral_mm": report.lateral_mm, "tilt_deg": report.tilt_deg,
                  "grasp_axial_mm": report.conditions.get("grasp_axial_mm", 0.0),
                  "fixture_mm": report.conditions.get("fixture_mm", 0.0),
                  "fixture_deg": report.conditions.get("fixture_deg", 0.0)},
        "realised": {k: {kk: num(vv) for kk, vv in v.items()} for k, v in report.realised_summary().items()},
    }


def to_json(report, file: str, ins, cell_kind: str) -> dict:
    sim_s = sum(s.sim_s for s in report.stats)
    wall_s = sum(s.wall_s for s in report.stats)
    return {
        "program": file, "line": ins.line, "peg_side": ins.peg_side, "hole_side": ins.hole_side,
        "depth_mm": ins.depth_mm, "cell": cell_kind, "trials": report.trials, "seed": report.seed,
        "lateral_mm": report.lateral_mm, "tilt_deg": report.tilt_deg,
        "yaw_deg": report.conditions.get("yaw_deg", 0.0), "workers": report.workers,
        "strategies": [{"name": s.strategy, "trials": s.trials, "successes": s.successes,
                        "success_rate": num(s.success_rate), "ci95": [num(s.ci_low), num(s.ci_high)],
                        "median_time_s": num(s.median_time_s), "p95_time_s": num(s.p95_time_s),
                        "p99_peak_force_n": num(s.p99_peak_force_n), "failures": s.failures,
                        "rtf": num(s.real_time_factor), "sim_s": num(s.sim_s), "wall_worker_s": num(s.wall_s),
                        "max_axial_speed_mm_s": num(s.max_axial_speed_mm_s),
                        "max_lateral_speed_mm_s": num(s.max_lateral_speed_mm_s)}
                       for s in report.stats],
        "rtf": num(sim_s / wall_s) if wall_s > 0 else None,
        "wall_s": round(report.wall_s, 2),
        **conditions_json(report),
        "speed_limit_mm_s": ins.speed_mm_s,
        "trials_detail": [{"strategy": o.strategy, "index": o.index, "ok": o.ok, "failure": o.failure,
                           "time_s": num(o.time_s), "peak_force_n": num(o.peak_force_n),
                           "max_axial_speed_mm_s": num(o.max_axial_speed_mm_s),
                           "max_lateral_speed_mm_s": num(o.max_lateral_speed_mm_s),
                           "realised": {k: num(v) for k, v in o.realised.items()}}
                          for o in report.outcomes],
    }


def _write_report(report, data: dict, path: str) -> None:
    from tal.report.bench import bench_page
    try:
        with open(path, "w", encoding="utf-8") as f:
            f.write(bench_page(report, data))
    except OSError as exc:
        raise UsageError(f"cannot write {path}: {exc.strerror}") from None
    print(f"report: {path} ({os.path.getsize(path) / 1e6:.1f} MB)", file=sys.stderr)


def _strategies(names, cell) -> list:
    """The strategies by name, each with its [strategies.NAME] table of the cell model (if any)."""
    from runtime.control.strategy_params import configured
    return [configured(n, cell.strategies.get(n)) if n in cell.strategies else n for n in names]


def _engine(args, workers: int):
    """The engine the flags ask for; one line and exit 2 when it cannot run here."""
    from runtime.bench_engines import make_engine
    try:
        engine = make_engine(args.engine, workers, args.address)
    except EngineUnavailable as exc:
        raise UsageError(str(exc)) from None
    if engine.name != "local":
        print(f"bench: engine {engine.describe()}", file=sys.stderr, flush=True)
    return engine


def _say_mismatches(engine) -> None:
    """A mixed cluster: say which workers ran other versions (their trials may differ bit for bit)."""
    if engine.mismatches:
        kinds = {json.dumps(fp, sort_keys=True) for _, fp in engine.mismatches}
        print(f"bench: warning: {len(engine.mismatches)} trials ran on workers whose versions differ from this "
              f"machine's ({'; '.join(sorted(kinds))}); their results may not be bit-identical", file=sys.stderr)


def compile_insertion(args, line, purpose: str):
    """The compiled args.program and its insertion on `line` (default: the first);
    (None, None) when it does not compile (its problems are on stderr)."""
    from runtime.plan import Insert
    comp = compile_args(args)
    if not comp.ok:
        print(summary(comp), file=sys.stderr)
        return None, None
    assert comp.program is not None and comp.cell is not None and comp.plan is not None   # comp.ok
    inserts = [p for p in comp.plan.primitives if isinstance(p, Insert) and (line is None or p.line == line)]
    if not inserts:
        raise UsageError(f"{comp.file}: no insertion{' on line %d' % line if line else ''} to {purpose}")
    return comp, inserts[0]


# The flags a campaign file or a report does not take, with their defaults: given, they are refused,
# not ignored.
_BENCH_ONLY = {"trials": 500, "strategies": "thesis,admittance", "strategy": None, "lateral": 1.0, "tilt": 1.0,
               "seed": 1, "cell_kind": "sim", "rate": None, "ideal": False, "ideal_sensor": False, "line": None,
               "report": None, "rcc": "cell"}


def _refuse_flags(args, what: str, also: dict) -> None:
    given = [k for k, v in {**_BENCH_ONLY, **also}.items() if getattr(args, k, v) != v]
    if given:
        flags = ", ".join("--" + k.replace("_", "-") for k in given)
        raise UsageError(f"{flags}: not for {what} (a campaign file sets its own trials and conditions)")


def campaign_main(args) -> int:
    from runtime import bench, campaign as C
    if args.program:
        raise UsageError("--campaign names its program; give no program on the command line")
    _refuse_flags(args, "--campaign", {"json": False, "plot": None, "where": []})
    try:
        camp = C.load_campaign(args.campaign)
    except C.CampaignError as exc:
        raise UsageError(str(exc)) from None
    if not os.path.exists(camp.program):
        raise UsageError(f"{args.campaign}: campaign.program: no such program file: {camp.program}")
    args.program = camp.program
    comp, ins = compile_insertion(args, camp.line, "bench")
    if comp is None:
        return 2
    base = bench.SimTrialFactory(cell_path=os.path.abspath(comp.cell_path), peg=ins.peg_side,
                                 hole_side=ins.hole_side, ideal_sensor=camp.ideal_sensor,
                                 reduced=camp.reduced, rcc=camp.rcc).with_contents()
    try:
        C.check_cells(camp, base)
        head = C.header(camp, comp.text, base.text(), base.conditions())
    except C.CampaignError as exc:
        raise UsageError(str(exc)) from None
    try:
        done = C.done_keys(camp.results, head)       # a mismatched file is refused before Ray starts
    except C.CampaignError as exc:
        raise UsageError(str(exc)) from None
    engine = _engine(args, min(args.workers, camp.size()))
    progress = _Progress(max(1, camp.size() - len(done)), sys.stderr)
    print(f"campaign: {camp.size()} trials ({len(camp.cells())} grid cells × {len(camp.seeds)} seeds × "
          f"{len(camp.strategies)} strategies × {camp.trials}), {len(done)} already in {camp.results}; "
          f"{engine.describe()}", file=sys.stderr, flush=True)
    try:
        ran, skipped = C.run_campaign(camp, base, ins, engine, head, progress=progress,
                                      strategy_objects=dict(zip(camp.strategies, _strategies(camp.strategies, comp.cell))))
    except C.CampaignError as exc:
        raise UsageError(str(exc)) from None
    except EngineUnavailable as exc:
        raise UsageError(f"{exc}; the trials done so far are in {camp.results}: run again to resume") from None
    finally:
        progress.done()
        engine.close()
    _say_mismatches(engine)
    print(f"campaign: {ran} trials run, {skipped} were done; results in {camp.results}", file=sys.stderr)
    print(f"report: tal bench report {camp.results}", file=sys.stderr)
    return 0


def report_main(args) -> int:
    from runtime import campaign as C
    from runtime import campaign_report as R
    _refuse_flags(args, "tal bench report", {"campaign": None, "engine": "local", "address": None, "cell": None})
    if not args.results:
        raise UsageError("tal bench report RESULTS.jsonl: give the results file of a campaign")
    if not os.path.exists(args.results):
        raise UsageError(f"no such results file: {args.results}")
    where = {}
    for w in args.where:
        k, eq, v = w.partition("=")
        if not eq or not k:
            raise UsageError(f"--where {w!r}: give KEY=VALUE (e.g. strategy=thesis)")
        where[k.strip()] = v.strip()
    try:
        head, rows = C.read_results(args.results)
    except C.CampaignError as exc:
        raise UsageError(str(exc)) from None
    chosen = R.select(rows, where)
    if not chosen:
        raise UsageError(f"{args.results}: no trials{' with ' + ', '.join(args.where) if where else ''}")
    assert head is not None              # read_results gives trials only after a header
    if args.plot:
        from tal.plots import plot_campaign
        refuse_input_as_output({"--plot": args.plot}, [args.results])
        plot_campaign(chosen, args.plot, cell_values=R.cell_values(head))
    if args.json:
        print(json.dumps({"header": head, "trials": len(chosen), "cells": R.summarise_rows(chosen)}))
    else:
        print(R.format_table(head, chosen))
    return 0


class _Progress:
    """A progress line on stderr (redrawn) when it is a terminal; a line every 10 % otherwise:
    trials done, the rate, the time left, and the running success rate of each strategy."""

    def __init__(self, total: int, stream):
        self.total, self.n, self.ok, self.stream = total, 0, 0, stream
        self.tty = hasattr(stream, "isatty") and stream.isatty()
        self.t0 = time.perf_counter()
        self._next = 0.1
        self.per: dict = {}                 # strategy -> [successes, trials]

    def __call__(self, outcome):
        self.n += 1
        self.ok += bool(outcome.ok)
        s = self.per.setdefault(outcome.strategy, [0, 0])
        s[0] += bool(outcome.ok)
        s[1] += 1
        frac = min(1.0, self.n / self.total)
        spent = time.perf_counter() - self.t0
        eta = spent / frac * (1 - frac)
        rate = self.n / spent if spent > 0 else 0.0
        each = ", ".join(f"{k} {100 * a / b:.0f}%" for k, (a, b) in self.per.items())
        text = f"{self.n}/{self.total} trials, {self.ok} ok, {rate:.2f} trials/s, ~{_duration(eta)} left ({each})"
        if self.tty:
            bar = "#" * int(30 * frac)
            self.stream.write(f"\r[{bar:<30}] {text} ")
            self.stream.flush()
        elif frac >= self._next - 1e-9:
            self.stream.write(f"bench: {text}\n")
            self.stream.flush()
            while self._next <= frac + 1e-9:
                self._next += 0.1

    def done(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
