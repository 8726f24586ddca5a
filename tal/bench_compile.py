"""Benchmark of the compiler as a user meets it: whole `tal check` / `tal compile` processes.

    python -m tal.bench_compile [--instructions 10000] [--repeat 3]

Generates a valid program of N instructions that cycles through several verbs
(parts go in and come out again, so the assembly state stays legal) with
constraint values drawn from a seeded generator, so that no two neighbouring
instructions are the same; times `tal check` and `tal compile -o` on it and
`tal check programs/demo.tal`, each as a fresh process (best of --repeat).
"""
from __future__ import annotations

import argparse
import json
import random
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def pegs(rng: random.Random) -> list[str]:
    """PEG3 and PEG1 go in once: let go in their 40 mm holes they slide to the floor and stand
    5 mm out, too little for the fingers to take them out again (the path check says so)."""
    f = lambda lo, hi: f"{rng.uniform(lo, hi):.1f}"   # noqa: E731
    return [
        f"SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. {f(6, 10)} TIMEOUT.EQ. {f(20, 60)} s",
        f"SIMP_PEG_IN_HOLE PEG1 PEG1_SIDE1 FIT BLOCKS_SIDE5 GUARDED FORCETHR.EQ.{f(6, 10)} DEPTH.EQ. {f(10, 20)} mm",
    ]


def cycle(rng: random.Random) -> list[str]:
    f = lambda lo, hi: f"{rng.uniform(lo, hi):.1f}"   # noqa: E731
    return [
        # TORQTHR within what the grasp carries (2·μ·grip_force·r = 1.75 N·m on BOLT, the pads' μ 0.5)
        f"SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. {f(0.5, 1.0)} Nm",
        f"MULT_PEG_IN_HOLE FORK FORK_SIDE1 FIT BLOCKS_SIDE7 GUARDED DEPTH.EQ. {f(5, 12)} mm",
        # FREE_MOVE placings take no FORCETHR, SPEED or TIMEOUT (they would act on nothing)
        "PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST FIXTURE_SIDE1 FREE_MOVE",
        "RMV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST FIXTURE_SIDE1 FREE_MOVE",
        "RMV_LOC_PIN FORK FORK_SIDE1 FIT BLOCKS_SIDE7",
        f"RMV_LOC_PIN BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 FORCETHR.EQ. {f(20, 40)}",
    ]


def program(n: int, seed: int = 1) -> str:
    rng = random.Random(seed)
    lines = ['CELL "cells/thesis.toml"', *pegs(rng)]
    while len(lines) - 1 < n:
        lines.extend(cycle(rng))
    return "\n".join(lines[: n + 1]) + "\n"


def _time(argv, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = subprocess.run(argv, capture_output=True, text=True)
        dt = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(f"{' '.join(map(str, argv))} failed:\n{r.stderr[-2000:]}")
        best = min(best, dt)
    return best


def run(n: int, repeat: int) -> dict:
    tal = [sys.executable, "-m", "tal.cli"]
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        (tmp / "cells").mkdir()
        shutil.copy(ROOT / "programs" / "cells" / "thesis.toml", tmp / "cells" / "thesis.toml")
        prog = tmp / "big.tal"
        prog.write_text(program(n))
        check = _time(tal + ["check", str(prog)], repeat)
        comp = _time(tal + ["compile", str(prog), "-o", str(tmp / "big.plan")], repeat)
        plan_lines = len((tmp / "big.plan").read_text().splitlines())
    demo = _time(tal + ["check", str(ROOT / "programs" / "demo.tal")], repeat)
    return {"instructions": n, "check_s": round(check, 3), "compile_s": round(comp, 3),
            "compile_instructions_per_s": round(n / comp), "plan_lines": plan_lines, "demo_check_s": round(demo, 3)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instructions", type=int, default=10000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    res = run(a.instructions, a.repeat)
    if a.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:28s} {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
