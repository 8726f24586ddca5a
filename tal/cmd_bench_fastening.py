"""`tal bench PROGRAM --line N` of a fastening instruction (SCREW, FORCE_FIT, PEG_RETAIN, PUSH_TWIST):
seeded trials of the verb from the insertion bench's errors (runtime.fastening_bench)."""
from __future__ import annotations

import json
import os
import sys

from tal.cli import UsageError

VERBS = ("SCREW", "FORCE_FIT", "PEG_RETAIN", "PUSH_TWIST")

# the insertion bench's flags that a fastening verb has no use for, with their defaults: given, refused
_NOT_FOR_FASTENING = {"strategies": ("thesis,admittance", "a fastening verb has one way to run, no mating strategies"),
                      "strategy": (None, "a fastening verb has one way to run, no mating strategies"),
                      "yaw": (None, "a fastening verb's part is one part, with no pin pattern to turn"),
                      "cell_kind": ("sim", "the quasi-static cell models an insertion only"),
                      "rcc": ("cell", "the fastening contacts run with the cell model's compliance as it is"),
                      "plot": (None, "no bench plot of a fastening verb yet"),
                      "report": (None, "no bench report page of a fastening verb yet"),
                      "engine": ("local", "the fastening bench runs on this machine's pool"),
                      "address": (None, "the fastening bench runs on this machine's pool")}


def fastening_step(comp, line: int | None):
    """The plan's step of the fastening instruction on `line` (default: the first one), or None."""
    for step in comp.plan.steps:
        words = step.source.split()
        if words and words[0] in VERBS and (line is None or step.line == line):
            return step
    return None


def main(args, comp, step) -> int:
    from runtime import fastening_bench as FB
    from runtime.plan import Insert
    for k, (default, why) in _NOT_FOR_FASTENING.items():
        if getattr(args, k, default) != default:
            raise UsageError(f"--{k.replace('_', '-')}: not for {step.source.split()[0]} on line {step.line} ({why})")
    words = step.source.split()                 # VERB OBJ OBJ_SIDE FIT SIDE ...
    verb, obj, part_side, side = words[0], words[1], words[2], words[4]
    cell = comp.cell
    parts, host = [obj], None
    host_obj = cell.sides[side].obj
    if cell.objects[host_obj].location.kind != "fixed":      # a side on a part put in before (PEG1 for a clip)
        before = [p for p in comp.plan.primitives if isinstance(p, Insert) and p.obj == host_obj and p.line < step.line]
        if not before:
            raise UsageError(f"line {step.line}: {side} is on {host_obj}, which no earlier line puts in place")
        hole = before[-1].hole_side
        host = (host_obj, hole, cell.sides[hole].depth_mm)    # resting on the hole's floor, as it ends up
        parts.append(host_obj)
    sensor = cell.sensor
    low = 1.8 if sensor.kind == "fs6-120a" else 1.0
    if args.rate is not None and not low <= args.rate <= sensor.rate_hz:
        raise UsageError(f"--rate {args.rate:g}: the cell's sensor gives {low:g}..{sensor.rate_hz:g} Hz")
    rate = args.rate if args.rate is not None else (sensor.rate_hz if args.ideal else 0.0)
    factory = FB.FasteningTrialFactory(cell_path=os.path.abspath(comp.cell_path), step=step, verb=verb,
                                       sides=(part_side, side), parts=tuple(parts), host=host, rate_hz=rate,
                                       ideal_sensor=args.ideal or args.ideal_sensor)
    try:
        factory.conditions()
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    workers = min(args.workers, args.trials)
    print(f"bench: {args.trials} trials of {verb} on line {step.line} with {workers} worker"
          f"{'s' if workers > 1 else ''}", file=sys.stderr, flush=True)
    report = FB.run_trials(factory, args.trials, args.seed, args.lateral, args.tilt, workers)
    data = to_json(report, comp.file, step, verb, (part_side, side))
    if args.json:
        print(json.dumps(data))
    else:
        print(f"{comp.file} line {step.line}: {step.source.strip()}, on the sim cell")
        print(FB.format_report(report))
        print(f"simulator real-time factor {data['rtf']:.1f}x (simulated s per wall s in the workers)")
    return 0


def to_json(report, file: str, step, verb: str, sides: tuple) -> dict:
    """The insertion bench's JSON (tal.cmd_bench.to_json) where its fields apply, with the verb and torques."""
    from runtime import fastening_bench as FB
    from tal.cmd_bench import conditions_json, num
    s = report.stats[0]
    return {
        "program": file, "line": step.line, "verb": verb, "source": step.source.strip(),
        "part_side": sides[0], "side": sides[1], "cell": "sim", "trials": report.trials, "seed": report.seed,
        "lateral_mm": report.lateral_mm, "tilt_deg": report.tilt_deg, "workers": report.workers,
        "result": {"trials": s.trials, "successes": s.successes, "success_rate": num(s.success_rate),
                   "ci95": [num(s.ci_low), num(s.ci_high)], "median_time_s": num(s.median_time_s),
                   "p95_time_s": num(s.p95_time_s), "p99_peak_force_n": num(s.p99_peak_force_n),
                   "p99_peak_moment_nm": num(FB.p99_sensor_moment_nm(report)),
                   "p99_peak_axis_torque_nm": num(FB.p99_axis_torque_nm(report)), "failures": s.failures,
                   "rtf": num(s.real_time_factor), "sim_s": num(s.sim_s), "wall_worker_s": num(s.wall_s)},
        "rtf": num(s.real_time_factor), "wall_s": round(report.wall_s, 2),
        **conditions_json(report),
        "trials_detail": [{"index": o.index, "ok": o.ok, "failure": o.failure, "time_s": num(o.time_s),
                           "depth_mm": num(o.depth_mm), "peak_force_n": num(o.peak_force_n),
                           "peak_moment_nm": num(o.peak_torque_nm), "peak_axis_torque_nm": num(o.peak_axis_torque_nm),
                           "detail": o.detail,
                           "realised": {k: num(v) for k, v in o.realised.items()}}
                          for o in report.outcomes],
    }
