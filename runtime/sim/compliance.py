"""Passive compliance between the wrist and the part, as MuJoCo joints.

Two things a real cell has between its wrist and the part it inserts, both
from the cell model (runtime.cellmodel Gripper and Rcc), built as a chain of
bodies under the wrist; the grasp weld holds the part to the chain's last
body, so every force on the part goes through them:

* the **grasp** ([gripper]): two flat pads pressed on the part with the grip
  force F along a pad length L. The part can pivot in them about both axes
  through the grip point {G}: elastically (the pads' tilt stiffness k), and
  by slipping once the moment reaches the slip moment M_s — a spring in series
  with a Coulomb slider (a Jenkins element), one hinge per axis whose spring's
  rest angle moves by the slip: |k·(q − q_rest)| never exceeds M_s
  (ComplianceState.slip, at every sensor period; MuJoCo's own frictionloss
  creeps under a steady moment on a light pivot). The slip moments are those
  of two line contacts of length L:
    about the pads' normal ({G} x, the jaws' closing axis), the contact lines
    turn in the pads against friction: M = 2 · μF · L/4 = μ·F·L/2;
    about {G} y the part tips about the pads' edges, each pad's F moving to
    one end: M = 2 · F · L/2 = F·L.
  A slip is permanent for the grasp (no spring pulls it back): the part stays
  turned in the fingers until they open. Axial slip (2μF along the part) is
  not modelled: the insertion forces stay far below it.
* an optional **remote-centre compliance** ([rcc], Whitney and Nevins's RCC of
  the Draper Lab; D. E. Whitney, "Quasi-static assembly of compliantly
  supported rigid parts", J. Dyn. Sys. Meas. Control 104:65, 1982): an ideal
  RCC is a diagonal stiffness at its compliance centre, a point `centre_mm`
  beyond {G} along its approach: two slides across the approach (lateral
  stiffness) and two hinges through the centre (angular stiffness), each
  limited to the device's travel, axially rigid. A force through the centre
  only shifts the part; a moment about it only turns it.

The chain's bodies weigh little (`LINK_MASS_KG`, carried by gravity
compensation like the arm); the joints' damping is the given damping ratio
against the load they carry (the heaviest part, `load`), and a small armature
keeps the stiff, light pivots stable at the 0.5 ms step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from runtime.sim import settings as S

LINK_MASS_KG = 0.01          # each body of the chain (the RCC's moving plate, the pads)
RCC_MASS_KG = 0.2            # what moves on the RCC's output plate besides the part (gripper body)
RCC_MASS_AT = 1.0 / 3.0      # where that mass sits, as a fraction of the way from {W} to {G}
ARMATURE = 2e-5              # kg·m² on each pivot (numerical: light pivots at a 0.5 ms step)
PAD_DAMPING_RATIO = 0.3      # rubber pads (loss factor ~0.6)
GRASP_WELD_SOLIMP = (0.99, 0.9999, 0.0001, 0.5, 2.0)
HAND_BODY = "hand"           # the body the grasp weld holds the part to


@dataclass(frozen=True)
class Compliance:
    """What the chain is made of: its joints by role and the body the part is welded to."""
    hand_body: str
    rcc_slides: tuple[str, ...] = ()
    rcc_hinges: tuple[str, ...] = ()
    pad_hinges: tuple[str, ...] = ()
    slip_nm: tuple[float, ...] = ()      # per pad hinge
    centre_in_wrist_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    settings: dict = field(default_factory=dict)      # the figures used, for reports

    @property
    def weld_solimp(self) -> tuple:
        """The grasp weld's impedance. A soft constraint's stiffness scales with the
        inertia it holds: welded to the arm's wrist, the cell's EQ_SOLIMP; welded
        to the chain's light hand it would be a spring as soft as the pads (under
        0.03 N·m it gave 0.09°), so there it is near-rigid (d up to 0.9999)."""
        return S.EQ_SOLIMP if not self.joints else GRASP_WELD_SOLIMP

    @property
    def joints(self) -> tuple[str, ...]:
        return self.rcc_slides + self.rcc_hinges + self.pad_hinges

    @property
    def grasp_joints(self) -> tuple[str, ...]:
        """The joints a fresh grasp starts at zero (the pads at rest on the part)."""
        return self.pad_hinges


def slip_moments_nm(gripper) -> tuple[float, float]:
    """(about {G} x, about {G} y): the moments at which the part slips or tips in the pads."""
    f, length_m, mu = gripper.grip_force_n, gripper.pad_length_mm / 1000.0, gripper.pad_friction
    return (mu * f * length_m / 2.0, f * length_m)


def _damping(ratio: float, k: float, inertia: float) -> float:
    return 2.0 * ratio * math.sqrt(k * inertia)


def build(spec: mujoco.MjSpec, wrist, tool_matrix_mm: np.ndarray, gripper=None, rcc=None,
          load_kg: float = 0.2, load_lever_mm: float = 30.0) -> Compliance:
    """Add the chain under `wrist` (an MjSpec body: the wrist frame {W});
    `tool_matrix_mm` is {G} in {W}; `rcc` is mounted when given. With neither
    a gripper nor an RCC the part is welded to the wrist itself (a rigid grasp)."""
    R_G = np.asarray(tool_matrix_mm, float)[:3, :3]
    p_G = np.asarray(tool_matrix_mm, float)[:3, 3] / 1000.0
    x_G, y_G, z_G = (R_G[:, k] for k in range(3))
    inertia = load_kg * (load_lever_mm / 1000.0) ** 2
    parent, name = wrist, wrist.name
    slides, hinges, pads = [], [], []
    centre = p_G.copy()
    settings = {}
    if rcc is not None:                     # mounted (fitted_rcc decides)
        centre = p_G + z_G * rcc.centre_mm / 1000.0
        body = parent.add_body(name="rcc_plate")
        body.gravcomp = 1.0
        # the gripper's body rides on the output plate, about a third of the way to {G}
        at = p_G * RCC_MASS_AT
        _mass(body, RCC_MASS_KG, at)
        i_tilt = RCC_MASS_KG * float(np.sum((at - centre) ** 2)) + load_kg * (rcc.centre_mm / 1000.0) ** 2
        k_lat = rcc.lateral_stiffness_n_mm * 1000.0                  # N/m
        k_ang = math.degrees(rcc.angular_stiffness_nm_deg)            # N·m/rad
        travel = rcc.lateral_travel_mm / 1000.0
        tilt = math.radians(rcc.angular_travel_deg)
        for ax, axis in (("x", x_G), ("y", y_G)):
            j = body.add_joint(name=f"rcc_slide_{ax}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(axis),
                               pos=list(centre), stiffness=k_lat, limited=True, range=[-travel, travel],
                               damping=_damping(rcc.damping_ratio, k_lat, RCC_MASS_KG + load_kg),
                               armature=1e-3, solref_limit=list(S.EQ_SOLREF), solimp_limit=list(S.EQ_SOLIMP))
            slides.append(j.name)
        for ax, axis in (("x", x_G), ("y", y_G)):
            j = body.add_joint(name=f"rcc_tilt_{ax}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis),
                               pos=list(centre), stiffness=k_ang, limited=True, range=[-tilt, tilt],
                               damping=_damping(rcc.damping_ratio, k_ang, i_tilt), armature=ARMATURE,
                               solref_limit=list(S.EQ_SOLREF), solimp_limit=list(S.EQ_SOLIMP))
            hinges.append(j.name)
        settings["rcc"] = {"lateral_n_m": k_lat, "angular_nm_rad": k_ang,
                           "centre_beyond_G_mm": rcc.centre_mm}
        parent, name = body, body.name
    if gripper is not None:
        k_pad = math.degrees(gripper.pad_stiffness_nm_deg)            # N·m/rad
        held = parent.add_body(name=HAND_BODY)
        held.gravcomp = 1.0
        _mass(held, LINK_MASS_KG)
        for ax, axis in (("x", x_G), ("y", y_G)):
            j = held.add_joint(name=f"pad_tilt_{ax}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis),
                               pos=list(p_G), stiffness=k_pad, armature=ARMATURE,
                               damping=_damping(PAD_DAMPING_RATIO, k_pad, inertia))
            pads.append(j.name)
        settings["grasp"] = {"pad_nm_rad": k_pad, "slip_nm": slip_moments_nm(gripper)}
        parent, name = held, held.name
    slip = slip_moments_nm(gripper) if gripper is not None else ()
    return Compliance(name, tuple(slides), tuple(hinges), tuple(pads), tuple(slip), centre, settings)


def _mass(body, kg: float, at=(0.0, 0.0, 0.0)) -> None:
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.005, 0, 0], mass=kg, pos=list(at),
                  contype=0, conaffinity=0, group=3)


class ComplianceState:
    """Reads and resets the chain's joints in a compiled model."""

    def __init__(self, model, handles: Compliance):
        self.handles = handles
        self._qpos = {j: int(model.joint(j).qposadr[0]) for j in handles.joints}
        self._dof = {j: int(model.joint(j).dofadr[0]) for j in handles.joints}
        self.hand_body = model.body(handles.hand_body).id
        self._model = model
        self._pad_qpos = np.array([self._qpos[j] for j in handles.pad_hinges], int)
        self._pad_k = np.array([model.jnt_stiffness[model.joint(j).id] for j in handles.pad_hinges])
        self._slip_nm = np.array(handles.slip_nm, float)
        # slip()'s test in plain floats, every sensor period: (qpos address, slip angle) per pad
        self._pad_limit = list(zip(self._pad_qpos.tolist(), (self._slip_nm / self._pad_k).tolist()))

    def zero(self, data, joints=None) -> None:
        """The joints (default: all) at rest, their springs' rest angles too (no slip yet)."""
        for j in (self.handles.joints if joints is None else joints):
            data.qpos[self._qpos[j]] = 0.0
            data.qvel[self._dof[j]] = 0.0
            self._model.qpos_spring[self._qpos[j]] = 0.0

    def slip(self, data) -> None:
        """The Coulomb slider behind each pad spring: where the pad's moment
        would exceed the slip moment, the rest angle follows the part."""
        qpos, spring = data.qpos, self._model.qpos_spring
        for a, limit in self._pad_limit:         # (the same differences as below, one pad at a time)
            if abs(qpos[a] - spring[a]) > limit:
                break
        else:
            return                               # no pad slips (or no pads)
        q = data.qpos[self._pad_qpos]
        rest = self._model.qpos_spring[self._pad_qpos]
        limit = self._slip_nm / self._pad_k
        over = abs(q - rest) > limit
        if over.any():
            self._model.qpos_spring[self._pad_qpos] = np.where(over, q - np.sign(q - rest) * limit, rest)

    def slipped_deg(self) -> dict:
        """How far the part has turned in the pads for good, per axis (degrees)."""
        return {j: math.degrees(float(self._model.qpos_spring[self._qpos[j]])) for j in self.handles.pad_hinges}

    def deflection(self, data) -> dict:
        """Each joint's displacement now: slides in mm, hinges in degrees."""
        out = {}
        for j, a in self._qpos.items():
            v = float(data.qpos[a])
            out[j] = v * 1000.0 if "slide" in j else math.degrees(v)
        return out


def fitted_rcc(cell, fit: bool | None):
    """The cell model's RCC if it is to be mounted: `fit` None follows its
    `fitted`; True mounts it (a cell without [rcc] cannot); False leaves it off."""
    rcc = getattr(cell, "rcc", None)
    if fit is None:
        return rcc if rcc is not None and rcc.fitted else None
    if not fit:
        return None
    if rcc is None:
        raise ValueError(f"the cell model {cell.name!r} describes no RCC ([rcc]) to fit")
    return rcc


def load_of(cell) -> tuple[float, float]:
    """The heaviest movable part and its lever from {G} to its centre (kg, mm):
    what the compliance's damping is set against."""
    best = (0.2, 30.0)
    movable = [o for o in cell.objects.values() if o.location.kind != "fixed"]
    if movable:
        o = max(movable, key=lambda o: o.mass_kg)
        best = (o.mass_kg, max(10.0, float(np.linalg.norm(o.grasp.xyz_mm))))
    return best


def describe(cell, fit: bool | None) -> dict:
    """The compliance of a bench's cell in words, for its conditions (no MuJoCo needed)."""
    g = getattr(cell, "gripper", None)
    grasp = "rigid (no [gripper] in the cell model)" if g is None else (
        f"pivots in the pads: {g.pad_stiffness_nm_deg:g} N·m/deg, slips at "
        + " / ".join(f"{m:.2f}" for m in slip_moments_nm(g)) + " N·m about {G} x / y")
    rcc = fitted_rcc(cell, fit)
    text = "none" if rcc is None else (
        f"fitted: {rcc.lateral_stiffness_n_mm:g} N/mm, {rcc.angular_stiffness_nm_deg:g} N·m/deg about "
        f"a centre {rcc.centre_mm:g} mm beyond {{G}}")
    return {"grasp": grasp, "rcc": text}
