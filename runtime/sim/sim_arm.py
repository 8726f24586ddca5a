"""The cell's robot as the simulated cell drives it: one small adapter per kind of arm.

The SimCell commands joint targets and reads joint angles; how a joint vector
becomes servo set-points, and which limits it is clipped inside, depend on
the arm:

* the SIR-1 (arm.py): its motors drive joint combinations (the elbow motor
  sets θ2 + θ3) and joints 1 and 5 have backlash, so it keeps its own model;
* any other robot (body_arm.py): one position servo per joint, built from the
  robot's own data (Robot.body), the set-point the joint angle itself.

`for_robot` picks the adapter; no other module of the simulator asks which
arm it is.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from runtime.robots.base import Robot
from runtime.robots.sir1 import Sir1Model
from runtime.robots.sir1_robot import sir1_model_of
from runtime.sim import arm as arm_mod
from runtime.sim import body_arm, gripper

LIMIT_MARGIN_DEG = 1e-3     # targets stay a hair inside the limits, so the servos never press on a stop


@dataclass(frozen=True)
class ArmNames:
    """Names inside the compiled model the cell needs."""
    joints: tuple[str, ...]
    backlash: tuple[str, ...]       # passive joints a scene resets to 0 (the SIR-1's play)
    flange_body: str                # the body tools (and the grasp weld) hang from


class SimArm:
    """What SimCell needs of an arm besides the Robot: build it, clip and set its targets."""

    robot: Robot
    sir1: Sir1Model | None = None   # the SIR-1's own model, for what only it has (steps, the emulator)
    names: ArmNames

    def build(self, spec: mujoco.MjSpec, tool_xyz_mm: npt.ArrayLike) -> ArmNames:
        raise NotImplementedError

    def add_gripper(self, body, tool_xyz_mm: npt.ArrayLike) -> None:
        """The solid palm and fingers (gripper.py) on `body`, the one the grasp hangs from (the
        flange, or a flange sensor's tool side), when the arm's own model has not built them."""

    def clip(self, q: npt.ArrayLike) -> np.ndarray:
        """The nearest joint vector inside the limits the servos are held to."""
        raise NotImplementedError

    def setpoints_rad(self, q: npt.ArrayLike) -> np.ndarray:
        """The actuators' controls for joint targets q (degrees)."""
        raise NotImplementedError


class Sir1SimArm(SimArm):
    """The SIR-1 of arm.py: servos on the motor angles, clipped to the motor and θ3 ranges."""

    def __init__(self, robot: Robot, model: Sir1Model):
        self.robot, self.sir1 = robot, model
        lo = np.array([mo.range_deg[0] for mo in model.motors]) + LIMIT_MARGIN_DEG
        hi = np.array([mo.range_deg[1] for mo in model.motors]) - LIMIT_MARGIN_DEG
        self._motor_limits = (lo, hi)
        lo3, hi3 = model.theta3_range_deg
        self._theta3 = (lo3 + LIMIT_MARGIN_DEG, hi3 - LIMIT_MARGIN_DEG)

    def build(self, spec: mujoco.MjSpec, tool_xyz_mm: npt.ArrayLike) -> ArmNames:
        h = arm_mod.build_arm(spec, self.sir1, tuple(float(v) for v in np.asarray(tool_xyz_mm)))
        self.names = ArmNames(tuple(h.joints), tuple(h.backlash), h.wrist_body)
        return self.names

    def clip(self, q: npt.ArrayLike) -> np.ndarray:
        rm = self.sir1
        assert rm is not None
        q = np.array(q, float)
        lo, hi = self._motor_limits
        lo3, hi3 = self._theta3
        nu = rm.coupling @ q
        if np.all(nu >= lo) and np.all(nu <= hi) and lo3 <= q[2] <= hi3:
            return q
        for _ in range(3):
            q = np.linalg.solve(rm.coupling, np.clip(rm.coupling @ q, lo, hi))
            q[2] = min(max(q[2], lo3), hi3)
        return q

    def setpoints_rad(self, q: npt.ArrayLike) -> np.ndarray:
        assert self.sir1 is not None
        return np.radians(self.sir1.motor_angles(q))


class BodySimArm(SimArm):
    """Any robot from its own data (body_arm.py): a servo per joint, clipped to the joint ranges."""

    def __init__(self, robot: Robot):
        self.robot = robot
        limits = np.array(robot.joint_limits_deg, dtype=float)
        self._lo = limits[:, 0] + LIMIT_MARGIN_DEG
        self._hi = limits[:, 1] - LIMIT_MARGIN_DEG

    def build(self, spec: mujoco.MjSpec, tool_xyz_mm: npt.ArrayLike) -> ArmNames:
        arm = body_arm.build_body_arm(spec, self.robot)
        flange = spec.body(arm.flange_body)
        t = [float(v) / 1000.0 for v in np.asarray(tool_xyz_mm)]
        flange.add_site(name="grip", pos=t, size=[0.003] * 3)
        # the gripper's mass (0.3 kg: palm and fingers) on the flange, ahead of a flange sensor, as
        # the arm has always carried it: hidden mass only (group 3, no contact). The gripper one
        # sees and that touches is add_gripper's, massless, on what the grasp hangs from.
        flange.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.015, 0.01], pos=[0, 0, 0.01],
                        contype=0, conaffinity=0, group=3, mass=0.2, rgba=[0.2, 0.2, 0.25, 0])
        for side in (-1, 1):
            flange.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.004, 0.01, max(t[2] - 0.01, 0.002) / 2],
                            pos=[side * 0.017, 0, 0.01 + max(t[2] - 0.01, 0.002) / 2], contype=0,
                            conaffinity=0, group=3, mass=0.05, rgba=[0.25, 0.25, 0.3, 0])
        self.names = ArmNames(arm.joints, (), arm.flange_body)
        return self.names

    def add_gripper(self, body, tool_xyz_mm: npt.ArrayLike) -> None:
        # the SIR-1's palm and fingers (gripper.py), to this arm's grip frame: they close along
        # {G} y at the grasp model's widths (runtime/jaws.py), as the SIR-1's do
        gripper.add_fingers(body, float(np.asarray(tool_xyz_mm, float)[2]) / 1000.0, 0.0)

    def clip(self, q: npt.ArrayLike) -> np.ndarray:
        return np.clip(np.array(q, float), self._lo, self._hi)

    def setpoints_rad(self, q: npt.ArrayLike) -> np.ndarray:
        return np.radians(np.asarray(q, dtype=float))


def for_robot(robot: Robot) -> SimArm:
    """The SIR-1's own simulated arm for the SIR-1, the generic one for any other robot."""
    model = sir1_model_of(robot)
    return Sir1SimArm(robot, model) if model is not None else BodySimArm(robot)
