"""Run one fastening task in the simulated cell from where the part is held above its side.

The whole example programs run with `tal run` in the slow suite; these start the task at its
"position" pose with the part already in the gripper (a reduced scene: that part, a host part,
no cut holes — the contact model is the contact), so that a test takes seconds."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from runtime import geometry as G, plan as P
from runtime.cellmodel import load_cell
from runtime.executor import Executor
from runtime.sim.backend import SimBackend
from runtime.sim.cell import SimCell, _to_m
from runtime.trace import Trace
from tal.compiler import compile_text

ROOT = Path(__file__).resolve().parent.parent
THESIS = ROOT / "programs" / "cells" / "thesis.toml"


def cell_with(tmp_path: Path, *edits: tuple[str, str]):
    """The thesis cell with text edits (each (old, new), old must occur)."""
    text = THESIS.read_text()
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "cell.toml"
    path.write_text(text)
    return load_cell(str(path))


@dataclass
class Run:
    result: object
    recovery: object
    records: list
    sim: SimCell

    def cycles(self, *phases):
        """The fastening verb's cycles (those with the model's state), of these phases (default: all)."""
        return [r for r in self.records if r.get("event") == "cycle" and "model" in r
                and (not phases or r.get("phase") in phases)]

    def events(self, name):
        return [r for r in self.records if r.get("event") == name]


def run_task(tmp_path: Path, line: str, parts: list[str], plan_cell=None, run_cell=None, seed: int = 1,
             host: tuple[str, str, float] | None = None, grasp_tilt_deg: float = 0.0) -> Run:
    """Plan `line` on `plan_cell` (the thesis cell), run its mating on a sim of `run_cell` (the same
    unless the real cell differs from the model), from the position pose with the part held.
    `host` = (part, hole side, depth): a part already in a hole (PEG1 for PEG_RETAIN)."""
    plan_cell = plan_cell or load_cell(str(THESIS))
    run_cell = run_cell or plan_cell
    text = ("" if host is None else f"SIMP_PEG_IN_HOLE {host[0]} {host[0]}_SIDE1 FIT {host[1]} GUARDED\n") + line + "\n"
    comp = compile_text(text, str(tmp_path / "t.tal"), cell=plan_cell)
    assert comp.ok, comp.report()
    step = comp.plan.steps[-1]
    prims = list(step.primitives)
    at = next(i for i, p in enumerate(prims) if type(p) is P.MoveFree and p.why == "position")
    grasp = next(p for p in prims if type(p) is P.Grasp)
    end = max(i for i, p in enumerate(prims) if type(p) is P.Release)
    sub = P.Step(step.line, step.source, tuple([grasp] + prims[at + 1:end + 1]))
    sim = SimCell.from_cell(run_cell, seed=seed, objects=parts, holes=[] if host is None else [host[1]])
    if host is not None:      # the host part first, resting in its hole before the sensor is zeroed
        name, side, depth = host
        T = run_cell.side_in_base(side) @ G.translate(0, 0, -depth) @ G.FLIP \
            @ G.inverse(run_cell.sides[f"{name}_SIDE1"].pose.matrix()) @ G.translate(0, 0, -0.005)
        sim._place(sim._object(name), _to_m(T))
    _hold_at(sim, run_cell, prims[at].pose, grasp.obj, grasp_tilt_deg)
    backend = SimBackend(run_cell, sim=sim)
    path = tmp_path / "trace.jsonl"
    trace = Trace(path)
    ex = Executor(plan_cell, backend, trace=trace)
    r = ex.run_step(sub)
    rep = None if r.ok else ex.recover(r)
    trace.close()
    return Run(r, rep, [json.loads(x) for x in path.read_text().splitlines()], sim)


def _hold_at(sim: SimCell, cell, pose, obj: str, tilt_deg: float = 0.0) -> None:
    """The arm at a plan pose, standing still, with `obj` between its fingers as a grasp holds it
    (turned `tilt_deg` about an axis along the jaws' through its lower end: a part gripped askew)."""
    q = np.asarray(cell.robot.nearest(P.pose_matrix(pose), cell.robot.home_joints_deg).joints_deg, float)
    sim.data.qpos[sim._jnt_qpos] = np.radians(q)
    sim.command_joints_deg(q)
    sim.advance(0.3)
    o = cell.objects[obj]
    T = sim.hand_pose() @ cell.tool.matrix() @ G.inverse(o.grasp.matrix())
    if tilt_deg:                # about the part's lower end (its tip stays on the plan's axis)
        tip = np.asarray(T)[:3, :3] @ [0.0, 0.0, -o.height_mm / 2.0] + np.asarray(T)[:3, 3]
        R_y = np.asarray(T)[:3, :3] @ G.rot_y(tilt_deg) @ np.asarray(T)[:3, :3].T     # about {G} y, in the base
        T = np.array(T, float)
        T[:3, 3] = tip + R_y @ (T[:3, 3] - tip)
        T[:3, :3] = R_y @ T[:3, :3]
    sim._place(sim._object(obj), _to_m(T))
    mujoco.mj_forward(sim.model, sim.data)
