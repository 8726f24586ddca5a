"""Any robot's arm as MuJoCo bodies, from its own data (Robot.body) alone.

Body i carries joint i, a hinge about its z axis limited to the robot's joint
range, and holds body i+1 at Rz(offset_i)·Tz(d_i)·Tx(a_i)·Rx(α_i) (its
standard D-H row), so that the joint angles are the robot's own and the flange
body sits where Robot.forward() puts it. Each joint has a position servo with
the robot's servo stiffness (N·m/rad) and damping ratio, and its reflected
inertia as armature; the figures a robot marks as assumed (UR publishes no
joint stiffness) are listed in BodyArm.assumed, so that a result that depends
on them can say so.

The link masses sit at their centres of mass (at the link frame's origin when
the robot gives none) and are carried by gravity compensation, as a real arm's
servos carry them: the servo stiffness is what a contact force meets.

The links are solid where the robot's data give them shapes (Robot.body.shapes:
capsules and cylinders in the D-H frames, massless): arm shapes (gripper.arm_kw)
that meet the cell's fixed geometry and its placed parts, never one another nor
a held part, so that any contact one makes is a collision (backend.py stops on
it and names the shape). A robot without shapes has a visual arm.

This is the generic arm. The SIR-1's simulated arm stays arm.py, which adds
what D-H rows do not hold: its motors drive joint combinations (the elbow
motor sets θ2 + θ3) and joints 1 and 5 have backlash.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from runtime.robots.base import LinkShape, Robot
from runtime.sim import gripper
from runtime.sim import settings as S

_SHAPE_KIND = {"capsule": mujoco.mjtGeom.mjGEOM_CAPSULE, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER}


@dataclass(frozen=True)
class BodyArm:
    """Names inside the compiled model, and which of the arm's figures are assumed."""
    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    flange_body: str
    flange_site: str
    assumed: tuple[str, ...]


def _quat_rz_rx(rz_deg: float, rx_deg: float) -> list[float]:
    qz, qx, q = np.zeros(4), np.zeros(4), np.zeros(4)
    mujoco.mju_axisAngle2Quat(qz, np.array([0.0, 0.0, 1.0]), np.radians(rz_deg))
    mujoco.mju_axisAngle2Quat(qx, np.array([1.0, 0.0, 0.0]), np.radians(rx_deg))
    mujoco.mju_mulQuat(q, qz, qx)
    return list(q)


def _angles(spec: mujoco.MjSpec, *deg: float) -> list[float]:
    """Angles in the unit the spec compiles with (MjSpec's default is degrees)."""
    return [float(v) if spec.compiler.degree else float(np.radians(v)) for v in deg]


def _child_pose(link) -> tuple[list[float], list[float]]:
    """Where body i+1 sits in body i: Rz(offset)·Tz(d)·Tx(a)·Rx(α), in m."""
    off = np.radians(link.theta_offset_deg)
    a, d = link.a_mm / 1000.0, link.d_mm / 1000.0
    return [a * np.cos(off), a * np.sin(off), d], _quat_rz_rx(link.theta_offset_deg, link.alpha_deg)


def _add_shape(body, shape: LinkShape, child_pos, child_quat) -> None:
    """A link's solid, given in D-H frame i, on body i (frame i is the child pose in it); massless:
    the link's mass is at its centre of mass above."""
    ends = []
    for p in (shape.from_mm, shape.to_mm):
        v = np.zeros(3)
        mujoco.mju_rotVecQuat(v, np.asarray(p, dtype=float) / 1000.0, np.asarray(child_quat))
        ends.extend(v + child_pos)
    body.add_geom(name=shape.name, type=_SHAPE_KIND[shape.kind], fromto=[float(v) for v in ends],
                  size=[shape.radius_mm / 1000.0, 0, 0], density=0.0, rgba=[0.55, 0.7, 0.85, 0.6],
                  **gripper.arm_kw())


def build_body_arm(spec: mujoco.MjSpec, robot: Robot, prefix: str = "arm") -> BodyArm:
    """Add `robot`'s arm to `spec` with its base frame {B} at the world origin."""
    body_data = robot.body
    links = body_data.links
    n = len(links)
    masses = body_data.masses_kg.values
    stiffness = body_data.servo_stiffness_nm_rad.values
    armature = body_data.armature_kg_m2.values
    for what, values in (("link masses", masses), ("servo stiffness", stiffness), ("armature", armature)):
        if len(values) != n:
            raise ValueError(f"{robot.name}: {len(values)} {what} for {n} joints")
    coms = body_data.centres_of_mass_mm or tuple((0.0, 0.0, 0.0) for _ in links)
    parent = spec.worldbody
    pos, quat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
    joints, actuators = [], []
    for i, (link, (lo, hi)) in enumerate(zip(links, robot.joint_limits_deg)):
        body = parent.add_body(name=f"{prefix}_link{i + 1}", pos=pos, quat=quat)
        body.gravcomp = 1.0
        name = f"{prefix}_j{i + 1}"
        body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                       armature=float(armature[i]), limited=True, range=_angles(spec, lo, hi),
                       solref_limit=list(S.EQ_SOLREF), solimp_limit=list(S.EQ_SOLIMP))
        # The link's mass at its centre of mass, which the robot gives in D-H frame i
        # (body i+1's frame); body i's frame differs from it by the child pose.
        child_pos, child_quat = _child_pose(link)
        com = np.zeros(3)
        mujoco.mju_rotVecQuat(com, np.asarray(coms[i], dtype=float) / 1000.0, np.asarray(child_quat))
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0], pos=list(com + child_pos),
                      mass=float(masses[i]), contype=0, conaffinity=0, group=1, rgba=[0.6, 0.65, 0.7, 1])
        for shape in (s for s in body_data.shapes if s.link == i + 1):
            _add_shape(body, shape, child_pos, child_quat)
        act = spec.add_actuator(name=f"{prefix}_m{i + 1}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=float(stiffness[i]), dampratio=float(body_data.servo_damping_ratio))
        joints.append(name)
        actuators.append(act.name)
        parent, pos, quat = body, child_pos, child_quat
    flange = parent.add_body(name=f"{prefix}_flange", pos=pos, quat=quat)
    flange.gravcomp = 1.0
    flange.add_site(name=f"{prefix}_flange", size=[0.004] * 3)
    assumed = tuple(what for what, sourced in (("link masses", body_data.masses_kg),
                                                ("servo stiffness", body_data.servo_stiffness_nm_rad),
                                                ("armature", body_data.armature_kg_m2)) if sourced.assumed)
    return BodyArm(tuple(joints), tuple(actuators), flange.name, f"{prefix}_flange", assumed)
