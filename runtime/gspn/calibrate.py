"""Calibrate the station's parameters from measurements.

* `from_bench(params, shapes, data, file)` — the JSON of `tal bench --json`
  (`{"strategies": [{"name", "trials", "successes", "failures", "median_time_s",
  "p95_time_s", ...}], "peg_side", "hole_side", ...}`; a report with per-trial
  `outcomes` is used trial by trial).  It gives the insertion's outcome
  frequencies (MATFAIL by TOUT and before it) and its time when it succeeds.
  From the summary alone the time is a lognormal fitted to the median and the
  95th percentile: σ = ln(p95/median)/1.645.
* `from_traces(params, shapes, traces)` — `tal run --trace` records: per task
  the time from REQ to GNT, to the grasp, to the first force-controlled cycle,
  to the last one, to the result; and the result's ROBSTATE (OBJFAIL, MATFAIL
  and its failure kind).  Several traces pool their samples.

Every parameter replaced names its file, what was measured and its sample size.
"""
from __future__ import annotations

import math
from collections import defaultdict

from runtime.gspn.net import Deterministic, Exponential, Fitted
from runtime.gspn.params import AT_ONCE_S, fit_times, with_value

Z95 = 1.6448536269514722          # one-sided 95 % normal quantile (the p95)
OPERATOR_STOPS = ("interrupted", "terminated")


class CalibrationError(ValueError):
    pass


def _strategy(data: dict, file: str, name: str | None) -> dict:
    rows = data.get("strategies")
    if not isinstance(rows, list) or not rows:
        raise CalibrationError(f"{file}: not the JSON of `tal bench --json` (no \"strategies\")")
    if name:
        for r in rows:
            if r.get("name") == name:
                return r
        raise CalibrationError(f"{file}: no strategy {name} (it has {', '.join(str(r.get('name')) for r in rows)})")
    for r in rows:
        if r.get("name") == "admittance":         # the executor's default strategy
            return r
    return rows[0]


def from_bench(params: dict, shapes, data: dict, file: str, strategy: str | None = None) -> tuple[dict, list[str]]:
    row = _strategy(data, file, strategy)
    try:
        trials, ok = int(row["trials"]), int(row["successes"])
        failures = {str(k): int(v) for k, v in (row.get("failures") or {}).items()}
    except (KeyError, TypeError, ValueError) as exc:
        raise CalibrationError(f"{file}: strategy {row.get('name')}: missing or bad field {exc}") from None
    if trials < 1 or not 0 <= ok <= trials:
        raise CalibrationError(f"{file}: strategy {row.get('name')}: {ok} successes of {trials} trials")
    sides = (data.get("peg_side"), data.get("hole_side"))
    targets = [s for s in shapes if s.insert_sides and s.insert_sides == sides]
    if not targets:
        have = ", ".join(f"line {s.line} {s.insert_sides[0]} into {s.insert_sides[1]}" for s in shapes if s.insert_sides)
        raise CalibrationError(f"{file}: the bench measured {sides[0]} into {sides[1]}, which this program does not "
                               f"insert ({have or 'it has no insertion'})")
    name = row.get("name")
    timeouts = failures.get("timeout", 0)
    other = trials - ok - timeouts
    times = _bench_times(data, name)
    if times:
        dist, how = fit_times(times, "bench insertion times")
    else:
        med, p95 = row.get("median_time_s"), row.get("p95_time_s")
        if not ok or med is None or p95 is None or med <= 0:
            dist, how = None, "no successful insertion time"
        else:
            sigma = max(math.log(max(p95, med) / med) / Z95, 0.0)
            mean = med * math.exp(sigma ** 2 / 2)
            cv = math.sqrt(math.expm1(sigma ** 2))
            dist = Fitted(mean, cv)
            how = f"median {med:g} s, p95 {p95:g} s -> lognormal mean {mean:.3g} s, CV {cv:.3g}"
    src = f"bench {file}: {name}, {trials} trials"
    notes = []
    out = dict(params)
    for s in targets:
        L = f"L{s.line}"
        out[f"{L}.p_timeout"] = with_value(params[f"{L}.p_timeout"], timeouts / trials,
                                           f"{src}: {timeouts} MATFAIL by TOUT", trials)
        out[f"{L}.p_otherfail"] = with_value(params[f"{L}.p_otherfail"], other / trials,
                                             f"{src}: {other} MATFAIL before TOUT "
                                             f"({', '.join(f'{k} {v}' for k, v in failures.items() if k != 'timeout') or 'none'})",
                                             trials)
        if dist is not None:
            # the bench times the INSERT alone; the rest of the mate stage (the guarded contact) keeps its plan time
            rest = max(params[f"{L}.mate"].value.mean - s.insert_s, 0.0)
            sd = dist.cv * dist.mean
            shifted = Fitted(dist.mean + rest, sd / (dist.mean + rest),
                             tuple(x + rest for x in dist.samples))
            out[f"{L}.mate"] = with_value(params[f"{L}.mate"], shifted,
                                          f"{src}: {ok} successful insertions, {how}"
                                          + (f", + {rest:.3g} s of guarded contact from the plan" if rest else ""), ok)
        notes.append(f"line {s.line}: insertion calibrated from {file} ({name})")
    return out, notes


def _bench_times(data: dict, name) -> list[float]:
    rows = data.get("outcomes")
    if not isinstance(rows, list):
        return []
    return [float(o["time_s"]) for o in rows if isinstance(o, dict) and o.get("strategy") == name and o.get("ok")
            and isinstance(o.get("time_s"), (int, float))]


def task_tries(records: list[dict]) -> list[dict]:
    """One record per try of a task in a trace: its line, source, stage boundaries and result."""
    tries, cur = [], None
    for r in records:
        ev = r.get("event")
        t = r.get("t")
        if not isinstance(t, (int, float)):
            continue
        if ev == "task":
            cur = {"line": r.get("line"), "source": r.get("source", ""), "start": t, "grant": None, "grasp": None,
                   "first_cycle": None, "last_cycle": None, "release": None}
        elif cur is None:
            continue
        elif ev == "grant":
            cur["grant"] = cur["grant"] if cur["grant"] is not None else t
        elif ev == "grasp":
            cur["grasp"] = cur["grasp"] if cur["grasp"] is not None else t
        elif ev in ("cycle", "insert") and cur["grasp"] is not None:
            cur["first_cycle"] = cur["first_cycle"] if cur["first_cycle"] is not None else t
            cur["last_cycle"] = t
        elif ev == "release":
            cur["release"] = cur["release"] if cur["release"] is not None else t
        elif ev == "result":
            cur.update(end=t, robstate=r.get("robstate"), failure=r.get("failure"))
            tries.append(cur)
            cur = None
    return tries


def from_traces(params: dict, shapes, traces: list[tuple[str, list[dict]]]) -> tuple[dict, list[str]]:
    by_line = {s.line: s for s in shapes}
    samples = defaultdict(list)           # param -> [seconds]
    counts: defaultdict[int, list[int]] = defaultdict(lambda: [0, 0, 0, 0])   # line -> [tries, objfail, timeout, other matfail]
    present = []
    stopped = 0
    files = [f for f, _ in traces]
    for file, records in traces:
        tries = task_tries(records)
        if not tries:
            raise CalibrationError(f"{file}: no task records: not a `tal run --trace` trace")
        for tr in tries:
            if tr.get("failure") in OPERATOR_STOPS:      # the operator's stop is no outcome of the cell
                stopped += 1
                continue
            s = by_line.get(tr["line"])
            if s is None or (tr["source"] and tr["source"].strip() != s.source.strip()):
                raise CalibrationError(f"{file}: line {tr['line']} ran `{tr['source']}`, which is not this program's "
                                       f"line {tr['line']}: the trace is of another program")
            L = f"L{s.line}"
            c = counts[s.line]
            c[0] += 1
            if tr["robstate"] == "OBJFAIL":
                c[1] += 1
            elif tr["robstate"] == "MATFAIL":
                c[2 if tr["failure"] == "timeout" else 3] += 1
            if s.presented and tr["grant"] is not None:
                present.append(tr["grant"] - tr["start"])
            start_grasp = tr["grant"] if s.presented else tr["start"]
            if tr["grasp"] is not None and start_grasp is not None:
                samples[f"{L}.grasp"].append(tr["grasp"] - start_grasp)
            ok = tr["robstate"] == "ASMFREE"
            if tr["grasp"] is not None and tr["first_cycle"] is not None:
                samples[f"{L}.orient"].append(tr["first_cycle"] - tr["grasp"])
                if ok:
                    samples[f"{L}.mate"].append(tr["last_cycle"] - tr["first_cycle"])
                    samples[f"{L}.retract"].append(tr["end"] - tr["last_cycle"])
                elif tr["failure"] != "timeout" and tr["robstate"] == "MATFAIL":
                    samples[f"{L}.fail_time"].append(tr["end"] - tr["first_cycle"])
            elif ok and tr["grasp"] is not None and tr["release"] is not None:
                samples[f"{L}.orient"].append(tr["release"] - tr["grasp"])
                samples[f"{L}.retract"].append(tr["end"] - tr["release"])
    src = "trace " + (files[0] if len(files) == 1 else f"{files[0]} (+{len(files) - 1} more)")
    out, notes = dict(params), []
    if stopped:
        notes.append(f"{stopped} tr{'y' if stopped == 1 else 'ies'} stopped by the operator (interrupted or "
                     "terminated): left out")
    for key, xs in samples.items():
        if key not in params:
            continue
        pos = [x for x in xs if x > 0]
        if not pos:
            notes.append(f"{key}: {len(xs)} measured, all 0 s: kept from the plan")
            continue
        dist, how = fit_times(pos, key)
        if len(pos) == 1:                 # one sample says nothing of the spread: keep the model's law
            law = type(params[key].value)
            dist = law(pos[0]) if law in (Exponential, Deterministic) else Fitted(pos[0], params[key].value.cv)
            how = f"1 sample, {law.__name__.lower()} law of the model kept"
        out[key] = with_value(params[key], dist, f"{src}: {how}", len(pos))
    for s in shapes:
        if s.line not in counts:
            notes.append(f"line {s.line}: not in the traces (a run stops at its first failure): its parameters stay "
                         "from the plan and the assumptions")
    for line, (n, objf, tout, other) in counts.items():
        L = f"L{line}"
        if n < 10 and (objf or tout or other):
            notes.append(f"line {line}: its failure frequencies come from {n} tr{'y' if n == 1 else 'ies'}: "
                         "too few to mean much")
        for key, k, what in ((f"{L}.p_objfail", objf, "OBJFAIL"), (f"{L}.p_timeout", tout, "MATFAIL by TOUT"),
                             (f"{L}.p_otherfail", other, "MATFAIL before TOUT")):
            if key in params:
                out[key] = with_value(params[key], k / n, f"{src}: {k} {what} of {n} tries", n)
    changes = [r for _, recs in traces for r in recs if r.get("event") == "changeover"]
    if changes:
        secs = [float(r.get("unload_s", 0.0)) + float(r.get("setup_s", 0.0)) for r in changes]
        mean = sum(secs) / len(secs)
        if mean > 0:
            assumed = " (durations the cell model assumes)" if any(r.get("assumed") for r in changes) else ""
            out["unload"] = with_value(params["unload"], Deterministic(mean),
                                       f"{src}: {len(secs)} changeovers, unload + set-up {mean:g} s{assumed}", len(secs))
    if present:
        if max(present) <= 1e-6:
            notes.append(f"REQ -> GNT took 0 s in all {len(present)} presented tasks: the parts were presented at "
                         "once, so the belt and the vision take no time in the model either")
            for key, law in (("feed", Exponential), ("convey", Deterministic), ("locate", Deterministic)):
                out[key] = with_value(params[key], law(AT_ONCE_S), f"{src}: REQ -> GNT 0 s in {len(present)} tasks "
                                      f"({AT_ONCE_S:g} s: a finite rate)", len(present))
        else:
            belt = params["convey"].value.mean + params["locate"].value.mean
            dist, how = fit_times([max(x - belt, 1e-3) for x in present], "presentation")
            out["feed"] = with_value(params["feed"], dist, f"{src}: REQ -> GNT {how}, less the model's belt and "
                                     f"vision times ({belt:g} s)", len(present))
    return out, notes


def measured_cycles(traces: list[tuple[str, list[dict]]]) -> dict | None:
    """The station's own throughput in `tal run --repeat N` traces: the cycle of a product runs from
    its first task to the next product's first task (its changeover included), so a trace of N
    products has N - 1 whole cycles. None when no trace has two products."""
    cycles = []
    for _, records in traces:
        starts, expect_start = [], True
        for r in records:
            ev, t = r.get("event"), r.get("t")
            if not isinstance(t, (int, float)):
                continue
            if ev == "changeover":
                expect_start = True
            elif ev == "task" and expect_start:
                starts.append(float(t))
                expect_start = False
        cycles += [b - a for a, b in zip(starts, starts[1:])]
    if not cycles:
        return None
    n = len(cycles)
    mean = sum(cycles) / n
    sd = math.sqrt(sum((c - mean) ** 2 for c in cycles) / (n - 1)) if n > 1 else 0.0
    return {"cycles": n, "cycle_time_s": mean, "cycle_sd_s": sd, "throughput_per_h": 3600.0 / mean}
