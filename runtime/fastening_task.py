"""One fastening task (SCREW, FORCE_FIT, PEG_RETAIN, PUSH_TWIST) run in the simulated cell from
where the part is held above its side: the one way the tests, the pictures and `tal bench` run it.

The task starts at its plan's "position" pose with the part already in the gripper, in a reduced
scene (that part, a host part, no cut holes: the contact model is the contact), so that a run takes
seconds. The bench's errors are realised here: the arm's lateral error across the assembly side's
axis, the part tilted in the fingers about its tip and held lower along the axis (a 5-joint arm
cannot make a tilt of its own; the fingers can hold a part askew), and the true pose of the part
against the side is what `realised` reports."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from runtime import geometry as G, plan as P
from runtime.executor import Executor, StepResult
from runtime.recovery import RecoveryReport
from runtime.sim.backend import SimBackend
from runtime.sim.cell import SimCell, _to_m
from runtime.trace import Trace

@dataclass
class FasteningRun:
    result: StepResult
    recovery: RecoveryReport | None
    records: list
    sim: SimCell
    realised: dict = field(default_factory=dict)

    def cycles(self, *phases):
        """The fastening verb's cycles (those with the model's state), of these phases (default: all)."""
        return [r for r in self.records if r.get("event") == "cycle" and "model" in r
                and (not phases or r.get("phase") in phases)]

    def events(self, name):
        return [r for r in self.records if r.get("event") == name]


@dataclass(frozen=True)
class Errors:
    """A trial's errors: the arm's across the side's axis, the part's in the fingers."""
    offset_mm: tuple = (0.0, 0.0)      # the arm's, x, y in the assembly side's frame {H}
    tilt_deg: tuple = (0.0, 0.0)       # the part's axis in the grasp, about {H} x, y, through its tip
    axial_mm: float = 0.0              # the part lower in the fingers than believed (+: tip lower)
    grasp_tilt_deg: float = 0.0        # about the jaws' {G} y through the part's lower end (a part gripped askew)


def position_substep(step: P.Step) -> tuple[P.Step, P.MoveFree, P.Grasp]:
    """The part of a fastening step from its position pose on: the grasp, then what follows the
    "position" move up to the last release; with that move and the grasp."""
    prims = list(step.primitives)
    at = next(i for i, p in enumerate(prims) if type(p) is P.MoveFree and p.why == "position")
    grasp = next(p for p in prims if type(p) is P.Grasp)
    end = max(i for i, p in enumerate(prims) if type(p) is P.Release)
    position = prims[at]
    assert isinstance(position, P.MoveFree)
    return P.Step(step.line, step.source, tuple([grasp] + prims[at + 1:end + 1])), position, grasp


def run_fastening(plan_cell, step: P.Step, sides: tuple[str, str], parts: list[str], trace_path: Path, *,
                  run_cell=None, seed: int = 1,
                  host: tuple[str, str, float] | None = None, errors: Errors = Errors(),
                  sensor_noise_counts: float = 0.0, drift_counts: float = 0.0, cycle_s: float | None = None,
                  sim: SimCell | None = None) -> FasteningRun:
    """Run the fastening `step` (planned on `plan_cell`) on a sim of `run_cell` (the same unless the
    real cell differs from the model), from the position pose with the part held, tracing to
    `trace_path`; `sides` = (the held side, the assembly side) of the instruction. `host` = (part, hole side, depth): a part already in a hole (PEG1 for PEG_RETAIN).
    `cycle_s` is the control cycle (default: the cell's loop, runtime.control.loop_rate), `drift_counts` the range of
    the sensor's drift; `sim` a cell built before (reset here with `seed`)."""
    run_cell = run_cell or plan_cell
    sub, position, grasp = position_substep(step)
    if sim is None:
        sim = SimCell.from_cell(run_cell, seed=seed, objects=parts, holes=[] if host is None else [host[1]],
                                sensor_noise_counts=sensor_noise_counts)
    else:
        sim.reset(seed)
    if host is not None:      # the host part first, resting in its hole before the sensor is zeroed
        name, side, depth = host
        T = run_cell.side_in_base(side) @ G.translate(0, 0, -depth) @ G.FLIP \
            @ G.inverse(run_cell.sides[f"{name}_SIDE1"].pose.matrix()) @ G.translate(0, 0, -0.005)
        sim._place(sim._object(name), _to_m(T))
        mujoco.mj_forward(sim.model, sim.data)      # where it is, for the side's pose below
    part_side, side = sides
    realised = _hold_at(sim, run_cell, position.pose, grasp.obj, part_side, side, errors)
    if drift_counts:           # the sensor's drift since it was zeroed, as the insertion bench draws it
        sim.sensor.drift(sim.rng.uniform(-drift_counts, drift_counts, 6))
    backend = SimBackend(run_cell, sim=sim)
    if cycle_s is not None:
        backend.cycle_s = cycle_s
    trace = Trace(trace_path)
    try:
        ex = Executor(plan_cell, backend, trace=trace)
        r = ex.run_step(sub)
        rep = None if r.ok else ex.recover(r)
    finally:
        trace.close()
    return FasteningRun(r, rep, [json.loads(x) for x in Path(trace_path).read_text().splitlines()], sim, realised)


def _hold_at(sim: SimCell, cell, pose, obj: str, part_side: str, side: str, e: Errors) -> dict:
    """The arm at a plan pose shifted by the errors' offset, standing still, with `obj` between its
    fingers as a grasp holds it, with the errors' tilt and axial offset; the realised error."""
    T_H = np.asarray(_side_pose(sim, cell, side), float)
    M = np.asarray(P.pose_matrix(pose), float)
    if any(e.offset_mm):
        shift = T_H[:3, :3] @ [e.offset_mm[0], e.offset_mm[1], 0.0]
        M = M.copy()
        M[:3, 3] += shift
    q = np.asarray(cell.robot.nearest(M, cell.robot.home_joints_deg).joints_deg, float)
    sim.data.qpos[sim._jnt_qpos] = np.radians(q)
    sim.command_joints_deg(q)
    sim.advance(0.3)
    o = cell.objects[obj]
    T = np.array(sim.hand_pose() @ cell.tool.matrix() @ G.inverse(o.grasp.matrix()), float)
    tip = T[:3, :3] @ [0.0, 0.0, -o.height_mm / 2.0] + T[:3, 3]

    def turn(T, R_b):                 # about the part's lower end (its tip stays where it was)
        T = T.copy()
        T[:3, 3] = tip + R_b @ (T[:3, 3] - tip)
        T[:3, :3] = R_b @ T[:3, :3]
        return T
    if e.grasp_tilt_deg:              # about {G} y, in the base
        T = turn(T, T[:3, :3] @ np.asarray(G.rot_y(e.grasp_tilt_deg))[:3, :3] @ T[:3, :3].T)
    if any(e.tilt_deg):               # about {H} x then y, in the base
        R_H = T_H[:3, :3]
        R = np.asarray(G.rot_x(e.tilt_deg[0]))[:3, :3] @ np.asarray(G.rot_y(e.tilt_deg[1]))[:3, :3]
        T = turn(T, R_H @ R @ R_H.T)
    nominal_z = _relative(T_H, T, cell, part_side)["_z"]
    if e.axial_mm:
        T[:3, 3] -= T_H[:3, 2] * e.axial_mm
    sim._place(sim._object(obj), _to_m(T))
    mujoco.mj_forward(sim.model, sim.data)
    real = _relative(np.asarray(_side_pose(sim, cell, side), float), T, cell, part_side)
    real["axial_mm"] = nominal_z - real.pop("_z")
    return real


def _side_pose(sim: SimCell, cell, side: str):
    """An assembly side's true pose in the base: a simulated part's where it is, a fixed one's nominal."""
    if cell.objects[cell.sides[side].obj].location.kind != "fixed":
        return sim.side_pose(side)
    return cell.side_in_base(side)


def _relative(T_H, T_obj, cell, part_side: str) -> dict:
    """The held side's frame in {H} (flipped: z along the part's axis, into the side) for the part at
    T_obj, as an error: the tip's offset x, y, the axis's tilt about {H} x, y, and its height _z."""
    T = np.asarray(G.inverse(T_H) @ T_obj @ cell.sides[part_side].pose.matrix() @ G.FLIP, float)
    a = T[:3, 2]
    return {"x_mm": float(T[0, 3]), "y_mm": float(T[1, 3]),
            "tilt_x_deg": float(np.degrees(np.arctan2(-a[1], a[2]))),
            "tilt_y_deg": float(np.degrees(np.arctan2(a[0], a[2]))), "_z": float(T[2, 3])}
