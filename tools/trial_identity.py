"""Bench trials before and after a speed-up are bit-identical: record a set of trials, then compare.

    nice -n 10 python tools/trial_identity.py --write before.jsonl      # on the old code
    nice -n 10 python tools/trial_identity.py --check before.jsonl      # on the new code

tools/trial_identity_b99c563.jsonl is the record of main b99c563 (MuJoCo 4.2.0, numpy 2.4.6,
on the project's x86-64 machine): the code a background campaign ran. Bits depend on those
versions and the CPU, so on another machine record the old code there first.

The trials: PEG3 into BLOCKS_SIDE4 at the cell's real conditions (programs/peg_in_hole.tal:
20 mm deep, SPEED 5, the plan's eq. 3.3-3.4 thresholds), both strategies ("thesis",
"admittance"), three trials from each of two seeds, on the reduced scene and on the whole
cell (every hole cut): 24 trials. Each is run_one's TrialOutcome as
runtime.campaign.outcome_record writes it to a campaign's results file, compared field by
field with the wall_* fields aside. JSON floats round-trip exactly (repr), so equal records
are equal bits. The trials run in one process, in a fixed order, as a campaign's worker does.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from runtime.bench import SimTrialFactory, draw_trials, run_one  # noqa: E402
from runtime.campaign import outcome_record  # noqa: E402
from runtime.control.params import InsertParams  # noqa: E402

PARAMS = InsertParams(obj="PEG3", peg_side="PEG3_SIDE1", depth_mm=20.0, mx_th_nm=0.015, my_th_nm=0.015,
                      fx_th_n=2.07, fy_th_n=2.07, timeout_s=60.0, speed_mm_s=5.0)
SEEDS = (5, 11)
PER_SEED = 3
STRATEGIES = ("thesis", "admittance")


def records(scenes=("reduced", "whole")):
    for scene in scenes:
        f = SimTrialFactory(reduced=scene == "reduced")
        f(draw_trials(1, seed=SEEDS[0])[0])          # build the cell outside the timings (a trial is pure)
        for seed in SEEDS:
            for spec in draw_trials(PER_SEED, seed=seed):
                for strategy in STRATEGIES:
                    key = json.dumps({"scene": scene, "seed": seed, "trial": spec.index, "strategy": strategy})
                    t0 = time.process_time()
                    rec = outcome_record(key, run_one(f, PARAMS, strategy, spec))
                    rec["cpu_s"] = time.process_time() - t0
                    yield rec


def comparable(rec: dict) -> dict:
    return {k: v for k, v in rec.items() if not k.startswith("wall_") and k != "cpu_s"}


def speed_line(speed: dict) -> str:
    """Simulated seconds per CPU second (time.process_time) of each scene's trials, the cell built before."""
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    return "; ".join(f"{s}: {sim:.1f} s simulated in {cpu:.1f} CPU s = {sim / cpu:.2f}x real time per CPU second"
                     for s, (sim, cpu) in speed.items()) + f" (load {load} on {os.cpu_count()} cores)"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", metavar="FILE", help="record the trials (JSON lines)")
    g.add_argument("--check", metavar="FILE", help="run the trials and compare with FILE's")
    ap.add_argument("--scene", choices=("reduced", "whole"), help="only this scene (default: both)")
    a = ap.parse_args(argv)
    scenes = (a.scene,) if a.scene else ("reduced", "whole")
    if a.write:
        speed = {s: [0.0, 0.0] for s in scenes}
        with open(a.write, "w", encoding="utf-8") as out:
            for rec in records(scenes):
                out.write(json.dumps(rec) + "\n")
                out.flush()
                speed[rec["key"]["scene"]][0] += rec["time_s"]
                speed[rec["key"]["scene"]][1] += rec["cpu_s"]
                print(rec["key"], rec["failure"] or "inserted", f"{rec['time_s']:.2f} s sim, {rec['cpu_s']:.2f} CPU s")
        print(speed_line(speed))
        return 0
    with open(a.check, encoding="utf-8") as f:
        want = {json.dumps(r["key"], sort_keys=True): r for r in map(json.loads, f) if r["key"]["scene"] in scenes}
    bad = 0
    speed = {s: [0.0, 0.0] for s in scenes}          # simulated s, CPU s
    for rec in records(scenes):
        k = json.dumps(rec["key"], sort_keys=True)
        ref = want.pop(k, None)
        speed[rec["key"]["scene"]][0] += rec["time_s"]
        speed[rec["key"]["scene"]][1] += rec["cpu_s"]
        if ref is None:
            print(f"{k}: not in {a.check}")
            bad += 1
            continue
        diff = [f for f in sorted(set(comparable(rec)) | set(comparable(ref))) if rec.get(f) != ref.get(f)]
        if diff:
            bad += 1
            print(f"{k}: DIFFERS in {', '.join(diff)}")
            for fld in diff:
                print(f"    {fld}: {ref.get(fld)!r} -> {rec.get(fld)!r}")
        else:
            print(f"{k}: identical ({rec['cpu_s']:.2f} CPU s, was {ref['cpu_s']:.2f})")
    for k in want:
        print(f"{k}: in {a.check}, not run")
        bad += 1
    print("ALL IDENTICAL" if not bad else f"{bad} DIFFER")
    print(speed_line(speed))
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
