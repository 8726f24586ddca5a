"""PUSH_TWIST: a bayonet — lugs in L-slots, a preloaded spring, a detent at the end of the twist.

Physics
-------
The cap's lugs (boxes) run in the socket's L-slots (walls tiled from boxes,
so every contact is box–box): down the entry leg, against a spring plate on
a preloaded joint spring (F = F0 + k·x), to the slot's floor at the slot
depth D; then round the horizontal leg through the twist angle φ to the end
wall, where the torque rises; released, the spring lifts the lugs into the
detent notch at the end of the leg (a rise e), whose side walls stop the cap
turning back and whose ceiling stops it lifting. The forces a controller sees
(geometry and spring as in bayonet-coupling practice, e.g. IEC 61169-8's BNC,
and the push-and-turn closures of packaging):

* push: F = F0 + k·(z − z_spring) once the cap meets the spring, then a jump at
  the floor (z = D);
* twist: the friction of the lugs on the floor under the push, μ·F·r_lug, then
  a jump at the end wall (φ_stop = φ + the notch's clearance);
* release: the cap rises by the leg's clearance + e into the notch; locked.

Ways it goes wrong (outcomes of `push_twist`):
* ``short_push`` — the push stops before the slot depth: the lugs land on the
  socket's rim (cap turned off the entry legs), or FORCETHR below the spring's
  force at the slot depth;
* ``early_stop`` — the twist meets a wall before the angle (twisting before
  the lugs reach the horizontal leg, or an ANGLE beyond the slot's twist);
* ``not_locked`` — after release the cap turns back or lifts under the check
  load (a twist short of the detent).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from runtime.sim import settings as S
from runtime.sim.contacts.scene import MM, contact_kw

LUG_GROUP = S.GROUP_MODEL_A    # contype of the lugs; the slot walls' conaffinity
PLATE_GROUP = S.GROUP_MODEL_B  # the cap's plate and the spring plate
PUSH_KP, PUSH_KV = 2e5, 600.0       # N/m, N·s/m: the arm along the axis (assumed stiff guarded move)
TWIST_KP, TWIST_KV = 20.0, 0.08     # N·m/rad, N·m·s/rad: the wrist roll
ARMATURE_SLIDE = 0.5       # kg: the arm's mass along the axis
ARMATURE_HINGE = 1e-4      # kg·m²: the wrist's inertia
TILE_DEG = 4.0             # wall tiles span at most this much arc


@dataclass(frozen=True)
class BayonetSpec:
    socket_mm: float = 20.1       # the socket's bore
    lugs: int = 2
    lug_width_mm: float = 3.0     # tangential
    lug_height_mm: float = 2.0    # axial
    lug_radial_mm: float = 1.5    # how far a lug stands out of the spigot
    slot_depth_mm: float = 8.0    # the lugs' bottom at the slot's floor
    twist_deg: float = 30.0
    leg_clearance_mm: float = 0.5  # the horizontal leg is this much higher than a lug
    detent_mm: float = 1.0        # the notch's rise
    spring_start_mm: float = 5.0  # depth where the spigot meets the spring plate
    spring_rate_n_mm: float = 2.0
    spring_preload_n: float = 3.0
    mu: float = 0.3

    @property
    def r_lug_mm(self) -> float:
        return self.socket_mm / 2 + self.lug_radial_mm / 2 - 0.3

    @property
    def spring_force_at_depth_n(self) -> float:
        return self.spring_preload_n + self.spring_rate_n_mm * (self.slot_depth_mm - self.spring_start_mm)

    @property
    def notch_half_deg(self) -> float:
        return math.degrees((self.lug_width_mm / 2 + 0.3) / self.r_lug_mm)

    @property
    def entry_half_deg(self) -> float:
        return math.degrees((self.lug_width_mm / 2 + 0.5) / self.r_lug_mm)

    @property
    def stop_deg(self) -> float:
        """Where a lug meets the end wall (its centre's angle; the lug's outer corner touches first).

        The wall is tiled from chord boxes, which reach a little further round
        inside their arc: the stop in the scene is up to ~2° earlier."""
        corner = math.degrees(math.atan2(self.lug_width_mm / 2, self.r_lug_mm + self.lug_radial_mm / 2))
        return self.twist_deg + self.notch_half_deg - corner


def bayonet_from_cell(cap, cap_side, socket) -> BayonetSpec:
    """A cap's lugged spigot in a bayonet socket of the cell model."""
    c, s = cap_side.param, socket.param
    return BayonetSpec(socket_mm=socket.diameter_mm, lugs=int(c("lugs")), lug_width_mm=c("lug_width"),
                       lug_height_mm=c("lug_height"), lug_radial_mm=c("lug_radial"), slot_depth_mm=s("slot_depth"),
                       twist_deg=socket.twist_deg, detent_mm=s("detent"), spring_start_mm=s("spring_start"),
                       spring_rate_n_mm=s("spring_rate"), spring_preload_n=s("spring_preload"), mu=cap.friction)

@dataclass
class Bayonet:
    spec: BayonetSpec
    prefix: str
    ids: dict = field(default_factory=dict)

    @classmethod
    def add(cls, mj: mujoco.MjSpec, parent, bs: BayonetSpec, prefix: str = "bayonet", start_deg: float = 0.0,
            mass_kg: float = 0.04) -> "Bayonet":
        """Add the cap (spigot end at the socket's mouth frame `parent`, z out of the socket) and the slots."""
        kw = contact_kw(bs.mu)
        cap = parent.add_body(name=f"{prefix}_cap")
        cap.add_joint(name=f"{prefix}_s", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, -1], armature=ARMATURE_SLIDE)
        cap.add_joint(name=f"{prefix}_rot", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1], armature=ARMATURE_HINGE,
                      ref=0.0)
        r0 = bs.socket_mm / 2 - 0.3
        # The spigot's foot (meets the spring plate) and the lugs.
        cap.add_geom(name=f"{prefix}_foot", type=mujoco.mjtGeom.mjGEOM_BOX, size=[r0 * 0.6 * MM] * 2 + [1 * MM],
                     pos=[0, 0, 1 * MM], mass=mass_kg, contype=PLATE_GROUP, conaffinity=0, **kw)
        for k in range(bs.lugs):
            a = math.radians(start_deg) + 2 * math.pi * k / bs.lugs
            cap.add_geom(name=f"{prefix}_lug{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                         size=[bs.lug_radial_mm / 2 * MM, bs.lug_width_mm / 2 * MM, bs.lug_height_mm / 2 * MM],
                         pos=[bs.r_lug_mm * math.cos(a) * MM, bs.r_lug_mm * math.sin(a) * MM, bs.lug_height_mm / 2 * MM],
                         quat=[math.cos(a / 2), 0, 0, math.sin(a / 2)], mass=0.001, contype=LUG_GROUP,
                         conaffinity=0, **kw)
        for k in range(bs.lugs):
            _slot(parent, bs, math.degrees(2 * math.pi * k / bs.lugs), f"{prefix}_slot{k}", kw)
        # The spring: a plate on a preloaded joint spring, resting on its stop until the spigot meets it.
        plate = parent.add_body(name=f"{prefix}_plate", pos=[0, 0, -(bs.spring_start_mm + 0.5) * MM])
        k_spring = bs.spring_rate_n_mm / MM
        plate.add_joint(name=f"{prefix}_spring", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, -1], stiffness=k_spring,
                        springref=-bs.spring_preload_n / k_spring, range=[0.0, 20 * MM],
                        limited=mujoco.mjtLimited.mjLIMITED_TRUE, damping=20.0, armature=0.02,
                        solref_limit=[0.002, 1.0], solimp_limit=[0.99, 0.9999, 1e-5, 0.5, 2.0])
        plate.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[r0 * 0.7 * MM] * 2 + [0.5 * MM], mass=0.002,
                       contype=0, conaffinity=PLATE_GROUP, **kw)
        for name, j in (("push", f"{prefix}_s"), ("twist", f"{prefix}_rot")):
            act = mj.add_actuator(name=f"{prefix}_{name}", target=j, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.gainprm[0] = 1.0
        return cls(bs, prefix)

    def bind(self, model: mujoco.MjModel) -> "Bayonet":
        J, A = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR
        s = mujoco.mj_name2id(model, J, f"{self.prefix}_s")
        r = mujoco.mj_name2id(model, J, f"{self.prefix}_rot")
        self.ids = dict(qs=model.jnt_qposadr[s], vs=model.jnt_dofadr[s], qr=model.jnt_qposadr[r],
                        vr=model.jnt_dofadr[r], push=mujoco.mj_name2id(model, A, f"{self.prefix}_push"),
                        twist=mujoco.mj_name2id(model, A, f"{self.prefix}_twist"))
        return self

    def read(self, model: mujoco.MjModel, data: mujoco.MjData) -> "BayonetState":
        bs, i = self.spec, self.ids
        depth = float(data.qpos[i["qs"]]) / MM
        angle = math.degrees(float(data.qpos[i["qr"]]))
        in_notch = abs(angle - bs.twist_deg) <= bs.notch_half_deg
        locked = in_notch and depth <= bs.slot_depth_mm - bs.leg_clearance_mm - bs.detent_mm / 2
        return BayonetState(depth_mm=depth, angle_deg=angle, force_n=float(data.ctrl[i["push"]]),
                            torque_nm=float(data.ctrl[i["twist"]]), locked=locked)


@dataclass(frozen=True)
class BayonetState:
    depth_mm: float
    angle_deg: float
    force_n: float        # the push the arm exerts (+ into the socket)
    torque_nm: float      # the wrist's torque (+ the locking sense)
    locked: bool          # geometry: the lugs up in the detent notch


def _slot(parent, bs: BayonetSpec, at_deg: float, name: str, kw: dict) -> None:
    """The material around one L-slot, as box tiles in (angle, depth) rectangles."""
    D, h, c, e = bs.slot_depth_mm, bs.lug_height_mm, bs.leg_clearance_mm, bs.detent_mm
    ceiling = D - h - c                      # the horizontal leg's roof (depth)
    ent, notch = bs.entry_half_deg, bs.notch_half_deg
    stop = bs.twist_deg + notch
    far = 360.0 / bs.lugs - ent - 2.0        # up to the next slot's entry leg
    rects = [
        (-ent - 40.0, -ent, 0.0, D + 2.0),              # beside the entry leg, against the wrong twist
        (-ent - 40.0, far, D, D + 2.0),                 # the floor
        (ent, bs.twist_deg - notch, 0.0, ceiling),      # the roof of the horizontal leg
        (bs.twist_deg - notch, stop, 0.0, ceiling - e),  # the notch's roof
        (stop, far, 0.0, D + 2.0),                      # the end wall
    ]
    r_in, r_out = bs.socket_mm / 2 - 1.0, bs.socket_mm / 2 + bs.lug_radial_mm + 1.0
    for j, (a0, a1, z0, z1) in enumerate(rects):
        if a1 - a0 <= 0 or z1 - z0 <= 0:
            continue
        n = max(1, math.ceil((a1 - a0) / TILE_DEG))
        for t in range(n):
            b0 = a0 + (a1 - a0) * t / n
            b1 = a0 + (a1 - a0) * (t + 1) / n
            mid = math.radians(at_deg + (b0 + b1) / 2)
            half = math.radians((b1 - b0) / 2)
            # A chord box whose ends reach the arc's ends at the outer radius (overlap inside is harmless).
            half_t = r_out * math.sin(half)
            rc = (r_in + r_out * math.cos(half)) / 2
            half_r = (r_out * math.cos(half) - r_in) / 2
            parent.add_geom(name=f"{name}_{j}_{t}", type=mujoco.mjtGeom.mjGEOM_BOX,
                            size=[half_r * MM, half_t * MM, (z1 - z0) / 2 * MM],
                            pos=[rc * math.cos(mid) * MM, rc * math.sin(mid) * MM, -(z0 + z1) / 2 * MM],
                            quat=[math.cos(mid / 2), 0, 0, math.sin(mid / 2)], contype=0,
                            conaffinity=LUG_GROUP, **kw)


@dataclass
class BayonetRun:
    t_s: list[float] = field(default_factory=list)
    depth_mm: list[float] = field(default_factory=list)
    angle_deg: list[float] = field(default_factory=list)
    force_n: list[float] = field(default_factory=list)
    torque_nm: list[float] = field(default_factory=list)
    phase: list[str] = field(default_factory=list)
    outcome: str = ""
    final: BayonetState | None = None


class _Servo:
    """The arm's PD servos on the cap's axis and roll; a force/torque limit is a guarded stop's ceiling."""

    def __init__(self, model, data, bay: Bayonet):
        self.m, self.d, self.b = model, data, bay
        self.z = float(data.qpos[bay.ids["qs"]])
        self.a = float(data.qpos[bay.ids["qr"]])
        self.push_on = self.twist_on = True
        self.extra_force = self.extra_torque = 0.0

    def step(self, rec: BayonetRun, phase: str) -> BayonetState:
        i, d = self.b.ids, self.d
        f = PUSH_KP * (self.z - d.qpos[i["qs"]]) - PUSH_KV * d.qvel[i["vs"]] if self.push_on else 0.0
        t = TWIST_KP * (self.a - d.qpos[i["qr"]]) - TWIST_KV * d.qvel[i["vr"]] if self.twist_on else 0.0
        d.ctrl[i["push"]] = f + self.extra_force
        d.ctrl[i["twist"]] = t + self.extra_torque
        mujoco.mj_step(self.m, d)
        st = self.b.read(self.m, d)
        rec.t_s.append(d.time)
        rec.depth_mm.append(st.depth_mm)
        rec.angle_deg.append(st.angle_deg)
        rec.force_n.append(st.force_n)
        rec.torque_nm.append(st.torque_nm)
        rec.phase.append(phase)
        return st


def push_twist(model: mujoco.MjModel, data: mujoco.MjData, bay: Bayonet, force_stop_n: float, angle_deg: float,
               torque_stop_nm: float, speed_mm_s: float = 5.0, speed_dps: float = 60.0, angle_tol_deg: float = 3.0,
               check_force_n: float = 5.0, check_torque_nm: float = 0.1) -> BayonetRun:
    """Push to FORCETHR, twist to TORQTHR (or ANGLE + tolerance), release, then check the lock.

    The controller's view: depth, angle, force, torque. The slot depth and the
    twist are the cell model's, as the checker knows them."""
    bs, rec, dt = bay.spec, BayonetRun(), model.opt.timestep
    sv = _Servo(model, data, bay)

    def done(outcome: str, st: BayonetState) -> BayonetRun:
        rec.outcome, rec.final = outcome, st
        return rec
    # 1. push until the force reaches FORCETHR
    while True:
        sv.z += speed_mm_s * MM * dt
        st = sv.step(rec, "push")
        if st.force_n >= force_stop_n or sv.z / MM > bs.slot_depth_mm + 3.0:
            break
    if abs(st.depth_mm - bs.slot_depth_mm) > 0.3:
        sv.z = data.qpos[bay.ids["qs"]]
        return done("short_push", st)
    sv.z = float(data.qpos[bay.ids["qs"]]) + 0.5 * force_stop_n / PUSH_KP     # hold half the push while twisting
    # 2. twist until the torque reaches TORQTHR
    while True:
        sv.a += math.radians(speed_dps) * dt
        st = sv.step(rec, "twist")
        if st.torque_nm >= torque_stop_nm or math.degrees(sv.a) > angle_deg + angle_tol_deg + 2.0:
            break
    if st.torque_nm < torque_stop_nm or st.angle_deg < angle_deg - angle_tol_deg:
        sv.a = data.qpos[bay.ids["qr"]]
        return done("early_stop" if st.torque_nm >= torque_stop_nm else "no_stop", st)
    # 3. release the push (the spring lifts the cap) and the roll
    sv.a = float(data.qpos[bay.ids["qr"]])
    for _ in range(int(0.5 / dt)):            # back off until the arm no longer pushes
        sv.z -= 10 * MM * dt
        st = sv.step(rec, "release")
        if st.force_n <= 0.0:
            break
    sv.push_on = sv.twist_on = False
    for _ in range(int(0.1 / dt)):
        st = sv.step(rec, "release")
    # 4. the lock check: a pull outward and a torque back, both small
    before = st
    sv.extra_force, sv.extra_torque = -check_force_n, -check_torque_nm
    for _ in range(int(0.3 / dt)):
        st = sv.step(rec, "check")
    sv.extra_force = sv.extra_torque = 0.0
    moved = abs(st.angle_deg - before.angle_deg) > 2.0 or before.depth_mm - st.depth_mm > 0.3
    return done("not_locked" if moved else "ok", st)


def depth_series(rec: BayonetRun, phase: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(depth, angle, force, torque) samples of one phase."""
    k = np.array([p == phase for p in rec.phase])
    return tuple(np.array(v)[k] for v in (rec.depth_mm, rec.angle_deg, rec.force_n, rec.torque_nm))
