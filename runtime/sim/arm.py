"""The SIR-1 arm as MuJoCo bodies, built from the robot model's D-H data.

One source of truth: the link lengths, twists, couplings and ranges come from
runtime.robots.sir1 (sir1.toml). Body i carries joint i about its z axis and
holds body i+1 at Tz(d_i)·Tx(a_i)·Rx(α_i), the constant part of eq. 4.6, so
the MuJoCo chain reproduces A1·…·A5 exactly (tests/test_sim_arm.py checks it
against Sir1Model.fk).

Servos are position loops on the MOTOR angles ν = coupling·θ, as the arm is
driven: the elbow motor sets θ2 + θ3 through the four-bar (sir1.toml,
decision 4), so its servo acts on a fixed tendon θ2 + θ3. The motor ranges
are tendon/joint limits the commands are clipped inside.

The passive compliance of §5.4.2 — "joint 1 (base joint) and joint 5 (roll
joint) have an important backlash, the rest of the joints are much stiffer" —
is a passive hinge in series after the servo of each joint that the robot's
data ([backlash] of sir1.toml) names: free within ± its band (held only by a
little Coulomb friction and a weak centring spring), hard stops at the ends. The encoders sit on the motors, so
the robot's own kinematics do not see the backlash. With the hand pointing
down the roll axis is the peg's own axis, so joint 5's backlash turns a round
peg about itself and gives it no lateral give; the thesis credits it with
"rotation around the x-axis", which it only is for other hand poses.

The static loads (links and a held part) are carried by the servos' integral
action on the real arm; here by gravity compensation, so the servo stiffness
([servo] of sir1.toml) is what a contact force meets.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from runtime.sim import gripper
from runtime.sim import settings as S

JOINTS = ("j1", "j2", "j3", "j4", "j5")

# Link masses (kg) and visual radii (m); SIR-1 payload is 2 kg (§3.2.2).
LINK_MASS = (3.0, 1.5, 1.0, 0.3, 0.3)
GRIPPER_MASS = 0.3


@dataclass(frozen=True)
class ArmHandles:
    """Names inside the compiled model the cell needs."""
    joints: tuple[str, ...] = JOINTS
    backlash: tuple[str, ...] = ("j1_backlash", "j5_backlash")
    actuators: tuple[str, ...] = ("m1", "m2", "m3", "m4", "m5")
    wrist_body: str = "wrist"
    wrist_site: str = "wrist"
    grip_site: str = "grip"


def _quat_rx(deg: float) -> list[float]:
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.array([1.0, 0.0, 0.0]), np.radians(deg))
    return list(q)


def _no_collide(body, **kw):
    return body.add_geom(contype=0, conaffinity=0, group=1, **kw)


def build_arm(spec: mujoco.MjSpec, robot, tool_xyz_mm=(0.0, 0.0, 60.0)) -> ArmHandles:
    """Add the arm to `spec` with {B} at the world origin. `robot` is a Sir1Model
    whose data give its servos and backlash."""
    if robot.servo is None:
        raise ValueError(f"{robot.source}: no [servo] table: the simulated arm needs the servo stiffness")
    kp, armature = robot.servo.stiffness_nm_rad, robot.servo.armature_kg_m2
    play = {b.joint - 1: b for b in robot.backlash}
    links = robot.links            # (alpha_deg, a_mm, d_mm) per joint
    world = spec.worldbody
    base = world.add_body(name="sir1_base")
    _no_collide(base, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.06, 0.10], pos=[0, 0, -0.10],
                rgba=[0.35, 0.35, 0.4, 1])

    parent = base
    bodies = []
    for i in range(5):
        name = f"link{i + 1}"
        if i == 0:
            pos, quat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
        else:
            alpha, a, d = links[i - 1]
            pos, quat = [a / 1000.0, 0, d / 1000.0], _quat_rx(alpha)
        body = parent.add_body(name=name, pos=pos, quat=quat)
        body.add_joint(name=JOINTS[i], type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                       armature=armature[i], limited=False)
        if i in play:
            _no_collide(body, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], mass=0.05)
            body.gravcomp = 1.0
            # Backlash: a passive hinge right after the servo (see the module notes).
            bl = play[i]
            body = body.add_body(name=f"{name}_play")
            b = np.radians(bl.band_deg)
            body.add_joint(name=f"j{i + 1}_backlash", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                           limited=True, range=[-b, b], stiffness=bl.spring_nm_rad,
                           frictionloss=bl.friction_nm, armature=1e-4,
                           solref_limit=list(S.EQ_SOLREF), solimp_limit=list(S.EQ_SOLIMP))
        _link_visual(body, i, links)
        body.gravcomp = 1.0
        bodies.append(body)
        parent = body

    # The wrist frame {W} = D-H frame 5 (link 5 has d5 = a5 = 0, α5 = 0).
    alpha, a, d = links[4]
    wrist = parent.add_body(name="wrist", pos=[a / 1000.0, 0, d / 1000.0], quat=_quat_rx(alpha))
    wrist.gravcomp = 1.0
    wrist.add_site(name="wrist", size=[0.004] * 3)
    tx, ty, tz = (v / 1000.0 for v in tool_xyz_mm)
    wrist.add_site(name="grip", pos=[tx, ty, tz], size=[0.003] * 3)
    # Gripper: a palm and two fingers reaching to the grip frame, solid (gripper.py); the
    # grasp itself is a weld (cell.py), the fingers are set to the part's width.
    gripper.add_fingers(wrist, tz, GRIPPER_MASS)

    # Motor servos on ν = coupling·θ (a fixed tendon per motor).
    for k, motor in enumerate(robot.motors):
        tendon = spec.add_tendon(name=f"nu{k + 1}")
        for j, coef in enumerate(motor.coupling):
            if coef:
                tendon.wrap_joint(JOINTS[j], float(coef))
        lo, hi = (np.radians(v) for v in motor.range_deg)
        tendon.limited = True
        tendon.range = [lo, hi]
        tendon.solref_limit = list(S.EQ_SOLREF)
        tendon.solimp_limit = list(S.EQ_SOLIMP)
        act = spec.add_actuator(name=f"m{k + 1}", target=f"nu{k + 1}", trntype=mujoco.mjtTrn.mjTRN_TENDON)
        act.set_to_position(kp=kp[k], dampratio=robot.servo.damping_ratio)
    # The elbow-up IK keeps θ3 in its own range (sir1.toml [elbow_up]).
    lo3, hi3 = robot.theta3_range_deg
    j3 = spec.joint(JOINTS[2])
    j3.limited = True
    j3.range = [np.radians(lo3), np.radians(hi3)]
    j3.solref_limit = list(S.EQ_SOLREF)
    j3.solimp_limit = list(S.EQ_SOLIMP)
    return ArmHandles(backlash=tuple(f"j{b.joint}_backlash" for b in robot.backlash))


def _link_visual(body, i: int, links) -> None:
    """A capsule along the link and the link's mass (frames as in D-H). The upper arm, the
    forearm and the wrist housing are solid (gripper.py); the base is out of every reach."""
    rgba = [0.85, 0.55, 0.15, 1]
    m = LINK_MASS[i]
    if i == 0:
        _no_collide(body, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.05, 0.04], pos=[0, 0, -0.04],
                    mass=m, rgba=rgba)
        return
    a = links[i][1] / 1000.0
    if a > 0:
        body.add_geom(name=("upper_arm", "forearm")[i - 1] if i <= 2 else f"link{i + 1}",
                      type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, a, 0, 0],
                      size=[gripper.LINK_RADIUS_M, 0, 0], mass=m, rgba=rgba, **gripper.arm_kw())
    elif i == 3:
        body.add_geom(name="wrist_housing", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                      size=[gripper.SHOULDER_RADIUS_M, 0, 0], mass=m, rgba=rgba, **gripper.arm_kw())
    else:
        _no_collide(body, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.03, 0, 0], mass=m, rgba=rgba)
