#!/usr/bin/env python3
"""Seeded trials of a whole program (by default FLIP_OVER): `tal run PROGRAM --seed k --json`
for k = FIRST .. FIRST+N-1, each in its own process (WORKERS at a time), one JSON line per
seed appended to OUT as it ends (an interrupted run keeps what it measured, and a rerun
with the same OUT skips the seeds already there), then the tally: ASMFREE of N with the
95 % Wilson interval, each failure with its task, kind and detail, the cell time's median/p95.

    nice -n 15 .venv/bin/python bench/flip_trials.py --trials 100 --workers 2 \
        --out bench/results/flip_over_100.jsonl
"""
import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from runtime.bench import percentile, wilson_interval  # noqa: E402


def run_seed(tal: str, program: str, seed: int, cell: str | None) -> dict:
    cmd = [tal, "run", program, "--seed", str(seed), "--json"] + (["--cell", cell] if cell else [])
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    try:
        out = json.loads(p.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):     # a run that printed no JSON is a failure of its own kind
        return {"seed": seed, "ok": False, "rc": p.returncode, "failures": [
            {"line": None, "failure": "no_result", "detail": p.stderr.strip()[-300:]}]}
    failed = [{"line": t["line"], "robstate": t["robstate"], "failure": t["failure"], "detail": t["detail"]}
              for t in out.get("tasks", []) if not t["ok"]]
    failed += [{"line": n["line"], "failure": "not_run", "detail": n["source"]} for n in out.get("not_run", [])]
    return {"seed": seed, "ok": bool(out.get("ok")), "rc": p.returncode, "time_s": out.get("time_s"),
            "peak_force_n": max((t["peak_force_n"] for t in out.get("tasks", [])), default=0.0),
            "failures": failed}


def tally(rows: list[dict], program: str) -> str:
    n, ok = len(rows), sum(r["ok"] for r in rows)
    lo, hi = wilson_interval(ok, n)
    times = [r["time_s"] for r in rows if r["ok"] and r.get("time_s") is not None]
    lines = [f"{program}: {ok} of {n} ASMFREE ({100 * ok / max(n, 1):.1f} %, 95 % Wilson "
             f"[{100 * lo:.1f}, {100 * hi:.1f}])"]
    if times:
        lines.append(f"cell time of the successes: median {percentile(times, 50):.2f} s, "
                     f"p95 {percentile(times, 95):.2f} s")
    kinds: dict = {}
    for r in rows:
        for f in r["failures"]:
            kinds.setdefault(f["failure"], []).append(r["seed"])
            lines.append(f"  seed {r['seed']}: line {f['line']} {f.get('robstate', '')} {f['failure']}: {f['detail']}")
    if kinds:
        lines.append("failure kinds: " + ", ".join(f"{k} {len(v)}" for k, v in sorted(kinds.items())))
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("program", nargs="?", default="programs/examples/flip_over.tal")
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--first", type=int, default=1, help="the first seed")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cell", default=None, help="a cell model other than the program's CELL")
    ap.add_argument("--out", default=None, help="JSON lines, one per seed (appended; seeds already there are kept)")
    ap.add_argument("--tal", default=str(ROOT / ".venv" / "bin" / "tal"))
    a = ap.parse_args()
    if a.trials < 1 or a.workers < 1:
        ap.error("--trials and --workers must be at least 1")
    done: dict = {}
    if a.out and os.path.exists(a.out):
        for line in open(a.out):
            if line.strip():
                r = json.loads(line)
                done[r["seed"]] = r
    seeds = [k for k in range(a.first, a.first + a.trials) if k not in done]
    out = open(a.out, "a") if a.out else None
    with ThreadPoolExecutor(a.workers) as pool:
        for r in pool.map(lambda k: run_seed(a.tal, a.program, k, a.cell), seeds):
            done[r["seed"]] = r
            print(f"seed {r['seed']}: {'ASMFREE' if r['ok'] else 'FAILED ' + str(r['failures'])}",
                  file=sys.stderr, flush=True)
            if out:
                out.write(json.dumps(r) + "\n")
                out.flush()
    rows = [done[k] for k in range(a.first, a.first + a.trials) if k in done]
    print(tally(rows, a.program))
    return 0


if __name__ == "__main__":
    sys.exit(main())
