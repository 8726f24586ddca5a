"""`tal tune PROGRAM --param STRATEGY.PARAM=LO:HI ...`: search a strategy's parameters on bench trials.

Every point runs the same --trials-per-point trials of the program's insertion
(as `tal bench` does, on the same engines); Optuna's TPE sampler proposes the
points (runtime.tuning). Best: the highest 95 % Wilson lower bound of success,
then the lowest median time. The winner and the cell's present values are then
run on fresh trials, and that is the result reported. --write puts the winner
into the cell model's [strategies.NAME] table.
"""
from __future__ import annotations

import json
import math
import os
import sys

from runtime.bench_engines import EngineUnavailable
from tal.argtypes import finite_float
from tal.cli import UsageError

HELP = "tune a strategy's parameters on bench trials"


def add_arguments(parser):
    parser.add_argument("program", help="a TAL program with at least one insertion")
    parser.add_argument("--cell", metavar="PATH", help="cell model; overrides the program's CELL header")
    parser.add_argument("--line", type=int, help="the instruction to tune on (default: the first insertion)")
    parser.add_argument("--param", action="append", required=True, metavar="STRATEGY.PARAM=LO:HI",
                        help="a range to search, e.g. thesis.mx_th_nm=0.005:0.05 (repeatable, one strategy)")
    parser.add_argument("--trials-per-point", type=int, default=20, metavar="K", help="trials per point (default 20)")
    parser.add_argument("--points", type=int, default=12, help="points to try (default 12)")
    parser.add_argument("--retest", type=int, metavar="N", help="fresh trials for the winner and the defaults (default 2K)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--lateral", type=finite_float, default=1.0, help="lateral error range ± mm (default 1)")
    parser.add_argument("--tilt", type=finite_float, default=1.0, help="tilt range ± degrees (default 1)")
    parser.add_argument("--rate", type=finite_float, metavar="HZ", help="control loop rate (default: the cell's lines)")
    parser.add_argument("--reduced", action="store_true", help="the reduced scene: only the bench's hole cut (faster)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--engine", choices=("local", "ray"), default="local")
    parser.add_argument("--address", metavar="ADDR", help="--engine ray: join the cluster at ADDR")
    parser.add_argument("--write", action="store_true", help="write the winner into the cell model's [strategies.NAME]")
    parser.add_argument("--json", action="store_true")


def main(args) -> int:
    from runtime import bench, tuning
    try:
        ranges = [tuning.parse_range(p) for p in args.param]
    except tuning.TuneError as exc:
        raise UsageError(str(exc)) from None
    if len({r.strategy for r in ranges}) > 1:
        raise UsageError(f"tune one strategy at a time, not {', '.join(sorted({r.strategy for r in ranges}))}")
    if args.trials_per_point < 1 or args.points < 1 or args.workers < 1 or (args.retest is not None and args.retest < 1):
        raise UsageError("--trials-per-point, --points, --retest and --workers must be at least 1")
    if args.address and args.engine != "ray":
        raise UsageError("--address is for --engine ray")
    if args.rate is not None and not 1.8 <= args.rate <= 240.0:
        raise UsageError(f"--rate {args.rate:g}: the FS6-120A's data rate is 1.8..240 Hz")
    try:
        import optuna  # noqa: F401
    except ImportError:
        raise UsageError("tal tune needs Optuna, an optional extra: pip install -e '.[tune]'") from None
    from tal.cmd_bench import _engine, _say_mismatches, compile_insertion
    comp, ins = compile_insertion(args, args.line, "tune on")
    if comp is None:
        return 2
    strategy = ranges[0].strategy
    factory = bench.SimTrialFactory(cell_path=os.path.abspath(comp.cell_path), peg=ins.peg_side,
                                    hole_side=ins.hole_side, rate_hz=args.rate or 0.0, reduced=args.reduced)
    try:
        cond = factory.conditions()
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    engine = _engine(args, args.workers)
    print(f"tune: {strategy}, {args.points} points × {args.trials_per_point} trials on {comp.file} line {ins.line}, "
          f"then {args.retest or 2 * args.trials_per_point} fresh trials each for the winner and the present values; "
          f"{engine.describe()}; {bench.format_conditions(cond)}", file=sys.stderr, flush=True)

    def said(k, p):
        vals = ", ".join(f"{n} {v:.4g}" for n, v in p.values.items())
        print(f"tune: point {k + 1}/{args.points}: {vals}: {p.successes}/{p.trials} ok, "
              f"Wilson low {100 * p.ci_low:.1f}%, median {_s(p.median_time_s)}", file=sys.stderr, flush=True)
    try:
        result = tuning.tune(factory, ins, ranges, args.trials_per_point, args.points, args.seed, engine,
                             args.lateral, args.tilt, args.retest, comp.cell.strategies.get(strategy), said)
    except (tuning.TuneError, EngineUnavailable) as exc:
        raise UsageError(str(exc)) from None
    finally:
        engine.close()
    _say_mismatches(engine)
    rows = _compare(result, ins)
    if args.write:
        _write(comp, strategy, result)
    if args.json:
        print(json.dumps(_json(result, rows, comp, ins, cond)))
        return 0
    b, r, d = result.best, result.retest, result.default_retest
    assert b is not None and r is not None and d is not None    # tune() sets them all
    print(f"{comp.file} line {ins.line}: {strategy} tuned on {args.points} points × {b.trials} trials")
    print(f"best point: {_point(b)}")
    print(f"re-test on {r.trials} fresh trials (seed {args.seed} + {tuning.RETEST_SEED_OFFSET}):")
    print(f"  tuned    {_point(r)}")
    print(f"  present  {_point(d)}")
    print(f"{'parameter':<16} {'tuned':>10} {'present':>10}  source of the present value")
    for name, tuned, present, source in rows:
        print(f"{name:<16} {tuned:10.4g} {present:10.4g}  {source}")
    print("\n".join(["[strategies." + strategy + "]"] + [f"{k} = {v:.6g}" for k, v in b.values.items()]))
    return 0


def _s(t: float) -> str:
    return "-" if math.isnan(t) else f"{t:.2f} s"


def _point(p) -> str:
    vals = ", ".join(f"{n} {v:.4g}" for n, v in p.values.items()) or "(the present values)"
    return (f"{vals}: {p.successes}/{p.trials} ok, 95% CI [{100 * p.ci_low:.1f}, {100 * p.ci_high:.1f}]%, "
            f"median {_s(p.median_time_s)}")


def _compare(result, ins) -> list:
    """Each tuned parameter: the tuned value, the present one and where it comes from
    (the cell's [strategies] table, the plan's eq. 3.3-3.4 thresholds, or the strategy's default)."""
    from runtime import tuning
    from runtime.control.strategy_params import own_fields
    out = []
    for name, v in result.best.values.items():
        if name in result.base_table:
            present, source = result.base_table[name], f"[strategies.{result.strategy}] of the cell model"
        elif tuning.plan_value(ins, name) is not None:
            present, source = tuning.plan_value(ins, name), "the plan (eq. 3.3-3.4 from the cell's parts, or the instruction)"
        else:
            present, source = own_fields(result.strategy)[name], "the strategy's default"
        out.append((name, float(v), float(present), source))
    return out


def _write(comp, strategy, result) -> None:
    from runtime import cellmodel, tuning
    path = comp.cell_path
    with open(path, encoding="utf-8") as f:
        text = f.read()
    r = result.retest
    note = (f"tal tune: {r.successes}/{r.trials} ok on fresh trials, "
            f"95% CI [{100 * r.ci_low:.1f}, {100 * r.ci_high:.1f}]%")
    new = tuning.write_table(text, strategy, result.best.values, note)
    try:
        cell = cellmodel.loads_cell(new, path)
    except cellmodel.CellModelError as exc:
        raise UsageError(f"{path}: the tuned table would not parse ({exc}); not written") from None
    if any(cell.strategies.get(strategy, {}).get(k) != v for k, v in result.best.values.items()):
        raise UsageError(f"{path}: [strategies.{strategy}] could not be written in place; not written")
    with open(path, "w", encoding="utf-8") as f:
        f.write(new)
    print(f"tune: wrote [strategies.{strategy}] into {path}", file=sys.stderr)


def _json(result, rows, comp, ins, cond) -> dict:
    def pt(p):
        return {"values": p.values, "trials": p.trials, "successes": p.successes,
                "ci95": [p.ci_low, p.ci_high],
                "median_time_s": None if math.isnan(p.median_time_s) else p.median_time_s}
    return {"program": comp.file, "line": ins.line, "strategy": result.strategy, "conditions": cond,
            "points": [pt(p) for p in result.points], "best": pt(result.best),
            "retest": pt(result.retest), "present_retest": pt(result.default_retest),
            "compare": [{"param": n, "tuned": t, "present": p, "source": s} for n, t, p, s in rows]}
