"""`tal run PROGRAM`: compile, check the whole plan against the backend, then execute it.

Nothing moves until the program is clean and every instruction is executable
on the chosen backend. One result line per instruction, then a summary.
Exit 0 when every task ended ASMFREE, 1 when one failed, 2 for usage or
compile errors, 130 after Ctrl-C and 143 after SIGTERM (the trace then ends
with the task's result, failure "interrupted" or "terminated"; the arm holds
after its current MOVE). The task scheduler (runtime/scheduler) dispatches the
tasks: after a failed try the cell is put back in a safe state
(Executor.recover) and the task is rescheduled while it has tries left
(MAXTRY, the cell's max_tries); after its last, --on-failure says whether the
run stops or skips what depends on it. --repeat N assembles N products with a
timed changeover between them; --inject makes a fault on purpose.
"""
from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from runtime.cellmodel import ON_FAILURE
from tal.argtypes import finite_float
from tal.cli import UsageError
from tal.cmd_common import (add_program_arguments, compile_args, failure_json, json_failure, message_json,
                            print_json, program_inputs, refuse_input_as_output, summary)
from tal import viewing

HELP = "run a program on the simulator or on serial devices"


def add_arguments(parser):
    add_program_arguments(parser)
    add_backend_arguments(parser)
    parser.add_argument("--trace", metavar="FILE", help="write the run's trace here (JSON lines, flushed as written)")
    parser.add_argument("--json", action="store_true", help="print the results as one JSON object")
    parser.add_argument("--render", metavar="FILE",
                        help="record the simulated cell offscreen: FILE.png (six frames) or FILE.gif (an animation)")
    parser.add_argument("--plot", metavar="FILE.png", nargs="?", const="",
                        help="after the run, plot each insertion's forces (default file: the trace's name .png)")
    parser.add_argument("--on-failure", choices=ON_FAILURE, default=None,
                        help="after a task's last failed try: stop the run, or skip the tasks that depend on it "
                             "(default: the cell model's [defaults] on_failure)")
    parser.add_argument("--repeat", type=_products, default=1, metavar="N",
                        help="assemble N products in a row, with a timed unload + set-up between them")
    parser.add_argument("--inject", action="append", default=[], metavar="LINE:KIND[@CYCLES][:TRIES]",
                        help="inject a fault on purpose (objfail or matfail) into the tries of the task on LINE "
                             "(default: its first try), e.g. 7:matfail or 7:objfail:1,2")
    viewing.add_arguments(parser)


MAX_PRODUCTS = 10000


def _products(text: str) -> int:
    import argparse
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if not 1 <= n <= MAX_PRODUCTS:
        raise argparse.ArgumentTypeError(f"{n} is not from 1 to {MAX_PRODUCTS}")
    return n


def add_backend_arguments(parser):
    parser.add_argument("--backend", choices=("sim", "serial", "fake"), default="sim",
                        help="sim: the MuJoCo cell; serial: the SIR-1 and FS6-120A (or their emulators); fake: "
                             "runtime/fake_backend.py, no dynamics, no contact (a fast dry run of the executor)")
    parser.add_argument("--arm", metavar="URL", help="serial backend: the SIR-1 (a tty, socket://host:port, loop://)")
    parser.add_argument("--sensor", metavar="URL", help="serial backend: the FS6-120A")
    parser.add_argument("--presenter", metavar="URL",
                        help="serial backend: the conveyor's REQ/GNT line (default: DIR/present beside "
                             "an emulator's DIR/sir1, else the cell model's nominal poses)")
    parser.add_argument("--seed", type=int, default=0, help="simulator seed (same seed, same results)")
    parser.add_argument("--ideal-sensor", action="store_true",
                        help="IDEALISED, simulator only: a noise-free, drift-free force sensor (by default the "
                             "sensor has the cell model's noise and drift)")
    parser.add_argument("--rate", type=finite_float, metavar="HZ",
                        help="simulator only: the control loop's rate (default: what the cell's serial lines allow, "
                             "as tal bench: 18.6 Hz for the thesis cell at 9600/9600 baud; the UR5e's 500 Hz); "
                             "IDEALISED when above what the lines allow; reported in the output and the trace")
    parser.add_argument("--strategy", metavar="NAME",
                        help="force-control strategy for insertions that do not name one (thesis, admittance, wrist; "
                             "default: the cell model's [defaults] strategy, else admittance)")


def make_backend(args, model):
    """The cell behind the executor, as the command line asks for it."""
    if args.strategy is not None:
        from runtime.control import STRATEGIES
        if args.strategy.lower() not in STRATEGIES:
            raise UsageError(f"unknown strategy {args.strategy!r}; known: {', '.join(sorted(STRATEGIES))}")
        from runtime.control import cannot_run
        why = cannot_run(args.strategy, model.robot)
        if why:
            raise UsageError(f"--strategy {args.strategy}: {why}; give admittance or thesis on this cell")
    if args.backend != "serial" and (args.arm or args.sensor or args.presenter):
        raise UsageError("--arm, --sensor and --presenter are for --backend serial")
    if args.rate is not None and args.backend != "sim":
        raise UsageError(f"--rate is for --backend sim: the {args.backend} cell's loop runs at the rate its "
                         f"{'lines allow' if args.backend == 'serial' else 'script gives'}")
    if args.backend == "sim":
        from runtime.control.loop_rate import check_rate
        from runtime.sim.backend import SimBackend
        if args.rate is not None:
            try:
                check_rate(model, args.rate)
            except ValueError as exc:
                raise UsageError(str(exc)) from None
        return SimBackend(model, seed=args.seed, ideal_sensor=args.ideal_sensor, rate_hz=args.rate or 0.0)
    if args.backend == "fake":                  # scripted readings: no noise to switch off
        from runtime.fake_backend import FakeBackend
        return FakeBackend(model)
    if args.ideal_sensor:
        raise UsageError("--ideal-sensor is for --backend sim: a real sensor's noise cannot be switched off")
    if not (args.arm and args.sensor):
        raise UsageError("--backend serial needs --arm URL and --sensor URL")
    from runtime.devices.backend import SerialBackend
    # the lines at the cell model's [lines] speeds: the loop the sim backend and the bench run at too
    return SerialBackend(model, arm_url=args.arm, sensor_url=args.sensor, presenter_url=args.presenter,
                         arm_baud=int(model.lines.arm_baud), sensor_rate=int(model.lines.sensor_baud))


def open_failure(args, exc) -> str:
    """Why the cell did not open, and, for a serial device that is not there, how to get one."""
    text = f"cannot open the {args.backend} cell: {exc}"
    if args.backend == "serial":
        missing = [f"{what} {url}" for what, url in (("--arm", args.arm), ("--sensor", args.sensor),
                                                     ("--presenter", args.presenter))
                   if url and "://" not in url and not Path(url).exists()]
        if missing:
            text += (f"\n  no such device: {', '.join(missing)}. No hardware? Start the emulators in another "
                     f"terminal: tal emulate --link-dir DIR, then --arm DIR/sir1 --sensor DIR/fs6")
    return text


def result_line(r) -> str:
    parts = [f"line {r.line:<3d}", f"{r.robstate:7s}", f"{r.time_s:7.2f} s"]
    if r.depth_mm is not None:
        parts.append(f"depth {r.depth_mm:6.2f} mm")
    parts.append(f"peak {r.peak_force_n:6.1f} N {r.peak_torque_nm:6.3f} N·m")
    corr = ", ".join(f"{k} {v}" for k, v in r.corrections.items() if v)
    if corr:
        parts.append(f"corrections: {corr}")
    if r.strategy:
        parts.append(f"[{r.strategy}]")
    if r.failure:
        parts.append(f"— {r.failure}: {r.detail}")
    return "  ".join(parts) + f"   {r.source}"


def main(args) -> int:
    comp = compile_args(args)
    if not comp.ok:
        if args.json:
            print_json(failure_json(comp))
        print(summary(comp), file=sys.stderr)
        return 2
    refuse_input_as_output({"--trace": args.trace, "--render": args.render, "--plot": args.plot},
                           program_inputs(comp, args))
    if args.render and args.backend != "sim":
        raise UsageError("--render needs --backend sim")
    if args.repeat > 1 and args.backend != "sim":
        raise UsageError(f"--repeat needs an unload + set-up operation between products, which the {args.backend} "
                         f"cell does not have (the simulator resets its scene)")
    if args.render and Path(args.render).suffix.lower() not in (".png", ".gif"):
        raise UsageError("--render FILE must be .png or .gif")
    viewing.check(args)
    if args.plot is not None and not args.trace:
        # the plot needs a trace: a temporary one, removed when the run is over
        with tempfile.TemporaryDirectory(prefix="tal-run-") as tmp:
            return _main(args, comp, str(Path(tmp) / "trace.jsonl"), _default_plot(args))
    return _main(args, comp, args.trace, None)


def _default_plot(args) -> str:
    """Without --trace, `--plot` alone writes PROGRAM.png beside the program (tal-run.png for stdin)."""
    if args.plot:
        return args.plot
    return "tal-run.png" if args.program == "-" else str(Path(args.program).with_suffix(".png"))


def _faults(args, comp):
    """The --inject faults, each on a line of the plan."""
    from runtime.scheduler.inject import parse_fault
    lines = {st.line for st in comp.plan.steps}
    out = []
    for spec in args.inject:
        try:
            f = parse_fault(spec)
        except ValueError as exc:
            raise UsageError(f"--inject {exc}") from None
        if f.line not in lines:
            raise UsageError(f"--inject {spec}: line {f.line} is not a task of {comp.file} "
                             f"(tasks: {', '.join(map(str, sorted(lines)))})")
        out.append(f)
    return out


def _main(args, comp, trace_path, plot_out) -> int:
    from runtime import interrupts
    from runtime.cell import CellError
    from runtime.trace import Trace
    faults = _faults(args, comp)
    try:
        trace = Trace(trace_path)        # first: a trace another run holds stops us before any device opens
    except OSError as exc:
        raise UsageError(f"cannot write the trace {trace_path}: {exc.strerror}") from None
    try:
        backend = make_backend(args, comp.cell)
    except CellError as exc:
        trace.close()
        why = open_failure(args, exc)
        print(f"tal run: {why}", file=sys.stderr)
        json_failure(args, why)
        return 1
    except BaseException:
        trace.close()
        raise
    from runtime.trace import header, loop_text
    trace.write(**header(backend, seed=args.seed))
    print(f"tal run: {loop_text(backend)}", file=sys.stderr)       # beside the warnings: stdout is the results
    for w in getattr(backend, "warnings", ()):        # what the cell does differently from its model
        print(f"tal run: warning: {w}", file=sys.stderr)
        trace.write(t=0.0, line=0, prim="", event="warning", message=w)
    for what in getattr(backend, "idealised", ()):     # conditions better than the cell's, asked for
        print(f"tal run: IDEALISED: {what}", file=sys.stderr)
        trace.write(t=0.0, line=0, prim="", event="idealised", message=what)
    recorder = _recorder(backend, trace) if args.render else None
    previous = interrupts.install()
    try:
        with trace:
            res = _execute(args, comp, backend, trace, recorder, faults)
    except interrupts.Terminated:
        print("tal run: terminated: the arm holds after its current MOVE", file=sys.stderr)
        return 143
    finally:
        interrupts.restore(previous)
    if res is None:
        return 1
    if args.json:
        print(json.dumps(_json(args, backend, res, faults)))
    else:
        print(_summary(args, comp, res, loop_text(backend, short=True)))
    if args.plot is not None:
        _plot(trace_path, plot_out or args.plot or (str(trace_path)[: -len(".jsonl")] if str(trace_path).endswith(".jsonl")
                                                     else str(trace_path)) + ".png")
    return 0 if res.ok else 1


def _json(args, backend, res, faults) -> dict:
    from runtime.scheduler import Status
    from runtime.trace import header
    recovery = res.last_recovery
    return {"ok": res.ok, "backend": backend.name, "seed": args.seed,
            "idealised": list(getattr(backend, "idealised", ())),
            "control_loop": {k: header(backend)[k] for k in ("rate_hz", "cycle_s", "rate_source", "line_bound_hz")},
            "tasks": [r.to_dict() for r in res.steps],        # each task's last try
            "not_run": [{"line": o.line, "source": o.source} for o in res.outcomes
                        if o.status in (Status.NOT_RUN, Status.SKIPPED)],
            "time_s": round(res.time_s, 4), "wall_s": round(res.wall_s, 3),
            "trace": args.trace,
            "recovery": None if recovery is None else recovery.to_dict(),
            "policy": str(res.policy),
            "tries": [t.to_dict() for t in res.tries],
            "outcomes": [o.to_dict() for o in res.outcomes],
            "counts": res.counts(),
            "changeovers": res.changeovers,
            "products": [{"product": p.number, "complete": p.complete, "time_s": round(p.time_s, 4)}
                         for p in res.products],
            "inject": [f.text() for f in faults], "injected": res.injected}


def _summary(args, comp, res, loop: str = "") -> str:
    """The old one line (tasks ASMFREE, cell and wall time), the control loop, and what the scheduler
    did when it did something."""
    from runtime.scheduler import Status
    done = res.count(Status.DONE)
    total = len(comp.plan.steps) * res.asked
    not_run = res.count(Status.NOT_RUN) + (res.asked - len(res.products)) * len(comp.plan.steps)
    extra = [loop] if loop else []
    if res.reschedules:
        extra.append(f"{len(res.tries)} tries, {res.reschedules} rescheduled")
    if res.count(Status.SKIPPED):
        extra.append(f"{res.count(Status.SKIPPED)} skipped (they depend on a failed task)")
    if not_run:
        extra.append(f"{not_run} not run after the failure")
    if res.asked > 1:
        extra.append(f"{sum(p.complete for p in res.products)}/{res.asked} products complete, "
                     f"{len(res.changeovers)} changeover{'' if len(res.changeovers) == 1 else 's'}")
    return (f"{done}/{total} tasks ASMFREE in {res.time_s:.2f} s of cell time ({res.wall_s:.1f} s wall)"
            + "".join(f"; {e}" for e in extra) + (f"; trace {args.trace}" if args.trace else ""))


def _execute(args, comp, backend, trace, recorder, faults):
    """Preflight, then the scheduler runs the plan; None when nothing could run."""
    from runtime.cell import CellError
    from runtime.executor import Executor
    from runtime.scheduler import Scheduler
    from runtime.scheduler.changeover import ChangeoverCell
    from runtime.scheduler.inject import FaultyCell
    try:
        cell = backend
        try:
            if args.repeat > 1:
                d = comp.cell.defaults
                cell = ChangeoverCell(cell, d.unload_time_s, d.setup_time_s, trace)
            if faults:
                cell = FaultyCell(cell, faults, trace)
            ex = Executor(comp.cell, cell, trace, strategy=args.strategy, on_cycle=recorder)
        except CellError as exc:          # a limit that is not a finite positive number; no changeover
            print(f"{comp.file}: nothing was run: {exc}", file=sys.stderr)
            json_failure(args, f"nothing was run: {exc}")
            return None
        blocked = ex.preflight(comp.plan)
        if blocked:
            for line, why in blocked:
                print(f"{comp.file}:{line}: error: {why}", file=sys.stderr)
            print(f"{comp.file}: nothing was run: {len(blocked)} instruction(s) cannot be executed on the "
                  f"{backend.name} backend", file=sys.stderr)
            if args.json:
                print_json({"ok": False, "diagnostics": [message_json(why, comp.file, line) for line, why in blocked]})
            return None
        sched = Scheduler(ex, policy=args.on_failure, before_try=cell.arm if faults else None,
                          on_try=None if args.json else (lambda t: _echo_try(t, args.repeat, _injected(cell, t))),
                          on_skip=None if args.json else _echo_skip)
        changeover = None
        if args.repeat > 1:
            def changeover(k, cell=ex.cell.inner if faults else ex.cell):
                rec = cell.changeover(k)
                if not args.json:
                    print(f"changeover before product {k}: unload {rec['unload_s']:g} s + set-up {rec['setup_s']:g} s "
                          f"(assumed durations; the {backend.name} backend resets its scene)", flush=True)
                return rec
        res = viewing.run(args, backend, ex, lambda: sched.run(comp.plan, args.repeat, changeover))
        res.injected = list(getattr(cell, "injected", ()))      # what --inject did, for --json
        for m in cell.missed() if faults else ():
            print(f"tal run: warning: --inject {m['line']}:{m['kind']} did not happen on try {m['try']}"
                  + (f" of product {m['product']}" if args.repeat > 1 else "")
                  + (": the task has no grasp" if m["kind"] == "objfail" else
                     ": the task has not that many control cycles after its grasp"), file=sys.stderr)
        return res
    finally:
        backend.close()
        if recorder is not None:
            _save_render(recorder, args.render, trace)


def _injected(cell, t) -> str:
    """The fault injected into this try, if any (so that it is never taken for the cell's own)."""
    kinds = [i["kind"] for i in getattr(cell, "injected", ())
             if (i["product"], i["line"], i["try"]) == (t.product, t.result.line, t.number)]
    return kinds[0] if kinds else ""


def _echo_try(t, repeat: int, injected: str = "") -> None:
    prefix = f"[{t.product}] " if repeat > 1 else ""
    tag = f" (try {t.number} of {t.of})" if t.of > 1 and (t.number > 1 or not t.result.ok) else ""
    tag += f" [injected {injected}]" if injected else ""
    print(prefix + result_line(t.result) + tag, flush=True)
    rep = t.recovery
    if rep is not None and rep.did_something:
        print(prefix + ("recovered: " if rep.ok else "recovery stopped short: ") + rep.summary(), flush=True)
    if t.rescheduled:
        print(f"{prefix}line {t.result.line}: rescheduled, try {t.number + 1} of {t.of}", flush=True)


def _echo_skip(o) -> None:
    prefix = f"[{o.product}] "
    print(f"{prefix if o.product > 1 else ''}line {o.line:<3d}  SKIPPED  it depends on line "
          f"{', '.join(map(str, o.because))}, which did not succeed   {o.source}", flush=True)


def _recorder(backend, trace):
    from runtime.sim.render import RenderUnavailable
    from runtime.sim.whole_run import WholeRunRecorder     # free motion too, the arm in view
    try:
        return WholeRunRecorder(backend.sim, trace)
    except RenderUnavailable as exc:
        print(f"tal run: warning: no rendering: {exc}", file=sys.stderr)
        return None


def _save_render(recorder, path: str, trace) -> None:
    from runtime.sim.render import RenderUnavailable
    try:
        recorder.save(path)
        print(f"render: {path} ({len(recorder.frames)} frames)", file=sys.stderr)
        # where the pictures are and when each was taken, for `tal report`
        trace.write(t=recorder.sim.time, line=0, prim="", event="render", path=str(path), times=recorder.times)
    except (RenderUnavailable, OSError) as exc:
        print(f"tal run: warning: no rendering: {exc}", file=sys.stderr)
    finally:
        recorder.close()


def _plot(trace_path: str, out: str) -> None:
    from tal.plots import TraceError, plot_trace
    try:
        for p in plot_trace(trace_path, out):
            print(f"plot: {p}", file=sys.stderr)
    except TraceError as exc:
        print(f"plot: nothing drawn: {exc}", file=sys.stderr)
    except OSError as exc:
        print(f"plot: cannot write {out}: {exc.strerror}", file=sys.stderr)
