"""Figures of the simulated cell: python -m runtime.sim.bench [--cell PATH] [--quick]

Measures, on one core:
  stiffness   the hand's stiffness at the hole pose (grip point and peg tip)
  compliance  the stiffness at the peg tip along and about each axis of {G},
              of the grasp and RCC alone (against the wrist) and of the whole
              arm (against the cell), without and with the cell model's RCC
  clearance   where a peg pushed sideways in the bore stops, and the sink
  sliding     penetration while the held peg slides 10 mm leaning on the bore
  insert      straight 20 mm insertions of PEG3 (C = 0.001) from a few offsets:
              the largest |Fz| the FS6-120A reads, the true peak force, the
              deepest penetration
  speed       steps/s and real-time factor of a 20 mm insertion in contact,
              reduced scene and whole cell, straight push and the thesis
              strategy (runtime.control.thesis) when it is there; per CPU
              second of this process, so a busy machine does not skew it
"""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from runtime import geometry as G
from runtime.cellmodel import load_cell
from runtime.sim import scenes
from runtime.sim.cell import SimCell, _to_m

import mujoco  # noqa: E402  (after runtime.sim, which guards MUJOCO_GL)

PEG, HOLE = "PEG3_SIDE1", "BLOCKS_SIDE4"
DEFAULT_CELL = Path(__file__).resolve().parents[2] / "programs" / "cells" / "thesis.toml"


def reduced(cell, seed=1):
    return SimCell.from_cell(cell, seed=seed, objects=["PEG3"], holes=[HOLE])


def stiffness(cell) -> list[str]:
    sim = reduced(cell)
    scenes.peg_over_hole(sim, PEG, HOLE, height_mm=10.0)
    m, d = sim.model, sim.data
    out = []
    for where in ("grip", "tip"):
        row = []
        for ax in range(3):
            for sign in (-1.0, 1.0):          # first press the play one way, then measure the other
                f = np.zeros(3)
                f[ax] = sign * 10.0
                body = sim._objects["PEG3"].body if where == "tip" else sim._wrist_body
                point = (lambda: sim.side_pose(PEG)[:3, 3] / 1000.0) if where == "tip" else \
                    (lambda: d.site_xpos[m.site("grip").id].copy())
                sim.advance(0.2)
                p0 = point()
                d.xfrc_applied[body, :3] = f
                d.xfrc_applied[body, 3:] = np.cross(point() - d.xipos[body], f)
                sim.advance(0.4)
                shift = (point() - p0)[ax] * 1000.0
                d.xfrc_applied[body] = 0.0
            row.append(f"{'xyz'[ax]}_B {10.0 / abs(shift):5.1f} N/mm ({shift:+.3f} mm)")
        out.append(f"  {where:4s}: " + ", ".join(row))
    out.append("  (y_B is across the arm: the 10 N shift includes the base joint's ±0.1° play)")
    return out


def compliance(cell) -> list[str]:
    """Small loads at the peg tip (1 N, 0.02 N·m, below the pads' slip), held 0.8 s."""
    out = []
    for rcc in ((False, True) if cell.rcc is not None else (False,)):
        sim = SimCell.from_cell(cell, seed=1, objects=["PEG3"], holes=[HOLE], rcc=rcc)
        scenes.peg_over_hole(sim, PEG, HOLE, height_mm=10.0)
        d, body = sim.data, sim._objects["PEG3"].body
        sim.advance(0.3)
        row: dict[str, list] = {"own": [], "whole": []}
        for kind, ax, amount in (("F", 0, 1.0), ("F", 1, 1.0), ("F", 2, 5.0), ("M", 0, 0.02), ("M", 1, 0.02)):
            W0, P0 = sim.hand_pose(), sim.side_pose(PEG)
            R = W0[:3, :3]
            v = np.zeros(3)
            v[ax] = amount
            tip = P0[:3, 3] / 1000.0
            if kind == "F":
                d.xfrc_applied[body, :3] = R @ v
                d.xfrc_applied[body, 3:] = np.cross(tip - d.xipos[body], R @ v)
            else:
                d.xfrc_applied[body, 3:] = R @ v
            sim.advance(0.8)
            W1, P1 = sim.hand_pose(), sim.side_pose(PEG)
            d.xfrc_applied[body] = 0.0
            for key, (a, b) in (("own", (np.linalg.inv(W0) @ P0, np.linalg.inv(W1) @ P1)), ("whole", (P0, P1))):
                if kind == "F":
                    shift = ((np.linalg.inv(W0[:3, :3]) if key == "whole" else np.eye(3)) @ (b[:3, 3] - a[:3, 3]))[ax]
                    row[key].append(f"{'xyz'[ax]} {amount / shift:6.1f} N/mm")
                else:
                    turn = math.degrees(math.acos(min(1.0, (np.trace(a[:3, :3].T @ b[:3, :3]) - 1) / 2)))
                    row[key].append(f"r{'xyz'[ax]} {amount / turn:6.3f} N·m/deg")
            sim.advance(0.6)
        name = "with the RCC" if rcc else "no RCC     "
        out.append(f"  {name} grasp+RCC against the wrist: " + ", ".join(row["own"]))
        out.append(f"  {name} the whole arm against the cell: " + ", ".join(row["whole"]))
    out.append("  (axes of {G} at the hole pose: x is the jaws' axis = the arm's radial; "
               "z along the part; the cell model's figures: runtime/sim/compliance.py)")
    return out


def clearance(cell) -> list[str]:
    sim = reduced(cell)
    so = sim._objects["PEG3"]
    T_H = cell.side_in_base(HOLE)
    depth = cell.sides[HOLE].depth_mm
    want = (cell.sides[HOLE].diameter_mm - cell.objects["PEG3"].diameter_mm) / 2 * 1000.0
    rows = []
    for a in (0.0, 7.0, 11.25, 29.0, 101.0, 222.5):
        sim._place(so, _to_m(T_H @ G.translate(0, 0, -depth + 22.5 + 0.001)))
        mujoco.mj_forward(sim.model, sim.data)
        r = math.radians(a)
        sim.data.xfrc_applied[so.body, :3] = T_H[:3, :3] @ np.array([math.cos(r), math.sin(r), 0.0]) * 5.0
        sim.advance(0.4)
        p = (G.inverse(T_H) @ sim.object_pose("PEG3"))[:3, 3]
        rows.append((a, math.hypot(p[0], p[1]) * 1000.0, sim.penetration_um()))
    sim.data.xfrc_applied[:] = 0.0
    return [f"  radial clearance (D-d)/2 = {want:.2f} µm; pushed with 5 N the peg stops at "
            + ", ".join(f"{off:.2f}" for _, off, _ in rows) + " µm"
            + f" (directions {', '.join(f'{a:g}°' for a, _, _ in rows)}); sink {max(s for _, _, s in rows):.2f} µm"]


def sliding(cell) -> list[str]:
    sim = reduced(cell)
    io = scenes.peg_over_hole(sim, PEG, HOLE, height_mm=-3.0)
    for _ in range(25):
        io.move(0.02, 0, 0)
    pens, lat, true_f = [], [], []
    for _ in range(240):
        io.move(0, 0, -10.0 * io.cycle_s)
        pens.append(sim.penetration_um())
        lat.append(abs(io.wrench()[0]))
        true_f.append(sim.contact_force_n())
    return [f"  leaning 0.5 mm into the bore and sliding 10 mm at 10 mm/s: FS6 |Fx| median {np.median(lat):.1f} N, "
            f"true |F| mean {np.mean(true_f):.1f} N, penetration max {max(pens):.2f} µm, "
            f"median {np.median(pens):.2f} µm"]


def insert(cell) -> list[str]:
    out = []
    for off in (0.0, 0.01, 0.05, 0.1, 0.3, 0.5):
        sim = reduced(cell)
        io = scenes.peg_over_hole(sim, PEG, HOLE, height_mm=1.0, offset_mm=(off, 0.0))
        rows = np.array(scenes.insert_straight(io, 20.0, 10.0, record=True))
        out.append(f"  offset {off:4.2f} mm: reached {sim.peg_depth_mm(PEG, HOLE):5.2f} mm; FS6 |Fz| max {np.abs(rows[:, 3]).max():5.1f} N, "
                   f"median past the chamfer {np.median(np.abs(rows[rows[:, 2] > 2, 3])):4.1f} N; true |F| max {rows[:, 4].max():5.1f} N; "
                   f"penetration max {rows[:, 5].max():.2f} µm; warnings {sim.warnings() or 'none'}")
    return out


def _timed(fn, sim) -> tuple[float, float, float, float]:
    """steps/s and real-time factor per CPU second of this process (what one
    core gives it; the machine may be shared), simulated s, wall-clock factor."""
    s0, t0, c0, w0 = sim.step_count, sim.time, time.process_time(), time.perf_counter()
    fn()
    cpu = time.process_time() - c0
    wall = time.perf_counter() - w0
    steps = sim.step_count - s0
    return steps / cpu, (sim.time - t0) / cpu, sim.time - t0, (sim.time - t0) / wall


def speed(cell) -> list[str]:
    from runtime.control.params import InsertParams
    from runtime.control.result import MatingResult
    from runtime.control.thesis import ThesisInsert
    out = []
    for label, make in (("reduced scene (PEG3, BLOCKS_SIDE4)", reduced),
                        ("whole thesis cell", lambda c: SimCell.from_cell(c, seed=1))):
        for off in (0.0, 0.3):
            sim = make(cell)
            io = scenes.peg_over_hole(sim, PEG, HOLE, height_mm=1.0, offset_mm=(off, 0.0))
            sps, rtf, simt, wall_rtf = _timed(lambda: scenes.insert_straight(io, 20.0, 10.0), sim)
            out.append(f"  {label}, straight push, offset {off} mm: {sps:7.0f} steps/s, {rtf:5.1f}× real time "
                       f"per CPU second ({simt:.2f} s simulated; wall clock {wall_rtf:.1f}×)")
        sim = make(cell)
        io = scenes.peg_over_hole(sim, PEG, HOLE, height_mm=1.0, offset_mm=(0.3, 0.2))
        result: dict[str, MatingResult] = {}
        sps, rtf, simt, wall_rtf = _timed(lambda: result.setdefault("r", ThesisInsert().run(
            io, InsertParams(obj="PEG3", peg_side=PEG, hole_side=HOLE))), sim)
        r = result["r"]
        out.append(f"  {label}, thesis strategy, offset (0.3, 0.2) mm: {sps:7.0f} steps/s, {rtf:5.1f}× real time "
                   f"per CPU second ({simt:.2f} s simulated; wall clock {wall_rtf:.1f}×; ok={getattr(r, 'ok', '?')})")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cell", default=str(DEFAULT_CELL))
    ap.add_argument("--only", choices=("stiffness", "compliance", "clearance", "sliding", "insert", "speed"))
    args = ap.parse_args(argv)
    cell = load_cell(args.cell)
    print(f"mujoco {mujoco.__version__}, timestep {reduced(cell).timestep * 1000:.1f} ms")
    for name, fn in (("stiffness", stiffness), ("compliance", compliance), ("clearance", clearance), ("sliding", sliding),
                     ("insert", insert), ("speed", speed)):
        if args.only and args.only != name:
            continue
        print(f"{name}:")
        for line in fn(cell):
            print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
