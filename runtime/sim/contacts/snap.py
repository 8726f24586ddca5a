"""PEG_RETAIN: a clip's cantilever hooks springing over a peg's end into its groove.

Physics (Bayer MaterialScience, "Snap-Fit Joints for Plastics — A Design
Guide"; BASF, "Snap-Fit Design Manual")
-------
Each hook is a cantilever of length l, thickness h, width b and modulus E. Its
tip deflects by y over the lead ramp (angle α from the axis of insertion);
the deflection force is P = E·b·h³·y / (4·l³) (from P = b·h²·E·ε/(6·l) with the
strain ε = 1.5·h·y/l²), and the mating force of n hooks

    W = n · P · (μ + tan α) / (1 − μ · tan α)

peaks at the end of the ramp (y = the undercut), falls to n·μ·P while the tip
rides the peg's land, and drops to ~0 once the tip passes the groove's edge
and springs in; the clip's plate then seats on the peg's end. The separation
force has the same form with the retention angle β (90°: a flat face, it
does not come off). In MuJoCo each hook is a body on a radial slide with the
beam's stiffness; its tip is three boxes (the lead ramp, the land, the
retention face) in contact with the peg's cylinders, so the latch is geometry:
the hook holds because its face is under the groove's wall.

Ways it goes wrong (outcomes of `snap_on`):
* ``no_snap`` — the press force reaches FORCETHR before the tip passes the
  groove (FORCETHR below W, or a stiffer clip): no drop in the force;
* ``not_retained`` — the force dropped (it snapped) but the pull check lifts
  the clip: a worn or rounded retention face (a small β) gives a separation
  force below the check's pull;
* ``overstrained`` (a check, no simulation): ε = 1.5·h·y/l² beyond the
  material's permissible strain — the hook would yield or break.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from runtime.sim import settings as S
from runtime.sim.contacts.scene import MM, contact_kw

HOOK_GROUP, PLATE_GROUP = S.GROUP_MODEL_A, S.GROUP_MODEL_B   # private pairs (settings.py)
PUSH_KP, PUSH_KV = 2e5, 600.0      # the arm along the axis (as the bayonet's)
ARMATURE_SLIDE = 0.5
HOOK_ARMATURE = 0.05               # kg: contacts are as stiff as the bodies are heavy (10 g let the ramp sink 0.2 mm); 0.5 kg rang at 26 Hz
LAND_MM = 0.3                      # the tip's straight part between ramp and retention face
EDGE_BREAK_MM = 0.2                # the peg's end: 0.2 mm × 45°
SNAP_MIN_DROP_N = 2.0              # a snap's drop is at least this (assumed: 20× the FS6-120A's resolution)
IMPACT_MM = 0.3                    # the first contact's ringing is ignored this far
ROUND_MM = 0.2                     # the round between ramp and land


@dataclass(frozen=True)
class SnapSpec:
    peg_mm: float = 25.41          # the peg's diameter
    groove_from_end_mm: float = 0.8   # the groove's upper wall below the peg's end
    groove_width_mm: float = 1.6
    groove_depth_mm: float = 0.6   # radial
    hooks: int = 3
    hook_length_mm: float = 6.0
    hook_thickness_mm: float = 1.0
    hook_width_mm: float = 4.0
    undercut_mm: float = 0.5       # the tip's overlap with the peg (deflection needed)
    lead_angle_deg: float = 30.0
    retention_angle_deg: float = 90.0
    e_mpa: float = 2800.0          # POM
    permissible_strain: float = 0.06   # BASF: POM, single assembly (assumed from the guide's table)
    mu: float = 0.3

    @property
    def peak_to_snap_mm(self) -> float:
        """From the force's peak (the lead ramp's end on the peg's rim) to the snap (the retention
        face past the groove's wall): the peg's land above the groove, the retention face's inner
        edge (0.15 mm in from the land) and the hook's own land."""
        return self.groove_from_end_mm + 0.15 + LAND_MM

    @property
    def hook_rate_n_mm(self) -> float:
        return self.e_mpa * self.hook_width_mm * self.hook_thickness_mm ** 3 / (4 * self.hook_length_mm ** 3)

    @property
    def deflection_force_n(self) -> float:
        return self.hook_rate_n_mm * self.undercut_mm

    @property
    def mating_force_n(self) -> float:
        t = math.tan(math.radians(self.lead_angle_deg))
        return self.hooks * self.deflection_force_n * (self.mu + t) / (1 - self.mu * t)

    @property
    def separation_force_n(self) -> float:
        """Bayer's separation force: the hooks leave at full deflection over the retention face (angle β)."""
        t = math.tan(math.radians(self.retention_angle_deg))
        if self.mu * t >= 1:
            return math.inf            # self-locking: it does not come off without breaking
        return self.hooks * self.deflection_force_n * (self.mu + t) / (1 - self.mu * t)

    @property
    def strain(self) -> float:
        return 1.5 * self.hook_thickness_mm * self.undercut_mm / self.hook_length_mm ** 2

    @property
    def ramp_axial_mm(self) -> float:
        return self.undercut_mm / math.tan(math.radians(self.lead_angle_deg))


def snap_from_cell(clip, clip_side, peg_side) -> SnapSpec:
    """A clip's hooks (its bore's side) over a grooved peg end of the cell model; the undercut from the diameters."""
    c, p = clip_side.param, peg_side.param
    return SnapSpec(peg_mm=peg_side.diameter_mm, groove_from_end_mm=p("groove_from_end"),
                    groove_width_mm=p("groove_width"), groove_depth_mm=p("groove_depth"), hooks=int(c("hooks")),
                    hook_length_mm=c("hook_length"), hook_thickness_mm=c("hook_thickness"),
                    hook_width_mm=c("hook_width"), undercut_mm=(peg_side.diameter_mm - clip_side.diameter_mm) / 2,
                    lead_angle_deg=c("lead_angle"), retention_angle_deg=c("retention_angle", 90.0),
                    e_mpa=c("youngs_modulus"), permissible_strain=c("permissible_strain", 0.06), mu=clip.friction)

@dataclass
class Snap:
    spec: SnapSpec
    prefix: str
    start_mm: float = 0.0          # the clip's plate above the peg's end at the start
    ids: dict = field(default_factory=dict)

    @classmethod
    def add(cls, mj: mujoco.MjSpec, parent, ss: SnapSpec, prefix: str = "snap", mass_kg: float = 0.01) -> "Snap":
        """Add the peg's end (at `parent`, z out of the peg) with its groove, and the clip above it."""
        kw = contact_kw(ss.mu)
        R, g, w = ss.peg_mm / 2, ss.groove_from_end_mm, ss.groove_width_mm
        peg = dict(type=mujoco.mjtGeom.mjGEOM_CYLINDER, contype=0, conaffinity=HOOK_GROUP | PLATE_GROUP, **kw)
        # The land above the groove, with the edge break every turned peg has (a sharp cylinder rim gives
        # the collider no normal but the end face's, and the hooks jam on it): a convex mesh.
        mj.add_mesh(name=f"{prefix}_land_mesh", uservert=_chamfered_ring(R, g, EDGE_BREAK_MM))
        parent.add_geom(name=f"{prefix}_land", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{prefix}_land_mesh",
                        **{k: v for k, v in peg.items() if k != "type"})
        parent.add_geom(name=f"{prefix}_groove", size=[(R - ss.groove_depth_mm) * MM, w / 2 * MM],
                        pos=[0, 0, -(g + w / 2) * MM], **peg)
        parent.add_geom(name=f"{prefix}_shank", size=[R * MM, 5 * MM], pos=[0, 0, -(g + w + 5) * MM], **peg)
        # The clip: its plate seats on the peg's end when the tips are just inside the groove.
        z_top = -(g + 0.15)                                # the retention face's inner edge, clip frame
        z_ramp = z_top - LAND_MM
        r_i = R - ss.undercut_mm
        a = math.radians(ss.lead_angle_deg)
        ramp_len = (ss.undercut_mm + 0.5) / math.sin(a)
        start = -(z_ramp - ramp_len * math.cos(a)) + 1.0    # the ramp's foot 1 mm above the peg's end
        clip = parent.add_body(name=f"{prefix}_clip", pos=[0, 0, start * MM])
        clip.add_joint(name=f"{prefix}_s", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, -1], armature=ARMATURE_SLIDE)
        clip.add_geom(name=f"{prefix}_plate", type=mujoco.mjtGeom.mjGEOM_BOX, size=[R * 0.5 * MM] * 2 + [0.5 * MM],
                      pos=[0, 0, 0.5 * MM], mass=mass_kg, contype=PLATE_GROUP, conaffinity=0, **kw)
        k = ss.hook_rate_n_mm / MM
        b = math.radians(ss.retention_angle_deg)
        for n in range(ss.hooks):
            phi = 2 * math.pi * n / ss.hooks
            hook = clip.add_body(name=f"{prefix}_hook{n}", quat=[math.cos(phi / 2), 0, 0, math.sin(phi / 2)])
            hook.add_joint(name=f"{prefix}_bend{n}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0], stiffness=k,
                           armature=HOOK_ARMATURE, damping=2 * math.sqrt(k * HOOK_ARMATURE))
            hk = dict(contype=HOOK_GROUP, conaffinity=0, mass=0.0005, **kw)
            # The ramp and the land meet in a round (a capsule across the hook, radius ROUND_MM): the peg's
            # sharp rim meets no edge there, or the collider takes the peg's end face as the normal and jams.
            zc = z_ramp + ROUND_MM * (1 - math.cos(a)) / math.sin(a)
            hook.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[ROUND_MM * MM, 1.0 * MM, 0],
                          pos=[(r_i + ROUND_MM) * MM, 0, zc * MM], quat=[math.sqrt(0.5), math.sqrt(0.5), 0, 0], **hk)
            foot = (r_i + ROUND_MM * (1 - math.cos(a)), zc - ROUND_MM * math.sin(a))
            # lead ramp: from the round down and out at α from the axis, material outside
            _face_box(hook, foot, (math.sin(a), -math.cos(a)), ramp_len, 1.0, (math.cos(a), math.sin(a)), **hk)
            # land: vertical from the round to the retention face, material outside
            _face_box(hook, (r_i, zc), (0.0, 1.0), z_top - zc, 1.0, (1.0, 0.0), **hk)
            # retention face: from the land's top up and out at β, material below
            _face_box(hook, (r_i, z_top), (math.sin(b), math.cos(b)), ss.undercut_mm + 0.5, 0.9 * LAND_MM,
                      (math.cos(b), -math.sin(b)), **hk)
        act = mj.add_actuator(name=f"{prefix}_push", target=f"{prefix}_s", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gainprm[0] = 1.0
        return cls(ss, prefix, start)

    def bind(self, model: mujoco.MjModel) -> "Snap":
        J = mujoco.mjtObj.mjOBJ_JOINT
        s = mujoco.mj_name2id(model, J, f"{self.prefix}_s")
        bends = [mujoco.mj_name2id(model, J, f"{self.prefix}_bend{n}") for n in range(self.spec.hooks)]
        self.ids = dict(qs=model.jnt_qposadr[s], vs=model.jnt_dofadr[s], bends=[model.jnt_qposadr[j] for j in bends],
                        push=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{self.prefix}_push"))
        return self

    def read(self, model: mujoco.MjModel, data: mujoco.MjData) -> "SnapState":
        ss, i = self.spec, self.ids
        depth = float(data.qpos[i["qs"]]) / MM - self.start_mm    # the plate's height below the peg's end (≤ 0)
        bend = float(np.mean([data.qpos[q] for q in i["bends"]])) / MM
        # geometry, not the signal: the tips are below the groove's wall and sprung back in
        snapped = depth > -(0.15 + LAND_MM) and bend < ss.undercut_mm - min(ss.undercut_mm, ss.groove_depth_mm) + 0.1
        return SnapState(depth_mm=depth, force_n=float(data.ctrl[i["push"]]), bend_mm=bend, snapped=snapped)


def _chamfered_ring(r: float, length: float, chamfer: float, n: int = 96) -> list[float]:
    """Vertices (m) of a cylinder of radius r from z = −length to 0 whose top edge is broken by `chamfer` at 45°."""
    out = []
    for rad, z in ((r, -length), (r, -chamfer), (r - chamfer, 0.0)):
        for k in range(n):
            t = 2 * math.pi * (k + 0.5) / n
            out += [rad / math.cos(math.pi / n) * math.cos(t) * MM, rad / math.cos(math.pi / n) * math.sin(t) * MM, z * MM]
    return out


def _face_box(body, start, along, length, thick, material, **kw) -> None:
    """A box one of whose faces holds the segment start + t·along (t ∈ [0, length]) in the body's x–z plane,
    its material on the side `material` (a unit vector ⟂ along)."""
    ux, uz = along
    mx, mz = material
    mat = np.array([[mx, 0, ux], [0, 1, 0], [mz, 0, uz]], dtype=float)
    if np.linalg.det(mat) < 0:
        mat[:, 1] *= -1
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat.flatten())
    cx = start[0] + ux * length / 2 + mx * thick / 2
    cz = start[1] + uz * length / 2 + mz * thick / 2
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[thick / 2 * MM, 1.0 * MM, length / 2 * MM],
                  pos=[cx * MM, 0, cz * MM], quat=list(quat), **kw)


@dataclass(frozen=True)
class SnapState:
    depth_mm: float      # the clip's plate relative to the peg's end (0: seated)
    force_n: float       # the arm's push (+ onto the peg)
    bend_mm: float       # the hooks' mean deflection
    snapped: bool


@dataclass
class SnapRun:
    depth_mm: list[float] = field(default_factory=list)
    force_n: list[float] = field(default_factory=list)
    outcome: str = ""
    snap_at_mm: float | None = None     # where the signal showed the drop
    final: SnapState | None = None


def snap_on(model: mujoco.MjModel, data: mujoco.MjData, snap: Snap, force_stop_n: float, speed_mm_s: float = 5.0,
            check_pull_n: float = 10.0) -> SnapRun:
    """Press the clip on until FORCETHR; the snap is a drop of more than half the peak within 1 mm; then a pull check."""
    rec, dt = SnapRun(), model.opt.timestep
    i = snap.ids
    z = float(data.qpos[i["qs"]])
    peak, peak_at, touched = 0.0, 0.0, None

    def step(extra=0.0, servo=True):
        f = PUSH_KP * (z - data.qpos[i["qs"]]) - PUSH_KV * data.qvel[i["vs"]] if servo else 0.0
        data.ctrl[i["push"]] = f + extra
        mujoco.mj_step(model, data)
        return snap.read(model, data)

    while True:
        z += speed_mm_s * MM * dt
        st = step()
        rec.depth_mm.append(st.depth_mm)
        rec.force_n.append(st.force_n)
        if st.force_n >= force_stop_n or st.depth_mm > 2.0:
            break
        if touched is None and st.force_n > 1.0:
            touched = st.depth_mm
        if touched is None or st.depth_mm - touched < IMPACT_MM:
            continue                         # the touch's impact rings: not a snap
        if st.force_n > peak:
            peak, peak_at = st.force_n, st.depth_mm
        if rec.snap_at_mm is None and st.force_n < 0.5 * peak and peak - st.force_n > SNAP_MIN_DROP_N \
                and st.depth_mm - peak_at < 1.0:
            rec.snap_at_mm = st.depth_mm
    rec.final = st
    if rec.snap_at_mm is None:
        rec.outcome = "no_snap"
        data.ctrl[i["push"]] = 0.0           # the arm stops pushing where it is
        return rec
    for _ in range(int(0.1 / dt)):          # let go
        st = step(servo=False)
    before = st
    for _ in range(int(0.3 / dt)):          # the pull check
        st = step(extra=-check_pull_n, servo=False)
    rec.final = st
    rec.outcome = "not_retained" if before.depth_mm - st.depth_mm > 0.3 else "ok"
    return rec
