"""`tal gspn PROGRAM`: the generalized stochastic Petri net of the station for a program (thesis ch. 6).

Builds the net from the compiled program's tasks (runtime.gspn.station), checks
its structure (reachability with priorities, boundedness, liveness, deadlocks,
P- and T-invariants), expands the deterministic and measured times into
Erlang-k phases, solves the CTMC for the station's throughput, cycle time,
utilisations and parts waiting, and reports the error against k.  Parameters
come from the plan and assumptions, or from measurements (--from-bench,
--from-trace), each with its source and sample size.

Exit codes: 0 the net is bounded, live and free of deadlocks; 1 the program
does not compile or its net deadlocks / is unbounded / not live; 2 usage.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from tal.cli import UsageError
from tal.cmd_common import compile_args, summary

HELP = "the Petri net of the station for a program: structure and performance"
DEFAULT_K = 16
MAX_K = 256


def add_arguments(parser):
    parser.add_argument("program", help="the TAL program (.tal), or - for standard input")
    parser.add_argument("--cell", metavar="PATH", help="cell model (TOML); overrides the program's CELL header")
    parser.add_argument("--from-bench", metavar="FILE.json", action="append", default=[],
                        help="calibrate the insertion from `tal bench --json` output (repeatable)")
    parser.add_argument("--strategy", help="--from-bench: the strategy to take (default admittance, else the first)")
    parser.add_argument("--from-trace", metavar="FILE.jsonl", action="append", default=[],
                        help="calibrate stage times and failures from `tal run --trace` traces (repeatable)")
    parser.add_argument("--erlang-k", type=int, default=DEFAULT_K, metavar="K",
                        help=f"Erlang phases for each deterministic transition (default {DEFAULT_K})")
    parser.add_argument("--k-table", default="1,2,4,8", metavar="K,K,...",
                        help="the k of the error table (K is always added; default 1,2,4,8)")
    parser.add_argument("--belt-capacity", type=int, default=None, metavar="N",
                        help="parts the conveyor holds (default: the cell model's [conveyor] capacity, else 1, assumed)")
    parser.add_argument("--des", type=float, metavar="SECONDS",
                        help="also simulate the net with its true laws for SECONDS of cell time (the reference)")
    parser.add_argument("--seed", type=int, default=1, help="--des: the simulation's seed")
    parser.add_argument("--pnml", metavar="OUT.pnml", help="write the Erlang-K net as PNML (ISO/IEC 15909-2)")
    parser.add_argument("--picture", metavar="OUT.png", help="draw the net (PNG or SVG)")
    parser.add_argument("--json", action="store_true", help="print the results as one JSON object")


class _Failure(Exception):
    def __init__(self, kind: str, message: str, code: int, diagnostics: list | None = None):
        super().__init__(message)
        self.kind, self.message, self.code, self.diagnostics = kind, message, code, diagnostics


def main(args) -> int:
    try:
        return _main(args)
    except (_Failure, UsageError) as exc:
        kind, msg, code = ((exc.kind, exc.message, exc.code) if isinstance(exc, _Failure) else ("usage", str(exc), 2))
        if args.json:
            # the common failure shape (tal check --format json) beside the command's own error object
            from tal.cmd_common import message_json
            diags = getattr(exc, "diagnostics", None) or [message_json(msg)]
            print(json.dumps({"ok": False, "diagnostics": diags, "error": {"kind": kind, "message": msg}}))
        print(f"tal gspn: error: {msg}", file=sys.stderr)
        return code


def _main(args) -> int:
    if args.erlang_k < 1:
        raise UsageError("--erlang-k must be at least 1")
    if args.erlang_k > MAX_K:
        raise UsageError(f"--erlang-k {args.erlang_k}: at most {MAX_K} phases (the error falls like 1/√k; "
                         "the CTMC grows with k)")
    if args.belt_capacity is not None and args.belt_capacity < 0:
        raise UsageError("--belt-capacity cannot be negative")
    if args.des is not None and not (args.des > 0 and math.isfinite(args.des)):
        raise UsageError("--des needs a positive number of seconds")
    try:
        ks = sorted({int(x) for x in args.k_table.split(",") if x.strip()} | {args.erlang_k})
    except ValueError:
        raise UsageError(f"--k-table: not a list of whole numbers: {args.k_table}") from None
    if ks[0] < 1 or ks[-1] > MAX_K:
        raise UsageError(f"--k-table: every k must be from 1 to {MAX_K}")
    for f in args.from_bench + args.from_trace:
        if not Path(f).is_file():
            raise UsageError(f"no such file: {f}")
    for out in (args.pnml, args.picture):
        if out and not Path(out).resolve().parent.is_dir():
            raise UsageError(f"cannot write {out}: no such folder")
    if args.picture and Path(args.picture).suffix.lower() not in (".png", ".svg"):
        raise UsageError("--picture: give a .png or .svg file name")

    comp = compile_args(args)
    if not comp.ok:
        raise _Failure("compile", summary(comp), 1, comp.diagnostics_json())
    assert comp.program is not None and comp.cell is not None and comp.plan is not None   # comp.ok

    from runtime.gspn import analysis, calibrate, params as gparams
    from runtime.trace import read_trace
    shapes, params = gparams.defaults(comp.plan)
    if not shapes:
        raise _Failure("model", f"{comp.file}: the program has no instruction: there is no station to model", 1)
    params, notes = gparams.from_cell(params, comp.cell)
    belt = getattr(comp.cell, "conveyor", None)
    if args.belt_capacity is not None:
        capacity, capacity_src = args.belt_capacity, "--belt-capacity"
    elif belt is not None and belt.given:
        capacity, capacity_src = belt.capacity, f"cell model {comp.cell.path}: [conveyor] capacity"
    else:
        capacity, capacity_src = 1, "assumed: parts are fed one at a time (§2.2); the cell model gives no capacity"
    try:
        for f in args.from_bench:
            data = _read_json(f)
            params, n = calibrate.from_bench(params, shapes, data, f, args.strategy)
            notes += n
        measured = None
        if args.from_trace:
            traces = [(f, read_trace(f)) for f in args.from_trace]
            params, n = calibrate.from_traces(params, shapes, traces)
            notes += n
            measured = calibrate.measured_cycles(traces)
    except calibrate.CalibrationError as exc:
        raise _Failure("calibration", str(exc), 2) from None
    if args.strategy and not args.from_bench:
        raise UsageError("--strategy chooses a strategy of --from-bench: give a bench file")

    study = analysis.make_study(shapes, params, capacity, Path(comp.file).stem or "station", notes)
    from runtime.gspn.ctmc import NoSteadyState
    from runtime.gspn.reach import StateSpaceTooLarge, TimelessTrap
    try:
        struct = analysis.structure(study)
        cyc = struct["cyclic"]
        healthy = cyc["bounded"] and not cyc["deadlocks"] and cyc["live"]
        perf, table, des = None, [], None
        if healthy:
            perf = analysis.performance(study, args.erlang_k)
            if args.des:
                des = analysis.reference_des(study, args.des, args.seed)
            table = analysis.erlang_table(study, ks, des["throughput_per_h"] if des else None)
    except StateSpaceTooLarge as exc:
        raise _Failure("analysis", f"the state space is too large (try a smaller --erlang-k): {exc}", 1) from None
    except (TimelessTrap, NoSteadyState) as exc:
        raise _Failure("analysis", str(exc), 1) from None
    out = {"ok": healthy, "program": comp.file, "cell": comp.cell.name, "tasks": [s.line for s in shapes],
           "belt_capacity": {"value": capacity, "source": capacity_src},
           "net": analysis.net_summary(study.net), "structure": struct,
           "parameters": [p.to_dict() for p in params.values()],
           "performance": perf, "erlang_error": {"reference": "des" if des else f"k = {ks[-1]}", "rows": table},
           "des": des, "measured": _against(measured, perf), "notes": notes}
    if args.pnml:
        from runtime.gspn.phases import erlang_net
        from runtime.gspn.pnml import to_pnml
        en, _ = erlang_net(study.net, args.erlang_k)
        Path(args.pnml).write_text(to_pnml(en, study.net), encoding="utf-8")
        out["pnml"] = args.pnml
    if args.picture:
        from runtime.gspn.draw import draw
        draw(study.net, args.picture, f"{comp.file}: the station's net (thesis ch. 6, Fig 6.2 rebuilt)")
        out["picture"] = args.picture
    if args.json:
        print(json.dumps(out, default=_num))
    else:
        print(_text(out, study))
    return 0 if healthy else 1


def _against(measured: dict | None, perf: dict | None) -> dict | None:
    """The traces' own throughput (`tal run --repeat N`), and the model's error against it."""
    if measured is None:
        return None
    out = {k: round(v, 4) if isinstance(v, float) else v for k, v in measured.items()}
    if perf:
        out["model_error_pct"] = round(100.0 * (perf["throughput_per_h"] / measured["throughput_per_h"] - 1.0), 3)
    return out


def _read_json(f: str):
    try:
        return json.loads(Path(f).read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise _Failure("calibration", f"{f}: not JSON ({exc})", 2) from None
    except OSError as exc:
        raise UsageError(f"cannot read {f}: {exc.strerror}") from None


def _num(x):
    v = float(x)
    return v if math.isfinite(v) else None


def _text(o: dict, study) -> str:
    n, s = o["net"], o["structure"]
    c = s["cyclic"]
    L = [f"{o['program']}: the station's net, {len(o['tasks'])} tasks (lines {', '.join(map(str, o['tasks']))}), "
         f"belt capacity {o['belt_capacity']['value']} ({o['belt_capacity']['source'].split(':')[0]})",
         f"net: {n['places']} places, {n['transitions']} transitions ({n['immediate']} immediate, {n['exponential']} "
         f"exponential, {n['deterministic']} deterministic, {n['measured_or_general']} measured): a {n['class']}",
         "structure of the closed cyclic net:",
         f"  {c['markings']} reachable markings ({c['tangible']} tangible, {c['vanishing']} vanishing); "
         f"{'bounded' + (' (safe)' if c['safe'] else '') if c['bounded'] else 'UNBOUNDED'}; "
         f"{'live' if c['live'] else 'NOT live'}; {'no deadlock' if not c['deadlocks'] else 'DEADLOCK'}; "
         f"{'reversible' if c['reversible'] else 'not reversible'}"]
    for d in c["deadlocks"]:
        L.append(f"  deadlock in {d['marking']}, reached by: {' '.join(d['sequence'])}")
    for u in c["unbounded"]:
        L.append(f"  place {u['place']} unbounded: {u['marking']}, reached by: {' '.join(u['sequence'])}")
    if c["dead_transitions"]:
        L.append(f"  never fire: {', '.join(c['dead_transitions'])}")
    if c["not_live"]:
        L.append(f"  not live: {', '.join(c['not_live'])}")
    pi, ti = s["p_invariants"], s["t_invariants"]
    L.append(f"  P-invariants: {pi['count']} minimal; "
             + ("every place covered: structurally bounded" if pi["covers_all_places"] else
                f"not covered: {', '.join(pi['uncovered'])}"))
    for y in pi["resources"]:
        L.append(f"    = 1: {y}")
    L.append(f"  T-invariants: {ti['count']} minimal; " + ("every transition covered" if ti["covers_all_transitions"]
                                                          else f"not covered: {', '.join(ti['uncovered'])}"))
    sp = s["single_product"]
    for t in sp["terminal"]:
        L.append(f"  single-product run: {sp['markings']} markings; ends in the intended terminal marking "
                 f"{t['name']} ({t['marking']}) after {len(t['sequence'])} firings")
    for d in sp["deadlocks"]:
        L.append(f"  single-product run DEADLOCKS in {d['marking']}, reached by: {' '.join(d['sequence'])}")
    p = o["performance"]
    if p:
        u = p["utilisation"]
        L += [f"performance (Erlang-{p['erlang_k']} CTMC, {p['ctmc_states']} tangible states, vanishing eliminated):",
              f"  throughput {p['throughput_per_h']:.3f} products/h, cycle time {p['cycle_time_s']:.2f} s",
              f"  utilisation: arm {100 * u['arm']:.1f} % (ROBSTATE ≠ ASMFREE), conveyor {100 * u['conveyor']:.1f} % "
              f"of its places, vision {100 * u['vision']:.1f} %",
              f"  mean parts waiting (presented, not yet grasped) {p['mean_parts_waiting']:.3f}; "
              f"on the belt being carried off {p['mean_parts_carried_off']:.3f}"]
        if o["des"]:
            d = o["des"]
            L.append(f"  DES of the true laws: {d['throughput_per_h']:.3f} ± {d['half_width_per_h']:.3f} products/h "
                     f"({100 * d['confidence']:.0f} %, {d['batches']} batches, {d['products']} products, seed {d['seed']})")
        m = o.get("measured")
        if m:
            L.append(f"  measured in the traces: {m['throughput_per_h']:.3f} products/h, cycle time {m['cycle_time_s']:.2f} s "
                     f"(sd {m['cycle_sd_s']:.2f} s, {m['cycles']} whole cycles); the model's error against it "
                     f"{m.get('model_error_pct', float('nan')):+.2f} %")
        ref = o["erlang_error"]["reference"]
        L.append(f"  Erlang-k error (deterministic transitions in k phases; against {'the DES' if ref == 'des' else ref}):")
        L.append("      k   states  products/h    error")
        for r in o["erlang_error"]["rows"]:
            L.append(f"    {r['k']:>3} {r['states']:>8} {r['throughput_per_h']:>11.3f} {r['error_pct']:>+8.3f} %")
        if p["phases"]:
            meas = sorted({f"{k}: {v}" for k, v in p["phases"].items() if v != p["erlang_k"]})
            if meas:
                L.append("  measured laws, phases matched to 1/CV²: " + ", ".join(meas))
    L.append("parameters (source; samples):")
    for q in o["parameters"]:
        val = (f"p = {q['probability']:.4g}" if "probability" in q else
               f"{q['distribution']} mean {q['mean_s']:.4g} s CV {q['cv']:.3g}")
        L.append(f"  {q['name']:<16} {val:<40} {q['source']}; n = {q['samples']}")
    for note in o["notes"]:
        L.append(f"note: {note}")
    for k in ("pnml", "picture"):
        if k in o:
            L.append(f"wrote {o[k]}")
    return "\n".join(L)
