"""Where a bench trial's CPU time goes: physics, the hole model, the sensor model, the rest.

    nice -n 10 python tools/profile_trial.py --strategy thesis [--scene reduced|whole]

One trial of PEG3 into BLOCKS_SIDE4 at the cell's real conditions (20 mm deep, 60 s
timeout, SPEED 5, the plan's eq. 3.3-3.4 thresholds), run twice after a warm-up: plain
(its CPU seconds and real-time factor per CPU second), then with timers around MuJoCo's
mj_step/mj_forward, the hole rings' turning (SimCell._turn_holes) and the FS6 model
(FS6.sample); the rest is Python: the step loop and the sensor's accumulation, the
mating I/O, IK/FK and the strategy. The two runs must give the same trial (checked).
CPU time (process_time), so other jobs on the machine do not count, though they slow
the caches. A timer costs a microsecond or two a call (two process_time calls), a few per
cent of an mj_step: what a timed no-op costs, inside its timer and outside it, is taken
off each part and off the rest, and the shares are of what remains.
"""
from __future__ import annotations

import argparse
import collections
import dataclasses
import os
import sys
import time
import types
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import mujoco  # noqa: E402

from runtime.bench import SimTrialFactory, draw_trials, run_one  # noqa: E402
from runtime.control.params import InsertParams  # noqa: E402
from runtime.sim import cell as simcell  # noqa: E402
from runtime.sim import fs6  # noqa: E402

PARAMS = InsertParams(obj="PEG3", peg_side="PEG3_SIDE1", depth_mm=20.0, mx_th_nm=0.015, my_th_nm=0.015,
                      fx_th_n=2.07, fy_th_n=2.07, timeout_s=60.0, speed_mm_s=5.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strategy", default="thesis")
    ap.add_argument("--scene", choices=("reduced", "whole"), default="reduced",
                    help="reduced: only the bench's hole cut (default); whole: every hole cut, as tal bench")
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--trial", type=int, default=1, help="which of the seed's trials (default 1)")
    a = ap.parse_args(argv)
    f = SimTrialFactory(reduced=a.scene == "reduced")
    spec = draw_trials(a.trial + 1, seed=a.seed)[a.trial]
    run_one(f, PARAMS, a.strategy, spec)                      # warm: the cell is built
    t0 = time.process_time()
    plain = run_one(f, PARAMS, a.strategy, spec)
    plain_s = time.process_time() - t0

    spent: collections.Counter = collections.Counter()
    calls: collections.Counter = collections.Counter()

    def timed(fn, what):
        def wrapper(*args, **kw):
            t = time.process_time()
            try:
                return fn(*args, **kw)
            finally:
                spent[what] += time.process_time() - t
                calls[what] += 1
        return wrapper

    def bare():
        return None
    wrapped, n = timed(bare, "noop"), 20000
    t0 = time.process_time()
    for _ in range(n):
        bare()
    t1 = time.process_time()
    for _ in range(n):
        wrapped()
    t2 = time.process_time()
    inside = spent.pop("noop") / calls.pop("noop")         # what a timer adds inside its own part
    outside = max(0.0, ((t2 - t1) - (t1 - t0)) / n - inside)   # and outside it (to the rest)
    real = simcell.mujoco
    simcell.mujoco = types.SimpleNamespace(**{k: getattr(real, k) for k in dir(real) if not k.startswith("__")})
    simcell.mujoco.mj_step = timed(mujoco.mj_step, "physics (mj_step, mj_forward)")
    simcell.mujoco.mj_forward = timed(mujoco.mj_forward, "physics (mj_step, mj_forward)")
    turn, sample = simcell.SimCell._turn_holes, fs6.FS6.sample
    simcell.SimCell._turn_holes = timed(turn, "hole model (turning the rings, Python)")
    fs6.FS6.sample = timed(sample, "sensor model (FS6.sample, Python)")
    try:
        t0 = time.process_time()
        o = run_one(f, PARAMS, a.strategy, spec)
        total = time.process_time() - t0
    finally:
        simcell.mujoco, simcell.SimCell._turn_holes, fs6.FS6.sample = real, turn, sample
    if dataclasses.replace(o, wall_s=0.0) != dataclasses.replace(plain, wall_s=0.0):
        print("the timed trial differs from the plain one", file=sys.stderr)
        return 1
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"{a.strategy}, {a.scene} scene: {o.failure or 'inserted'}, {o.time_s:.1f} s simulated; "
          f"{plain_s:.2f} CPU s plain ({o.time_s / plain_s:.1f}x real time per CPU second); "
          f"load {load} on {os.cpu_count()} cores")
    rest = total - sum(spent.values()) - sum(calls.values()) * outside
    for what in list(spent):
        spent[what] = max(0.0, spent[what] - calls[what] * inside)
    spent["the rest (step loop, mating I/O, IK/FK, strategy: Python)"] = max(0.0, rest)
    net = sum(spent.values())
    print(f"  (timed run {total:.2f} CPU s, {net:.2f} without its {sum(calls.values())} timers' "
          f"{1e6 * inside:.2f} + {1e6 * outside:.2f} us each)")
    for what, s in spent.most_common():
        print(f"  {what:<58} {s:6.2f} CPU s {100 * s / net:5.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
