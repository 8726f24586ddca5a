"""The contact models mounted in the cell's MuJoCo scene, where the arm drives the held part.

Each model of this package (thread, press, snap, bayonet) is added to the cell's
MjSpec at the side it belongs to: under the FS6-120A's plate at a fixed hole
(BLOCKS_SIDE6's thread, BLOCKS_SIDE8's bush, BLOCKS_SIDE10's socket), or on a
movable part's end (PEG1_SIDE2's groove, which travels with PEG1). The model's
moving body (the bolt, the pin, the clip, the cap) rides on its joints in that
side's frame. It is idle — locked, weightless, without contacts — until the
verb that needs it starts:

* `couple()` puts the moving body where the held part is (its depth along the
  side's axis and its angle about it), welds the held part to it, and turns
  the part's own rigid contacts off: from then on the model is the contact
  (thread, interference, hooks, lugs). The wrist still holds the part by its
  grasp weld, so the arm's motion and compliance drive the model, and the
  model's reaction reaches the FS6-120A through the plate: the sensor reads
  the press force and the tightening torque as it would in the real cell.
* the part stays coupled after RELEASE (a bolt stays in its thread), until
  `decouple()` (a failed start, nothing caught) or the cell's reset.
* the grasp transmits at most its friction torque 2·μ·F_grip·r about the
  part's axis (`grip_torque_nm`): beyond it the part slips in the fingers
  (the grasp weld is re-anchored where the part is, so it lags the wrist).

Sides are paired with parts from the cell model's keys: a threaded hole with
every threaded end within 1 mm of its diameter, a hole with a Young's modulus
with every end up to 0.1 mm larger (interference), a socket with a twist and a
slot depth with every end with lugs, a grooved end with every hole with hooks.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from runtime import geometry as G
from runtime.sim import settings as S
from runtime.sim.contacts import bayonet as BY, press as PR, snap as SN, thread as TH
from runtime.sim.contacts.scene import quat as _quat, to_m as _to_m

MM = 1e-3
MOVING_MASS_KG = 1e-3        # the model's moving body: the cell's part carries the real mass
# The part and the model's body are one piece: d -> 1 keeps the weld within microns under 100 N
# (the cell's grasp weld, d = 0.95..0.99, gives 0.3 mm at 40 N on a 5 g part: the grasp's compliance).
COUPLE_SOLIMP = (0.9999, 0.9999, 1e-4, 0.5, 2.0)
UPDATE_EVERY = 4            # physics steps (2 ms at the cell's 0.5 ms step) between the models' updates
EXIT_M = 1e-3               # a part drawn this far back out of its side (or above where it coupled) leaves the model
MOVING_ARMATURE = 1e-2       # kg on its slide: the arm's own inertia drives it, not an assumed one
SLIP_TWIST_NM_RAD = 100.0    # the wrist roll servo's stiffness (runtime/robots/sir1.toml): see _slip


def jaw_friction(cell, part: str) -> float:
    """μ between the jaws and the part: the pads' ([gripper] pad_friction, what compliance.py's
    slip moments use too) when the cell model describes them, else the part's own friction."""
    g = getattr(cell, "gripper", None)
    return float(g.pad_friction) if g is not None else float(cell.objects[part].friction)

Handle = TH.ScrewThread | PR.PressFit | SN.Snap | BY.Bayonet   # one per kind, in that order


def grip_torque_nm(cell, part: str) -> float:
    """What the grasp carries about the part's axis: 2·μ·F_grip·r (two jaws, μ = jaw_friction,
    r the part's radius at the jaws), or inf when the cell model gives no grip force."""
    grip = float(getattr(cell, "grip_force_n", 0.0) or 0.0)
    o = cell.objects[part]
    if grip <= 0.0:
        return math.inf
    r = (o.diameter_mm if o.shape == "cylinder" else min(o.size_mm[0], o.size_mm[1])) / 2.0
    return 2.0 * jaw_friction(cell, part) * grip * r * MM


@dataclass
class Mount:
    kind: str                    # screw | force_fit | peg_retain | push_twist
    part: str                    # the part that is driven (held)
    part_side: str
    host_side: str
    handle: Handle               # its kind's model: screw, force_fit, peg_retain, push_twist
    prefix: str
    host_body: str               # the body the model hangs from (fs6_plate, world or part_<peg>)
    moving: str                  # the model's moving body, the part is welded to it
    joints: tuple[str, ...]      # the moving body's slide (first) and hinge (if any)
    ids: dict = field(default_factory=dict)
    coupled: bool = False
    entered: bool = False        # the part has reached the side's mouth since it coupled
    couple_q: float = 0.0        # the slide where it coupled (m)
    slip_deg: float = 0.0        # how far the part has slipped in the grasp
    grip_nm: float = math.inf
    hand_angle: float | None = None   # the hand's turn about the side's axis at the last slip update
    lead_in: dict | None = None  # a bolt's lateral offset at the mouth, taken up by the chamfer (see _lead_in)

    @property
    def spec(self) -> TH.ThreadSpec | PR.PressFitSpec | SN.SnapSpec | BY.BayonetSpec:
        return self.handle.spec


def pairs(cell, parts=None) -> list[tuple[str, str, str, str]]:
    """(kind, part, part_side, host_side) for every pairing the cell model's keys make (among `parts`,
    default: every movable part)."""
    out = []
    movable = [o for o in cell.objects.values() if o.location.kind != "fixed" and (parts is None or o.name in parts)]
    ends = [(o, s) for o in movable for s in o.sides.values() if s.kind == "end"]
    for host in cell.sides.values():
        fixed = cell.objects[host.obj].location.kind == "fixed"
        if host.kind == "hole" and fixed:
            for o, s in ends:
                if host.thread_pitch_mm > 0 and s.thread_pitch_mm > 0 and abs(s.diameter_mm - host.diameter_mm) < 1.0:
                    out.append(("screw", o.name, s.name, host.name))
                elif host.param("youngs_modulus") and 0 < s.diameter_mm - host.diameter_mm <= 0.1:
                    out.append(("force_fit", o.name, s.name, host.name))
                elif host.twist_deg > 0 and host.param("slot_depth") and s.param("lugs"):
                    out.append(("push_twist", o.name, s.name, host.name))
        elif host.kind == "end" and not fixed and host.param("groove_from_end") and host.obj in {o.name for o in movable}:
            for o in movable:
                for s in o.sides.values():
                    if s.kind == "hole" and s.param("hooks") and o.name != host.obj:
                        out.append(("peg_retain", o.name, s.name, host.name))
    return out


def build(spec: mujoco.MjSpec, cell, plate_name: str, T_plate_B_mm: np.ndarray, parts=None) -> list[Mount]:
    """Add every pairing's model to the cell's spec (before it is compiled)."""
    mounts = []
    for k, (kind, part, part_side, host_side) in enumerate(pairs(cell, parts)):
        o, s, h = cell.objects[part], cell.sides[part_side], cell.sides[host_side]
        prefix = f"mount{k}"
        if cell.objects[h.obj].location.kind == "fixed":
            host_body = plate_name
            T = G.inverse(T_plate_B_mm) @ cell.side_in_base(host_side)
        else:
            host_body = f"part_{h.obj}"
            T = h.pose.matrix()                  # the side in its part's frame
        if spec.body(host_body) is None:
            # no such body in this scene: the verb is then refused before it moves
            # ("the simulated cell has no ... contact model"), not mounted elsewhere unsaid
            continue
        t = np.array(T, float)
        t[:3, 3] *= MM
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(t[:3, :3]).flatten())
        frame = spec.body(host_body).add_body(name=f"{prefix}_at", pos=list(t[:3, 3]), quat=list(q))
        n_act = len(spec.actuators)
        handle: Handle
        joints: tuple[str, ...]
        if kind == "screw":
            ts = TH.thread_from_cell(o, s, h, slip_torque_nm=1e9)
            handle = TH.ScrewThread.add(spec, frame, ts, prefix, mass_kg=MOVING_MASS_KG)
            moving, joints = f"{prefix}_bolt", (f"{prefix}_s", f"{prefix}_rot")
        elif kind == "force_fit":
            handle = PR.PressFit.add(spec, frame, PR.press_from_cell(o, s, h), prefix, mass_kg=MOVING_MASS_KG)
            moving, joints = f"{prefix}_pin", (f"{prefix}_s",)
        elif kind == "push_twist":
            handle = BY.Bayonet.add(spec, frame, BY.bayonet_from_cell(o, s, h), prefix, mass_kg=MOVING_MASS_KG)
            moving, joints = f"{prefix}_cap", (f"{prefix}_s", f"{prefix}_rot")
        else:
            handle = SN.Snap.add(spec, frame, SN.snap_from_cell(o, s, h), prefix, mass_kg=MOVING_MASS_KG)
            moving, joints = f"{prefix}_clip", (f"{prefix}_s",)
        for g in frame.geoms:                     # the peg end's geometry weighs nothing (PEG1 has its mass)
            g.density = 0.0
        for act in list(spec.actuators)[n_act:]:  # the arm drives the model, not the standalone actuators
            spec.delete(act)
        spec.add_equality(name=f"{prefix}_couple", type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                          name1=moving, name2=f"part_{part}", active=False,
                          solref=list(S.EQ_SOLREF), solimp=list(COUPLE_SOLIMP))
        spec.add_equality(name=f"{prefix}_lock", type=mujoco.mjtEq.mjEQ_JOINT, name1=joints[0], active=True,
                          solref=list(S.EQ_SOLREF), solimp=list(S.EQ_SOLIMP))
        mounts.append(Mount(kind, part, part_side, host_side, handle, prefix, host_body, moving, joints,
                            grip_nm=grip_torque_nm(cell, part)))
    return mounts


class Mounts:
    """The cell's mounted models: bound to the compiled model, stepped with it."""

    def __init__(self, spec: mujoco.MjSpec, cell, plate_name: str, T_plate_B_mm: np.ndarray, parts=None):
        self.cell = cell
        self.all = build(spec, cell, plate_name, T_plate_B_mm, parts)
        self.active: list[Mount] = []
        self._count = 0

    def bind(self, sim) -> None:
        m = sim.model
        self.sim = sim
        mujoco.mj_forward(m, sim.data)
        for mt in self.all:
            mt.handle.bind(m)
            body = m.body(mt.moving).id
            sub = [b for b in range(m.nbody) if _under(m, b, m.body(f"{mt.prefix}_at").id)]
            geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] in sub]
            mt.ids = dict(body=body, subtree=sub, geoms=geoms, contype=m.geom_contype[geoms].copy(),
                          conaffinity=m.geom_conaffinity[geoms].copy(),
                          couple=m.equality(f"{mt.prefix}_couple").id, lock=m.equality(f"{mt.prefix}_lock").id,
                          at=m.body(f"{mt.prefix}_at").id,
                          q=[m.jnt_qposadr[m.joint(j).id] for j in mt.joints],
                          v=[m.jnt_dofadr[m.joint(j).id] for j in mt.joints],
                          jnt=[m.joint(j).id for j in mt.joints])
            for b in sub:
                m.body_gravcomp[b] = 1.0
            for v in mt.ids["v"]:
                m.dof_armature[v] = MOVING_ARMATURE if m.jnt_type[m.dof_jntid[v]] == mujoco.mjtJoint.mjJNT_SLIDE \
                    else m.dof_armature[v]
            T_at = G.inverse(sim._T_S) @ _world(sim.data, m.body(f"{mt.prefix}_at").id) \
                if mt.host_body == "fs6_plate" else np.eye(4)
            mt.ids["p_S"], mt.ids["z_S"] = T_at[:3, 3], T_at[:3, 2]
            if mt.kind == "screw":
                mt.ids["range"] = m.jnt_range[mt.ids["jnt"][0]].copy()
                mt.ids["spec"] = mt.handle.spec
        self.reset()

    def find(self, kind: str, part_side: str, host_side: str) -> Mount | None:
        return next((mt for mt in self.all if (mt.kind, mt.part_side, mt.host_side) == (kind, part_side, host_side)),
                    None)

    # ------------------------------------------------------------ state
    def reset(self) -> None:
        m, d = self.sim.model, self.sim.data
        self.active = []
        for mt in self.all:
            mt.coupled, mt.slip_deg = False, 0.0
            d.eq_active[mt.ids["couple"]] = 0
            d.eq_active[mt.ids["lock"]] = 1
            m.eq_data[mt.ids["lock"], 0] = 0.0
            m.geom_contype[mt.ids["geoms"]] = 0
            m.geom_conaffinity[mt.ids["geoms"]] = 0
            mt.lead_in = mt.hand_angle = None
            th = mt.handle
            if isinstance(th, TH.ScrewThread):
                th.spec = mt.ids["spec"]
                th.engaged = th.stripped = th.missed = False
                th._gall_turns0 = None
                d.eq_active[th.ids["thread"]] = 0
                d.eq_active[th.ids["rest"]] = 0
                m.jnt_range[mt.ids["jnt"][0]] = mt.ids["range"]

    def couple(self, mt: Mount) -> None:
        """The held part enters the model where it is now (see the module notes)."""
        sim, m, d = self.sim, self.sim.model, self.sim.data
        mujoco.mj_forward(m, d)
        T_side = _world(d, m.body(f"{mt.prefix}_at").id)             # the side's frame, m
        part = sim._object(mt.part)
        T_end = _world(d, part.body) @ _to_m(self.cell.sides[mt.part_side].pose.matrix())
        rel = G.inverse(T_side) @ T_end                                # the part's end in the side's frame
        depth = -rel[2, 3]
        # the part's end faces into the side (z against z): its x axis's angle about the side's axis
        angle = math.atan2(rel[1, 0], rel[0, 0])
        qs = mt.ids["q"]
        if isinstance(mt.handle, SN.Snap):     # peg_retain
            d.qpos[qs[0]] = mt.handle.start_mm * MM + depth      # the clip's slide: 0 at its start height
        else:
            d.qpos[qs[0]] = depth
        if len(qs) > 1:
            # the bolt's hinge turns about −z (tightening), the cap's about +z
            d.qpos[qs[1]] = 0.0 if mt.kind == "screw" else angle
        for v in mt.ids["v"]:
            d.qvel[v] = 0.0
        d.eq_active[mt.ids["lock"]] = 0
        m.geom_contype[mt.ids["geoms"]] = mt.ids["contype"]
        m.geom_conaffinity[mt.ids["geoms"]] = mt.ids["conaffinity"]
        if mt.kind == "screw":
            # the bolt's tip rests on the first flank at the mouth until the thread catches
            hi = max(depth, 0.0)
            m.jnt_range[mt.ids["jnt"][0]] = [mt.ids["range"][0], hi]
            # a bolt entering tilted cross-threads (thread.py's galling): the tilt it really has now
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, -float(rel[2, 2])))))
            mt.handle.spec = dataclasses.replace(mt.ids["spec"], tilt_deg=tilt)
        mujoco.mj_forward(m, d)
        # weld the part to the moving body where both are now
        T_mov = _world(d, mt.ids["body"])
        T_part = _world(d, part.body)
        r = G.inverse(T_mov) @ T_part
        if isinstance(mt.handle, TH.ScrewThread):
            mt.lead_in = _lead_in(self.cell, mt, rel, r)
            mt.handle.missed = mt.lead_in["missed"]
        eq = mt.ids["couple"]
        m.eq_data[eq, 0:3] = 0.0
        m.eq_data[eq, 3:6] = r[:3, 3]
        m.eq_data[eq, 6:10] = _quat(r[:3, :3])
        m.eq_data[eq, 10] = 1.0
        d.eq_active[eq] = 1
        for g in part.geoms:              # the model is the contact now
            m.geom_contype[g] = 0
            m.geom_conaffinity[g] = 0
        mt.coupled, mt.entered, mt.couple_q, mt.hand_angle = True, False, float(d.qpos[qs[0]]), None
        self.active.append(mt)
        mujoco.mj_forward(m, d)

    def decouple(self, mt: Mount) -> None:
        """The part leaves the model (nothing caught): its own contacts again, the model idle."""
        sim, m, d = self.sim, self.sim.model, self.sim.data
        if not mt.coupled:
            return
        d.eq_active[mt.ids["couple"]] = 0
        mt.coupled = False
        self.active.remove(mt)
        sim.part_contacts(mt.part)              # its own contacts again (held: not with the fingers)
        m.geom_contype[mt.ids["geoms"]] = 0
        m.geom_conaffinity[mt.ids["geoms"]] = 0
        d.eq_active[mt.ids["lock"]] = 1
        m.eq_data[mt.ids["lock"], 0] = float(d.qpos[mt.ids["q"][0]])

    # ------------------------------------------------------------ stepping
    def before_step(self, m, d) -> None:
        """Every UPDATE_EVERY physics steps: the models' dry friction and latches, and slip in the grasp
        (their forces change over milliseconds; each update costs as much as a step)."""
        self._count += 1
        if self._count % UPDATE_EVERY:
            return
        for mt in list(self.active):
            q = float(d.qpos[mt.ids["q"][0]])
            mt.entered = mt.entered or q >= 0.0
            if (mt.entered and q < -EXIT_M) or q < mt.couple_q - EXIT_M:
                if not (isinstance(mt.handle, TH.ScrewThread) and mt.handle.engaged):
                    self.decouple(mt)          # drawn back out of the side: nothing holds it there
                    continue
            th = mt.handle
            if isinstance(th, TH.ScrewThread):
                if mt.lead_in is not None and not th.engaged:
                    self._enter(mt, m, d, q)
                was = th.engaged
                th.update(m, d)
                if th.engaged and not was:             # caught: the head's seat is the stop now
                    m.jnt_range[mt.ids["jnt"][0]] = mt.ids["range"]
                    d.eq_active[th.ids["rest"]] = 0
            elif isinstance(th, PR.PressFit):
                th.update(m, d)
            if len(mt.ids["q"]) > 1 and math.isfinite(mt.grip_nm):
                self._slip(mt, m, d)

    def _enter(self, mt: Mount, m, d, q: float) -> None:
        """The bolt's tip through the mouth's 45° chamfer: within the lead-in (the hole's chamfer, the
        bolt end's and the thread's radial clearance) the chamfers push it onto the hole's axis over the chamfer's depth (the weld's
        lateral offset is taken up, the grasp's compliance and the arm give way and the sensor reads
        the push); beyond it the tip lands on the face beside the mouth: the thread never catches and
        the bolt spins there (no_engagement). Without this the bolt was welded to the thread's hinge at its offset and,
        turned about the hole's axis, swung the part (and the hand) round a circle of that radius."""
        li = mt.lead_in
        assert li is not None              # _enter runs only on a coupled bolt (update checks)
        if li["missed"]:
            # the tip on the face beside the mouth: the thread cannot catch; the model still bears it
            # along the axis and turns with it, but across the axis it goes where the hand takes it
            # (the weld's anchor follows it there: sliding on the face, its friction neglected)
            r = G.inverse(_world(d, mt.ids["body"])) @ _world(d, self.sim._object(mt.part).body)
            m.eq_data[mt.ids["couple"], 3:5] = r[:2, 3]
            return
        f = min(1.0, max(0.0, (q + li["chamfer_m"]) / li["chamfer_m"])) if li["chamfer_m"] > 0 else float(q >= 0)
        if f != li["f"]:
            li["f"] = f
            m.eq_data[mt.ids["couple"], 3:6] = li["r0"] - f * li["shift"]

    def _slip(self, mt: Mount, m, d) -> None:
        """The grasp carries at most grip_nm about the part's axis: beyond, the part turns in the fingers.
        A Coulomb slip: the weld's anchor is turned about the part's own axis by the excess over the
        stiffness of what twists it (the wrist roll's servo), and does not follow the hand's turn
        while it slips.
        The weld itself is near-rigid since the grasp hangs from the compliance chain's light hand
        (compliance.py): re-anchoring it where the part already is, as before, no longer slipped."""
        sim = self.sim
        part = sim._object(mt.part)
        if part.state != "held":
            mt.hand_angle = None          # let go: the next grasp starts afresh
            return
        # what the grasp passes on is what the side's frame takes about its axis: the load on the
        # FS6-120A (the true one) about the side's axis (the model's masses are negligible)
        torque = self.axial_torque(mt)
        if abs(torque) <= mt.grip_nm:
            mt.hand_angle = None          # sticking: the next slip starts from where the hand is then
            return
        R_side = d.xmat[mt.ids["at"]].reshape(3, 3)
        hand_x = R_side.T @ d.xmat[sim.compliance.hand_body].reshape(3, 3)[:, 0]
        angle = math.atan2(hand_x[1], hand_x[0])                  # the hand's turn about the side's axis
        turned = _wrap(angle - mt.hand_angle) if mt.hand_angle is not None else 0.0
        mt.hand_angle = angle
        part_z = d.xmat[part.body].reshape(3, 3)[:, 2]
        # slipping: the part does not follow the hand's turn since the last update (kinetic friction
        # holds it at the grip: a lagging correction alone let the torque wind up 0.2 N·m past it),
        # and the excess is let off; the host turns it back against the wrist, so it turns that way
        dphi = -math.copysign(1.0, float(R_side[:, 2] @ part_z)) * (
            turned + math.copysign(1.0, torque) * (abs(torque) - mt.grip_nm) / SLIP_TWIST_NM_RAD)
        q = np.zeros(4)
        mujoco.mju_mulQuat(q, m.eq_data[part.weld, 6:10].copy(), np.array([math.cos(dphi / 2), 0.0, 0.0,
                                                                             math.sin(dphi / 2)]))
        m.eq_data[part.weld, 6:10] = q
        mt.slip_deg += abs(math.degrees(dphi))

    def axial_torque(self, mt: Mount) -> float:
        """The true load's moment about the side's axis (N·m, + about z out of the side)."""
        load = self.sim._sensor_load()                 # in {S}, about its origin
        if self.sim.flange_sensor:
            return self._axial_torque_at_flange(mt, load)
        (px, py, pz), z, f = mt.ids["p_S"], mt.ids["z_S"], load[:3]
        moment = load[3:] - (py * f[2] - pz * f[1], pz * f[0] - px * f[2], px * f[1] - py * f[0])
        return float(z @ moment)

    def _axial_torque_at_flange(self, mt: Mount, load: np.ndarray) -> float:
        """The same at a flange sensor: its frame moves with the hand, so the load is taken to the
        world at the sensor's site, its moment to the side's origin; the flange reads what the host
        does to the held part, the opposite of what the part does to the host."""
        m, d = self.sim.model, self.sim.data
        site = m.site("ft").id
        R = d.site_xmat[site].reshape(3, 3)
        f, moment = R @ load[:3], R @ load[3:]
        moment = moment - np.cross(d.xpos[mt.ids["at"]] - d.site_xpos[site], f)
        return -float(d.xmat[mt.ids["at"]].reshape(3, 3)[:, 2] @ moment)

    def state(self, mt: Mount) -> dict:
        """The model's own state (the truth, for the trace: the controller does not see it)."""
        d = self.sim.data
        q = [float(d.qpos[a]) for a in mt.ids["q"]]
        out = {"model": mt.kind, "advance_mm": round(q[0] / MM, 4)}
        th = mt.handle
        if isinstance(th, TH.ScrewThread):
            out.update(turns=round(q[1] / (2 * math.pi), 4), engaged=th.engaged, stripped=th.stripped,
                       clamp_n=round(th.spec.joint_stiffness_n_mm * max(0.0, -float(d.qpos[th.ids["qu"]]) / MM), 2))
        elif isinstance(th, PR.PressFit):
            ps = th.read(self.sim.model, d)
            out.update(seated=bool(ps.seated), lame_n=round(th.spec.force_n(ps.depth_mm), 3))
        elif isinstance(th, BY.Bayonet):
            bs = th.read(self.sim.model, d)
            out.update(angle_deg=round(bs.angle_deg, 3), locked=bool(bs.locked))
        else:
            st = th.read(self.sim.model, d)
            out.update(advance_mm=round(st.depth_mm, 4), bend_mm=round(st.bend_mm, 4), snapped=bool(st.snapped))
        if mt.lead_in is not None and isinstance(mt.handle, TH.ScrewThread):   # the bolt's offset from the
            out.update(offset_mm=round(mt.lead_in["offset_mm"], 3), missed=mt.lead_in["missed"],  # axis where it coupled
                       tilt_deg=round(mt.handle.spec.tilt_deg, 2))
        if math.isfinite(mt.grip_nm):
            out["slip_deg"] = round(mt.slip_deg, 3)
        return out


def _lead_in(cell, mt: Mount, rel: np.ndarray, weld: np.ndarray) -> dict:
    """What the chamfer does with the bolt's lateral offset: `rel` is its end in the side's frame, `weld`
    the part in the model's body (whose axes are the side's at coupling: the hinge at zero)."""
    hole, end = cell.sides[mt.host_side], cell.sides[mt.part_side]
    offset = np.array([rel[0, 3], rel[1, 3], 0.0])              # m, in the side's frame = the body's
    # the lead-in: the hole's chamfer, the bolt end's own (ISO 4753) and the radial clearance
    capture = (hole.chamfer_mm + end.param("tip_chamfer", 0.0)
               + max(0.0, hole.diameter_mm - end.diameter_mm) / 2.0) * MM
    return dict(r0=weld[:3, 3].copy(), shift=offset, chamfer_m=hole.chamfer_mm * MM, f=0.0,
                offset_mm=float(np.linalg.norm(offset)) / MM, capture_mm=capture / MM,
                missed=bool(np.linalg.norm(offset) > capture))


def _under(m, b: int, top: int) -> bool:
    while b > 0:
        if b == top:
            return True
        b = m.body_parentid[b]
    return False


def _world(d, body: int) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = d.xmat[body].reshape(3, 3)
    t[:3, 3] = d.xpos[body]
    return t




def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _slerp(q1, q2, f: float) -> np.ndarray:
    q1, q2 = np.asarray(q1, float), np.asarray(q2, float)
    if np.dot(q1, q2) < 0:
        q2 = -q2
    dot = min(1.0, float(np.dot(q1, q2)))
    a = math.acos(dot)
    if a < 1e-9:
        return q2
    q = (math.sin((1 - f) * a) * q1 + math.sin(f * a) * q2) / math.sin(a)
    return q / np.linalg.norm(q)


def _angle_between(q1, q2) -> float:
    dot = abs(float(np.dot(q1, q2)) / (np.linalg.norm(q1) * np.linalg.norm(q2)))
    return math.degrees(2 * math.acos(min(1.0, dot)))
