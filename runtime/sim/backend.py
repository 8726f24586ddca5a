"""The MuJoCo cell behind the executor's CellBackend interface (runtime/cell.py).

Poses come as the flange's full pose in {B}; the cell's robot gives the joints
(Robot.move_joints: its solution nearest the present targets, on the UR5e in the
arm's present configuration). Joint targets are always checked against the
robot's limits before they are sent: an unreachable pose stops the motion
(SafetyStop) instead of being clipped silently.
"""
from __future__ import annotations

import math

import numpy as np

from runtime import plan as P
from runtime.cell import Backend, CellError, Limits, SafetyStop
from runtime.robots.base import Unreachable
from runtime.sim.cell import SimCell, SimError
from runtime.sim.conveyor import SimBelt
from runtime.sim.fs6 import real_noise
from runtime.sim.tracking import track_and_grasp
from runtime.sim.mating_io import SimMatingIO
from runtime.verbs import fastening_kind

SETTLE_DEG = 0.02       # a move has arrived when every joint is this close to its target
SETTLE_MAX_S = 1.0


class SimBackend(Backend):
    name = "sim"

    def __init__(self, model, seed: int = 0, sim: SimCell | None = None, ideal_sensor: bool = False,
                 rate_hz: float = 0.0):
        """The sensor has the cell model's real noise and drift (seeded by `seed`);
        `ideal_sensor` (IDEALISED, said in `idealised`) drops both. A `sim` given is used as built.
        The host's control loop (servo, guarded and mating cycles) runs at the rate the cell's
        lines allow, as the bench's (runtime.control.loop_rate.control_rate; `loop` says which and
        why); `rate_hz` overrides it, IDEALISED when above what the lines allow. ValueError for a
        rate the sensor cannot feed."""
        from runtime.control.loop_rate import control_rate
        self.model = model
        self.loop = control_rate(model, rate_hz)
        self.idealised = ["noise-free sensor (no noise, no drift)"] if ideal_sensor and sim is None else []
        self.idealised += self.loop["idealised"]
        if sim is None:
            noise, drift, _ = (0.0, 0.0, "") if ideal_sensor else real_noise(model.sensor)
            sim = SimCell.from_cell(model, seed=seed, sensor_noise_counts=noise)
            sim.sensor.drift_counts = drift
        self.sim = sim
        self.robot = self.sim.robot
        self.cycle_s = 1.0 / self.loop["rate_hz"]
        # what the arm's own controller interpolates (free motion, holding still): the sensor's period
        self.motion_step_s = 1.0 / model.sensor.rate_hz
        self.force_range_n = model.sensor.force_range_n
        self.torque_range_nm = model.sensor.torque_range_nm
        self.limits = Limits.of(model, self.force_range_n, self.torque_range_nm)   # CellError on NaN/inf
        # the cell model's moving belt (runtime/sim/conveyor.py); without a [conveyor], parts are presented at once
        self.belt = SimBelt(self.sim) if getattr(model, "conveyor", None) is not None and model.conveyor.given else None
        self.grants: dict = {}               # the last GNT of each part (runtime.conveyor.Grant)
        self.tracked: list[dict] = []        # each tracking grasp, for the trace and tests
        self._told = 0                       # belt events already in a grant record

    # ------------------------------------------------------------ interface
    def time_s(self) -> float:
        return self.sim.time

    def refusal(self, prim) -> str | None:
        """What the simulator cannot execute: a flip its station cannot take, a fastening primitive
        with no contact model for its part in the scene."""
        if type(prim) is P.Flip:
            from runtime.flip import station_refuses
            why = station_refuses(self.model, prim.obj)
            return f"FLIP is not executable here: {why}" if why else None
        # the fastening verbs run on the contact models mounted in the scene (runtime/sim/contacts/mount.py)
        kind = fastening_kind(prim)
        if kind and not any(mt.kind == kind and mt.part == getattr(prim, "obj", mt.part)
                            for mt in self.sim.mounts.all):
            return (f"{prim.KIND} is not executable on this backend: the simulated cell has no {kind} contact "
                    f"model{' for ' + prim.obj if getattr(prim, 'obj', '') else ''} (the cell model's keys pair them)")
        return None

    def fastening_io(self, kind: str, part: str, host_side: str | None = None):
        """The runtime.sim.fastening_io.FasteningIO of a fastening verb at its contact model."""
        from runtime.sim.fastening_io import FasteningIO
        return FasteningIO(self, kind, part, host_side)

    def request(self, obj: str) -> np.ndarray:
        """REQ(OBJNAME) -> GNT(POSOBJ). On a moving belt the pose returned is the grant predicted for
        the moment the part reaches the pick point (the plan's grasp is made for it there)."""
        if self.belt is None:
            return self.sim.present(obj).matrix()
        try:
            g = self.belt.request(obj, self.wait)
        except SimError as exc:
            raise CellError(f"the conveyor cannot present {obj}: {exc}") from None
        self.grants[obj] = g
        if g.moving:
            return g.at_pick(self.belt.pick_point(obj))[0]
        return np.array(g.pose)

    def locate(self, obj: str) -> np.ndarray:
        """The vision system's look at a part where it lies (the flip station): its pose in {B}."""
        return self.sim.locate(obj)

    def grant_info(self, obj: str) -> dict:
        """The velocity and timestamp of the last GNT of `obj` (the executor's grant record)."""
        g = self.grants.get(obj)
        if g is None:
            return {}
        out = g.fields()
        if self.belt is not None:
            if g.moving:
                out["t_pick"] = round(g.at_pick(self.belt.pick_point(obj))[1], 4)
            # what the belt did since the last grant (fed, fell_off, recirculated, carried_off)
            out["belt"] = [{**e, "t": round(e["t"], 4)} for e in self.belt.events[self._told:]]
            self._told = len(self.belt.events)
        return out

    def wait(self, seconds: float) -> None:
        """The cell's time goes by, the arm holding where it is (the belt moves every cycle)."""
        n = max(0, math.ceil(seconds / self.motion_step_s - 1e-9))
        for _ in range(n):
            self.sim.advance(self.motion_step_s)

    def flange(self) -> np.ndarray:
        return self.robot.forward(self.sim.joint_targets_deg())

    def _joints(self, pose) -> np.ndarray:
        try:
            return self.robot.move_joints(pose, self.sim.joint_targets_deg()).joints_deg
        except Unreachable as exc:
            raise SafetyStop("joint_limit", f"target {P.format_pose(pose)} not sent: {exc}") from None

    def move_flange(self, pose, speed_mm_s: float, force_limit_n: float) -> None:
        """Joint-interpolated point-to-point motion (as the SIR-1's controller moves), the sensor
        read every sensor period (the controller interpolates; the host's loop is not in it): an
        unexpected contact beyond force_limit_n stops it there."""
        pose = np.asarray(pose, dtype=float)
        goal = self._joints(pose)
        start = self.sim.joint_targets_deg()
        here = self.flange()
        dist = math.dist(here[:3, 3], pose[:3, 3])
        turn = float(np.max(np.abs(goal - start)))
        duration = max(0.1, dist / max(speed_mm_s, 1e-3), turn / 90.0)   # ≤ 90°/s on any joint
        n = max(1, math.ceil(duration / self.motion_step_s))
        for i in range(1, n + 1):
            a = 0.5 - 0.5 * math.cos(math.pi * i / n)
            self.sim.command_joints_deg(start + a * (goal - start))
            self.sim.advance(self.motion_step_s)
            self._watch(force_limit_n)
        # settle: until every joint is within SETTLE_DEG of its target (at most SETTLE_MAX_S), as
        # the SIR-1's controller answers a MOVE only when its motors have arrived
        for _ in range(max(1, round(SETTLE_MAX_S / self.motion_step_s))):
            self.sim.advance(self.motion_step_s)
            self._watch(force_limit_n)
            if float(np.max(np.abs(self.sim.arm_joints_deg() - goal))) < SETTLE_DEG:
                break

    def _watch(self, force_limit_n: float) -> None:
        """Both of the cell's limits, and free motion's collision threshold, on this cycle's reading."""
        try:
            self._no_collision("during free motion")       # first: what hits may also load the sensor
            self.wrench()
            self.limits.check(self.sim.sensor.reading_about_origin(), "during free motion",
                              force_n=force_limit_n, force_kind="collision")
        except SafetyStop:
            self.sim.command_joints_deg(self.sim.arm_joints_deg())        # stop where it is
            raise

    def check_cycle(self, during: str) -> None:
        """The cell's limits on this cycle's reading (every guarded and mating cycle)."""
        self._no_collision(during)
        self.limits.check(self.sim.sensor.reading_about_origin(), during)

    def _no_collision(self, during: str) -> None:
        """An arm link or a finger touching anything is a collision (the sensor may not feel it:
        the conveyor, a part not on the fixture); stopped in the cycle it starts."""
        hits = self.sim.arm_contacts()
        if hits:
            what = ", ".join(sorted({f"the {a.replace('_', ' ')} touched {b}" for a, b in hits}))
            raise SafetyStop("collision", f"{what} {during}")

    def servo_flange(self, pose) -> None:
        self.sim.command_joints_deg(self._joints(pose))
        self.sim.advance(self.cycle_s)
        self.check_cycle("in guarded motion")

    def wrench(self) -> np.ndarray:
        w = self.sim.sensor_wrench()
        if self.sim.sensor.over_range:
            raise SafetyStop("force_limit", f"the {self.sim.sensor.NAME} reads beyond its range")
        return w

    def reset_bias(self) -> None:
        self.sim.reset_bias()

    def grasp(self, obj: str) -> bool:
        g = self.grants.get(obj)
        if self.belt is not None and g is not None and g.moving and obj in self.belt.riders:
            ok, info = track_and_grasp(self, obj, g, g.at_pick(self.belt.pick_point(obj))[1], self.belt)
            self.tracked.append({"obj": obj, **info})
            return ok
        return bool(self.sim.grasp(obj))

    def release(self) -> None:
        self.sim.release()
        self.sim.advance(0.1)

    def dwell(self, seconds: float) -> None:
        self.sim.advance(seconds)

    def carry_away(self, obj: str) -> None:
        if self.belt is not None and self.belt.carry_away(obj):
            return                              # the moving belt takes it off its end
        self.sim.advance(0.2)                   # let it settle on the belt, then the belt takes it
        self.sim.carry_away(obj)

    def mating_io(self, peg_side: str, hole_side: str):
        return _LimitedMatingIO(self, peg_side, hole_side)

    def snapshot(self) -> dict:
        q = self.sim.arm_joints_deg()
        sir1 = self.sim.sir1
        try:
            steps = None if sir1 is None else [int(v) for v in sir1.joints_to_steps(q)]
        except ValueError:           # a joint vector that is not finite: the trace says so by its joints
            steps = None
        return {"joints_deg": [round(float(v), 4) for v in q], "steps": steps,
                "flange": [round(v, 3) for v in P.pose_of(self.robot.forward(q))]}

    def close(self) -> None:
        pass


class _LimitedMatingIO(SimMatingIO):
    """SimMatingIO whose every cycle is held to the cell's limits at the sensor (the strategy's
    own limits are on the moments about the peg tip)."""

    def __init__(self, backend: SimBackend, peg_side: str, hole_side: str):
        self._backend = backend
        super().__init__(backend.sim, peg_side, hole_side, cycle_s=backend.cycle_s)

    def move(self, *args, **kw) -> None:
        super().move(*args, **kw)
        self._backend.check_cycle("in the mating")
