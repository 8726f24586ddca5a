"""The MuJoCo cell behind the emulated devices (`tal emulate --world sim`).

The emulated SIR-1, FS6-120A and conveyor then see the simulated cell of
runtime.sim instead of step counters and a constant load, in real time:

* Arm. The controller's six step counters run as in the kinematic world (the
  MotionModel's per-motor rates, each motor finishing on its own), and every
  CHUNK_S of simulated time the counters of B, S, E, P, R become the
  simulated arm's servo targets (steps -> joints through the robot model).
  READ reports the counters: where the controller has driven its motors; the
  simulated servos, the backlash of joints 1 and 5 and the contact
  compliance lie beyond them, as beyond the real encoders.
* Gripper (motor G). Our choice, the thesis gives no figures: the fingers
  stand G * GRIPPER_MM_PER_STEP mm apart (G = 0: closed, the soft-home count;
  Appendix G's `griper.exe 250` opens them to 75 mm). A closing move stalls
  where the fingers meet a part that SimCell.grasp accepts (the part across
  the jaws, its width the planner's: a cylinder's diameter, a box's smaller
  side), and the controller answers '?' there; with nothing between them the
  fingers close to 0. So the host tells OBJFAIL from the gripper's count
  after closing. An opening move releases the part at once.
* Sensor. wrench() is SimCell's FS6-120A reading (the load on the fixture
  averaged over its sample period, in {S} about its origin) with the
  simulation's own power-on bias added back, so the emulated FS6-120A sees
  the true load and does RB, CF, quantisation and noise itself: the bias and
  the frame are the emulator's, never the simulation's (its FS6 keeps RB at
  power-on and CF at the origin).
* Conveyor (§6). present(obj) puts the part at the end of the belt
  (SimCell.present: nominal pose plus scatter) and returns the pose the
  vision system located it at. A part released onto the belt is carried off
  after CARRY_AFTER_S (the real conveyor does it; SimBackend.carry_away).

The world runs in real time only as fast as the simulation steps: the whole
thesis cell steps at about 3.3 times real time on one core here (`python -m
runtime.emulators.sim_world CELL`). On a starved machine it runs slow rather
than stall the lines (MAX_CATCH_UP_S per step).
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Sequence

import numpy as np

from runtime import geometry as G
from runtime.devices.sir1_model import motion_model

from .world import KinematicWorld, World

CHUNK_S = 0.002              # servo targets follow the step counters at this period
MAX_CATCH_UP_S = 0.025       # simulated per step_to call: a starved CPU slows the world, never blocks the lines
GRIPPER_MM_PER_STEP = 0.3    # our choice: 250 steps (Appendix G's open) = 75 mm
CARRY_AFTER_S = 0.3          # a part left on the belt settles, then the belt takes it
GRIPPER = 5                  # motor index of G


class SimWorld(World):
    tick_s = 0.01

    def __init__(self, cell=None, seed: int = 0, *, sim=None, motion=None,
                 gripper_mm_per_step: float = GRIPPER_MM_PER_STEP):
        """cell: a cell model (runtime.cellmodel.CellModel) or the path of its TOML;
        seed: the simulation's (presentation scatter, vision error)."""
        from runtime.sim.cell import SimCell     # MuJoCo only when this world is chosen
        if sim is None:
            if cell is None:
                raise ValueError("the sim world needs a cell model")
            if isinstance(cell, (str, Path)):
                from runtime.cellmodel import load_cell
                cell = load_cell(cell)
            sim = SimCell.from_cell(cell, seed=seed)
        if sim.sir1 is None:
            raise ValueError(f"the emulated SIR-1 needs a cell with the SIR-1, not the {sim.robot.name}")
        self.sim = sim
        self.cell = sim.cell
        self.robot = sim.sir1
        self.mm_per_step = float(gripper_mm_per_step)
        sim.sensor.reset_frame()
        self._power_on = np.asarray(sim.true_load(), float)   # = the bias SimCell.reset took
        arm = self.robot.joints_to_steps(sim.joint_targets_deg())
        self.motors = KinematicWorld(tuple(arm) + (0,), motion=motion if motion is not None else motion_model())
        self.motors.t = sim.time
        self._targets = tuple(arm)
        self._closing: list[str] | None = None     # parts still to meet while the fingers close
        self._released: dict[str, float] = {}      # part -> when it was let go
        self._T_C_inv = G.inverse(self.cell.T_C_B.matrix())
        self.grasps: list[str] = []                # parts the gripper closed on, for tests
        # the cell model's belt, if it has one (runtime/sim/conveyor.py)
        from runtime.sim.conveyor import SimBelt
        conveyor = getattr(self.cell, "conveyor", None)
        self.belt = SimBelt(sim) if conveyor is not None and conveyor.given else None
        self._presenting: dict = {}                # part -> (its presentation, when it goes on)

    # ------------------------------------------------------------- World
    def step_to(self, t: float) -> None:
        """Advance towards t, at most MAX_CATCH_UP_S at a time: when the machine
        cannot simulate in real time, the world (its arm, its sensor) runs
        slow instead of holding the lock, and every device still answers."""
        sim = self.sim
        half = 0.5 * sim.timestep
        t = min(t, sim.time + MAX_CATCH_UP_S)
        while sim.time < t - half:
            self._chunk(min(CHUNK_S, t - sim.time))

    def run_until(self, t: float) -> None:
        """Advance to t however long it takes (tests, benchmarks)."""
        while self.sim.time < t - 0.5 * self.sim.timestep:
            self.step_to(t)

    def _chunk(self, dt: float) -> None:
        sim = self.sim
        self.motors.step_to(sim.time + dt)
        steps = self.motors.arm_steps()
        if steps[:5] != self._targets:
            self._targets = steps[:5]
            sim.command_joints_deg(self.robot.steps_to_joints(steps[:5]))
        if self._closing is not None:
            self._close_on(steps[GRIPPER])
        sim.advance(dt)
        if self._released:
            self._carry_off()

    def arm_steps(self) -> tuple[int, ...]:
        return self.motors.arm_steps()

    def command_move(self, delta: Sequence[int], levels: Sequence[int]) -> None:
        self.motors.command_move(delta, levels)
        g = int(delta[GRIPPER])
        if g > 0:                                   # opening: the part is free at once
            held = self.sim.held()
            self.sim.release()
            self._closing = None
            if held is not None:
                self._released[held] = self.sim.time
        elif g < 0 and self.sim.held() is None:
            self._closing = self._within_reach()

    def arm_moving(self) -> bool:
        return self.motors.arm_moving()

    def wrench(self) -> tuple[float, ...]:
        sim = self.sim
        if sim.sensor.over_range:      # the reading saturated: give the emulator the true load
            return tuple(float(v) for v in sim.true_load())
        return tuple(float(v) for v in sim.sensor_wrench() + self._power_on)

    def present(self, obj: str, stop: bool = False) -> tuple[float, ...] | None:
        """At once without a [conveyor] (the part lies at the end of the belt); else the belt
        starts presenting it (runtime/sim/conveyor.py) and grant() is asked as time passes."""
        from runtime.sim.cell import SimError
        self._released.pop(obj, None)
        if self.belt is not None:
            self._presenting[obj] = (self.belt.presenting(obj, stop_at_end=True if stop else None), self.sim.time)
            return self.grant(obj)
        try:
            seen = self.sim.present(obj)
        except SimError as exc:
            raise ValueError(str(exc)) from None
        return _pose6(seen)

    def grant(self, obj: str) -> tuple[float, ...] | None:
        """The GNT once the belt has located the part: pose, and on a moving belt velocity and age."""
        from runtime.sim.cell import SimError, frame_from_matrix
        if obj not in self._presenting:
            return None
        steps, resume = self._presenting[obj]
        try:
            while self.sim.time >= resume - 1e-9:
                resume = self.sim.time + next(steps)
        except StopIteration as done:
            del self._presenting[obj]
            g = done.value
            pose = _pose6(frame_from_matrix(g.pose))
            return pose + (tuple(g.velocity_mm_s) + (max(0.0, self.sim.time - g.t_s),) if g.moving else ())
        except SimError as exc:
            del self._presenting[obj]
            raise ValueError(str(exc)) from None
        self._presenting[obj] = (steps, resume)
        return None

    # ----------------------------------------------------------- gripper
    def width_mm(self, obj: str) -> float:
        """Across the jaws, as the planner takes it."""
        o = self.cell.objects[obj]
        return float(o.diameter_mm if o.shape == "cylinder" else min(o.size_mm[0], o.size_mm[1]))

    def _within_reach(self) -> list[str]:
        """Parts out on the cell, nearest the fingers first."""
        sim = self.sim
        grip = (sim.hand_pose() @ self.cell.tool.matrix())[:3, 3]
        names = [n for n, o in self.cell.objects.items()
                 if o.location.kind != "fixed" and sim._object(n).state == "placed"]
        return sorted(names, key=lambda n: float(np.linalg.norm(sim.object_pose(n)[:3, 3] - grip)))

    def _close_on(self, g: int) -> None:
        """The fingers are g steps open: meet every part as wide as that."""
        gap = g * self.mm_per_step
        closing = self._closing
        assert closing is not None      # called only while the fingers close
        for name in list(closing):
            if self.width_mm(name) < gap - 1e-9:
                continue
            closing.remove(name)
            if self.sim.grasp(name):
                self.motors.stop_motor(GRIPPER)     # stalled on the part
                self.grasps.append(name)
                self._closing = None
                return
        if not self.motors.motor_moving(GRIPPER):
            self._closing = None

    # ---------------------------------------------------------- conveyor
    def _carry_off(self) -> None:
        from runtime.sim.cell import CONVEYOR
        sim = self.sim
        for name, t in list(self._released.items()):
            if sim.time - t < CARRY_AFTER_S:
                continue
            del self._released[name]
            p = self._T_C_inv @ sim.object_pose(name)[:, 3]
            on_belt = (CONVEYOR["beyond_end_mm"] - CONVEYOR["length_mm"] <= p[0] <= CONVEYOR["beyond_end_mm"]
                       and abs(p[1]) <= CONVEYOR["width_mm"] / 2 and -5.0 <= p[2] <= 150.0)
            if on_belt:
                sim._park(sim._object(name))


def _pose6(frame) -> tuple[float, ...]:
    return tuple(float(v) for v in frame.xyz_mm) + tuple(float(v) for v in frame.rpy_deg)


def real_time_factor(cell, seconds: float = 2.0) -> float:
    """Simulated seconds per wall second of this world with the arm moving
    (a benchmark: the world must stay above 1 to serve the lines in real time)."""
    world = SimWorld(cell)
    t0 = time.perf_counter()
    world.command_move((0, 300, 300, 0, 0, 0), (7,) * 6)
    world.run_until(seconds)
    return seconds / (time.perf_counter() - t0)


if __name__ == "__main__":      # python -m runtime.emulators.sim_world CELL.toml
    import sys
    print(f"real-time factor {real_time_factor(sys.argv[1] if len(sys.argv) > 1 else 'programs/cells/thesis.toml'):.2f}")
