"""Simulation speed of each fastening contact in the cell: cell time over CPU time of one task.

    python -m tests.fastening_speed [--rate HZ]

The control loop at the thesis cell's paced rate (runtime.control.loop_rate: 18.6 Hz, the serial
lines' real conditions), or at --rate HZ (240: the sensor's data rate, the cycles `tal run` drove
before the paced rate; per cycle the controller, IK, FK and the trace cost about 1 ms of Python).

Each verb's task from its position pose with the part held (tests/fastening_util.py: the reduced
scene of that part, and PEG1 in its hole for PEG_RETAIN), the trace written as `tal run` writes it.
The cell time is all the simulation ran in that CPU time: the task's and, before it, the 0.3 s the
arm stands still at its position pose with the part held (the task's time alone over the CPU of
both undercounted the short PEG_RETAIN by a fifth).
CPU time (time.process_time) rather than wall time, so that a machine shared with other work does
not slow the figure; the wall time is printed beside it."""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from runtime.cellmodel import load_cell
from runtime.control.loop_rate import cell_loop_rate
from runtime.fastening_task import run_fastening
from runtime.sim.cell import SimCell
from tests.fastening_util import THESIS, cell_with, plan_task

CASES = [
    ("FORCE_FIT", "FORCE_FIT DOWEL1 DOWEL1_SIDE1 FIT BLOCKS_SIDE8 GUARDED FORCETHR.EQ. 35 N DEPTH.EQ. 12 mm", ["DOWEL1"], None),
    ("PEG_RETAIN", "PEG_RETAIN CLIP1 CLIP1_SIDE1 FIT PEG1_SIDE2 GUARDED FORCETHR.EQ. 40 N", ["CLIP1", "PEG1"],
     ("PEG1", "BLOCKS_SIDE5", 40.0)),
    ("PUSH_TWIST", "PUSH_TWIST CAP1 CAP1_SIDE1 FIT BLOCKS_SIDE10 GUARDED FORCETHR.EQ. 10 N ANGLE.EQ. 30 deg "
     "TORQTHR.EQ. 0.5 Nm", ["CAP1"], None),
    ("SCREW (3 mm thread)", "SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. 0.8 Nm DEPTH.EQ. 3 mm", ["BOLT"],
     None),
]


def timed_case(tmp: Path, case, cycle_s: float):
    """One of CASES run in a directory of its own under `tmp`, with the CPU of its scene's build and of its run apart (the cell model's load
    and the program's compile before them are not the simulation's)."""
    name, line, parts, host = case
    d = Path(tmp) / name.split()[0]
    d.mkdir()
    cell = cell_with(d, ("thread_length = 30.0", "thread_length = 3.0")) if name.startswith("SCREW") else None
    plan_cell, step, sides = plan_task(d, line, cell, host)
    c0 = time.process_time()
    sim = SimCell.from_cell(plan_cell, seed=1, objects=parts, holes=[] if host is None else [host[1]])
    c1, w1 = time.process_time(), time.perf_counter()
    run = run_fastening(plan_cell, step, sides, parts, d / "trace.jsonl", seed=1, host=host, cycle_s=cycle_s, sim=sim)
    return run, c1 - c0, time.process_time() - c1, time.perf_counter() - w1, sim.time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=None, help="control loop, Hz (default: the cell's paced rate)")
    args = ap.parse_args(argv)
    rate = args.rate or cell_loop_rate(load_cell(str(THESIS)))["paced_hz"]
    print(f"control loop {rate:.1f} Hz" + ("" if args.rate else " (the thesis cell's paced rate)"))
    with tempfile.TemporaryDirectory() as tmp:
        for case in CASES:
            run, build, cpu, wall, simulated = timed_case(Path(tmp), case, 1.0 / rate)
            r = run.result
            print(f"{case[0]:20s} {r.robstate:8s} {simulated:6.2f} s of cell time ({r.time_s:.2f} s the task's) "
                  f"in {cpu:6.2f} s CPU ({simulated / cpu:4.2f}x real time; wall {wall:.2f} s; "
                  f"the scene's build {build:.2f} s CPU)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
