"""The thesis cell in MuJoCo, built with mujoco.MjSpec from the cell model.

    sim = SimCell.from_cell(load_cell("programs/cells/thesis.toml"), seed=1)
    seen = sim.present("PEG3")           # the part appears on the conveyor
    ... drive the arm to it ...
    sim.grasp("PEG3")                    # False: OBJFAIL
    sim.reset_bias(); sim.sensor_wrench("BLOCKS_SIDE4")

Units at this interface: mm, degrees, N, N·m, seconds; frames are 4×4
matrices in mm or runtime.geometry.Frame. Inside MuJoCo everything is SI.

What is in the world (§2.2, §4.2, §5.4.1):
  * the cell's robot (sim_arm.py): the SIR-1 from its D-H data with its
    passive compliance (arm.py), any other arm from its own data (body_arm.py);
  * the fixed objects (fixture table, block) as static boxes, the block's
    holes cut as rings of facets that turn to face the peg (hole.py);
  * the force sensor where the cell model mounts it (fs6.py): the FS6-120A
    between the fixture and the part with the hole (§3.2.2 ii), reading the
    load of the objects standing on it; or a sensor at the flange (the
    UR5e's), between the flange and the gripper, reading what the gripper
    and the part it holds put on the flange;
  * the conveyor, where presented parts appear at their pose plus seeded
    scatter; parts not yet presented wait off-stage, weightless and without
    contacts;
  * a grasp is a weld between the hand and the part, switched on at GRASP;
    between the wrist and the hand, the cell model's passive compliance: the
    part's pivot in the pads and an RCC when one is fitted (compliance.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from runtime import geometry as G
from runtime.cellmodel import Obj
from runtime.geometry import Frame
from runtime.robots.base import Robot
from runtime.sim import gripper as gripper_mod
from runtime.sim import compliance as compliance_mod
from runtime.sim import hole as hole_mod
from runtime.sim import pin_pattern
from runtime.sim import settings as S
from runtime.sim import sim_arm
from runtime.sim.fs6 import sensor_for
from runtime.sim.contacts.mount import Mounts
from runtime.sim.contacts.scene import quat as _quat, to_m as _to_m   # (imported from here by others too)
from runtime.sim.tiling import tile_rectangle

MM = 1e-3

# Where a presented part lands around its nominal pose before the vision system
# measures it (the cell model gives only the vision system's error). The
# conveyor's end stop puts parts within a few mm.
SCATTER_MM = 2.0
SCATTER_DEG = 5.0
# What the open gripper can close on (§6: not around the part -> OBJFAIL).
GRASP_CAPTURE_MM = 3.0      # across the jaws' axis
GRASP_AXIAL_MM = 5.0        # along the approach
GRASP_TILT_DEG = 5.0        # approach vector against the part's grasp axis
GRASP_TURN_DEG = 10.0       # boxes only: jaws across the part (mod 180°)

SENSOR_RADIUS_MM = 50.0
CONVEYOR = dict(length_mm=600.0, width_mm=120.0, thickness_mm=20.0, beyond_end_mm=60.0)
FLOOR_BELOW_BASE_MM = 1000.0
PARKING_XYZ_M = (-3.0, -3.0, 0.5)
PART_MEETS = S.GROUP_STATIC | S.GROUP_PART | S.GROUP_ARM     # a placed part's conaffinity


class SimError(RuntimeError):
    """A request the simulated cell cannot carry out (unknown part, held part…)."""


@dataclass
class SimObject:
    name: str
    obj: Obj
    body: int                    # MuJoCo body id (-1 for static objects)
    geoms: list[int]
    movable: bool
    weld: int = -1               # grasp weld equality id
    state: str = "parked"        # parked | placed | held | fixed
    park_index: int = 0


@dataclass
class SimHole:
    side: str
    index: int                   # pattern index
    body: int                    # the rings' body
    T: np.ndarray                # {H} in world (m)
    geometry: hole_mod.HoleGeometry
    geoms: list[int] = field(default_factory=list)       # every box of the hole (rings, corners, floor)
    mouth: np.ndarray = field(default_factory=lambda: np.zeros(0, int))   # top ring, chamfer, corners
    mouth_on: bool = True
    quat_rel: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0, 0]))   # rings in their parent, unturned


def frame_from_matrix(t: np.ndarray) -> Frame:
    """A 4×4 (mm) as a Frame with R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    r = t[:3, :3]
    pitch = math.degrees(math.asin(max(-1.0, min(1.0, -r[2, 0]))))
    if abs(r[2, 0]) < 1 - 1e-12:
        roll = math.degrees(math.atan2(r[2, 1], r[2, 2]))
        yaw = math.degrees(math.atan2(r[1, 0], r[0, 0]))
    else:                        # gimbal lock: put it all in yaw
        roll, yaw = 0.0, math.degrees(math.atan2(-r[0, 1], r[1, 1]))
    return Frame((float(t[0, 3]), float(t[1, 3]), float(t[2, 3])), (roll, pitch, yaw))




def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _pose_kw(t_m: np.ndarray) -> dict:
    return {"pos": list(t_m[:3, 3]), "quat": list(_quat(t_m[:3, :3]))}


class SimCell:
    """The simulated cell. Build it with SimCell.from_cell(cell, seed)."""

    # ------------------------------------------------------------------ build
    @classmethod
    def from_cell(cls, cell, seed: int = 0, *, robot: Robot | None = None,
                  objects=None, holes=None, hole_facets: int = S.HOLE_FACETS,
                  sensor_noise_counts: float = 0.0, rcc: bool | None = None) -> "SimCell":
        """Build the MuJoCo model of `cell` (a runtime.cellmodel.CellModel).

        `seed` fixes the presentation scatter, the vision error and the
        sensor noise. The reduced scene for Monte-Carlo trials: `objects`
        names the movable parts to include (default: all) and `holes` the
        hole sides to cut (default: all; the others are left solid).
        objects=["PEG3"], holes=["BLOCKS_SIDE4"] steps about 1.6× faster
        than the whole cell. `robot` (default: the cell's) is a
        runtime.robots Robot; `sensor_noise_counts` is the sensor's noise
        (fs6.sensor_for: FS6-120A counts, or multiples of the UR5e sensor's
        precision). `rcc`: fit the cell model's RCC (True), leave it off
        (False) or as its `fitted` says (None)."""
        return cls(cell, seed, robot or cell.robot, objects, holes, hole_facets, sensor_noise_counts, rcc)

    def __init__(self, cell, seed, robot, objects, holes, hole_facets, sensor_noise_counts, rcc=None):
        self.cell = cell
        self.arm = sim_arm.for_robot(robot)
        self.robot = robot                  # the Robot: forward(), nearest(), limits, home
        self.sir1 = self.arm.sir1           # the SIR-1's own model, None for any other arm
        self.flange_sensor = cell.sensor.on_flange
        self.rng = np.random.default_rng(seed)
        self.after_advance: list = []
        self._cut = None if holes is None else set(holes)
        if self._cut is not None:
            bad = [h for h in self._cut if h not in cell.sides or cell.sides[h].kind != "hole"]
            if bad:
                raise SimError(f"no hole side named {', '.join(sorted(bad))} in the cell")
        spec = mujoco.MjSpec()
        spec.modelname = f"tal_{cell.name}"
        self._options(spec)
        self._arm = self.arm.build(spec, cell.tool.xyz_mm)
        # the body the gripper and the grasp weld hang from: the flange, or the sensor's tool side
        self._grip_body_name = self._build_flange_sensor(spec) if self.flange_sensor else self._arm.flange_body
        self._compliance = compliance_mod.build(
            spec, spec.body(self._grip_body_name), cell.tool.matrix(), cell.gripper,
            compliance_mod.fitted_rcc(cell, rcc), *compliance_mod.load_of(cell))
        spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.1],
                                pos=[0, 0, -FLOOR_BELOW_BASE_MM * MM], rgba=[0.5, 0.5, 0.5, 1],
                                **self._static_kw(0.5))
        self._objects: dict[str, SimObject] = {}
        self._holes: list[SimHole] = []
        self._sensor_parts: list[str] = []
        hole_specs = self._build_fixed(spec, hole_facets)
        self._build_conveyor(spec)
        wanted = None if objects is None else set(objects)
        movable = [o for o in cell.objects.values()
                   if o.location.kind != "fixed" and (wanted is None or o.name in wanted)]
        if wanted is not None:
            unknown = wanted - {o.name for o in cell.objects.values() if o.location.kind != "fixed"}
            if unknown:
                raise SimError(f"no movable object named {', '.join(sorted(unknown))} in the cell")
        for k, o in enumerate(movable):
            self._build_part(spec, o, k)
        self.mounts = Mounts(spec, cell, "fs6_plate", cell.T_S_B.matrix(), [o.name for o in movable])   # fastening contacts

        self.spec = spec
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        # Resolve names to ids.
        self._jnt_qpos = np.array([m.joint(j).qposadr[0] for j in self._arm.joints])
        self._jnt_dof = np.array([m.joint(j).dofadr[0] for j in self._arm.joints])
        self._wrist_body = m.body(self._arm.flange_body).id
        self.gripper = gripper_mod.Gripper.of(m, cell)
        self.compliance = compliance_mod.ComplianceState(m, self._compliance)
        for so in self._objects.values():
            if so.movable:
                so.body = m.body(f"part_{so.name}").id
                so.geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == so.body]
                so.weld = m.equality(f"grasp_{so.name}").id
        for side, index, hg, T, T_rel in hole_specs:
            body = m.body(f"hole_{side}_{index}")
            prefix = f"{side}_{index}_"
            mine = [g for g in range(m.ngeom) if (m.geom(g).name or "").startswith(prefix)]
            mouth = [g for g in mine if any(k in m.geom(g).name[len(prefix):] for k in ("top", "chamfer", "corner"))]
            self._holes.append(SimHole(side, index, body.id, T, hg, mine, np.array(mouth, int),
                                       quat_rel=_quat(T_rel[:3, :3])))
        self._hole_arrays = {
            "R": np.array([h.T[:3, :3] for h in self._holes]).reshape(-1, 3, 3),
            "o": np.array([h.T[:3, 3] for h in self._holes]).reshape(-1, 3),
            "q": np.array([h.quat_rel for h in self._holes]).reshape(-1, 4),
            "outer": np.array([h.geometry.outer for h in self._holes]),
            "depth": np.array([h.geometry.depth for h in self._holes]),
            "mouth_on": np.ones(len(self._holes), bool),
        }
        # a part farther than this from a hole's entrance cannot touch the hole
        self._hole_arrays["cull"] = np.hypot(self._hole_arrays["outer"] * 1.5, self._hole_arrays["depth"]) + 0.01
        # Geoms whose contacts load the sensor under the fixture: everything in the plate's subtree.
        under = np.zeros(m.nbody, bool)
        if not self.flange_sensor:
            plate = m.body("fs6_plate").id
            for b in range(m.nbody):
                k = b
                while k > 0 and k != plate:
                    k = m.body_parentid[k]
                under[b] = k == plate
        self._on_sensor = under[m.geom_bodyid]
        names = ("ft_force", "ft_torque") if self.flange_sensor else ("fs6_force", "fs6_torque")
        fa, ta = m.sensor(names[0]).adr[0], m.sensor(names[1]).adr[0]
        assert ta == fa + 3, "the force and torque sensors must be adjacent"
        self._fs6_span = (int(fa), int(fa) + 6)
        self._acc = np.zeros(6)
        self._nacc = 0
        self._sensor_mass = sum(self.cell.objects[n].mass_kg for n in self._sensor_parts)
        self._sensor_com = self._sensor_com_world()
        self._T_S = _to_m(cell.T_S_B.matrix())
        self._probes = self._probe_table()

        f_dead = self._sensor_mass * m.opt.gravity           # the fixture's own weight
        m_dead = _cross(self._sensor_com - self._T_S[:3, 3], f_dead)
        self._dead_load = np.concatenate([self._T_S[:3, :3].T @ f_dead, self._T_S[:3, :3].T @ m_dead])
        self.sensor = sensor_for(cell.sensor, sensor_noise_counts, self.rng)
        self.mounts.bind(self)
        self.reset()

    def _options(self, spec: mujoco.MjSpec) -> None:
        S.apply_physics(spec)
        spec.stat.meansize = 0.05
        spec.visual.global_.offwidth = 640
        spec.visual.global_.offheight = 480

    def _contact_kw(self, mu: float) -> dict:
        return S.contact_kw(mu)

    def _static_kw(self, mu: float) -> dict:
        return dict(contype=S.GROUP_STATIC, conaffinity=0, density=0.0, **self._contact_kw(mu))

    def _part_kw(self, mu: float) -> dict:
        return dict(contype=S.GROUP_PART, conaffinity=PART_MEETS, **self._contact_kw(mu))

    # -- fixed objects: the fixture, the block and its holes, the sensor ----
    def _build_fixed(self, spec, facets):
        """Static geometry. The FS6-120A is a body at {S}; the objects standing
        on it are geoms of its child body, the 'plate', so that MuJoCo's own
        force and torque sensors at {S} read exactly what the plate puts on it."""
        cell = self.cell
        hole_specs = []
        T_S = cell.T_S_B.matrix()
        T_S_inv = G.inverse(T_S)
        fixed = [o for o in cell.objects.values() if o.location.kind == "fixed"]
        sensor_bottom_s = None
        on = {}
        for o in fixed:
            bottom_s = (T_S_inv @ cell.object_in_base(o.name))[2, 3] - o.height_mm / 2
            on[o.name] = self._on_sensor_rule(o, bottom_s)
            if o.location.frame == "S" and not on[o.name]:
                top_s = min(bottom_s + o.height_mm, 0.0)
                sensor_bottom_s = top_s if sensor_bottom_s is None else max(sensor_bottom_s, top_s)
        if self.flange_sensor:           # nothing stands on a sensor: it rides on the arm
            for o in fixed:
                self._build_static_object(spec.worldbody, np.eye(4), o, facets, hole_specs)
                self._objects[o.name] = SimObject(o.name, o, -1, [], False, state="fixed")
            return hole_specs
        # The FS6-120A: a cylinder from what it stands on up to {S}, its top plate.
        bottom = -50.0 if sensor_bottom_s is None or sensor_bottom_s >= 0 else sensor_bottom_s
        fs6 = spec.worldbody.add_body(name="fs6_120a", **_pose_kw(_to_m(T_S)))
        fs6.add_geom(name="fs6_120a", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                     size=[SENSOR_RADIUS_MM * MM, -bottom / 2 * MM], pos=[0, 0, bottom / 2 * MM],
                     rgba=[0.6, 0.6, 0.65, 1], **self._static_kw(0.5))
        plate = fs6.add_body(name="fs6_plate")
        plate.add_site(name="fs6", size=[0.005] * 3)
        self._add_ft_sensors(spec, "fs6", "fs6")
        for o in fixed:
            parent, T_parent = (plate, T_S) if on[o.name] else (spec.worldbody, np.eye(4))
            self._build_static_object(parent, T_parent, o, facets, hole_specs)
            self._objects[o.name] = SimObject(o.name, o, -1, [], False, state="fixed")
            if on[o.name]:
                self._sensor_parts.append(o.name)
        # The plate carries the cell model's masses (its geoms weigh nothing), so
        # the sensor reads the fixture's true weight before RB.
        masses = [(cell.objects[n].mass_kg, (T_S_inv @ cell.object_in_base(n))[:3, 3] * MM) for n in self._sensor_parts]
        total = sum(w for w, _ in masses)
        if total > 0:
            plate.explicitinertial = True
            plate.mass = total
            plate.ipos = list(sum(w * p for w, p in masses) / total)
            plate.inertia = [total * 1e-3] * 3
        return hole_specs

    @staticmethod
    def _add_ft_sensors(spec, prefix: str, site: str) -> None:
        """MuJoCo's force and torque sensors at a site: what its body's parent exerts on the body's
        subtree, in the site's frame (the load the subtree puts on the sensor is its opposite)."""
        spec.add_sensor(name=f"{prefix}_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
        spec.add_sensor(name=f"{prefix}_torque", type=mujoco.mjtSensor.mjSENS_TORQUE,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)

    def _build_flange_sensor(self, spec) -> str:
        """A sensor at the flange: the tool side is a body fixed to the flange, with the sensor's
        site at the flange frame ({S} = the flange); the grasp weld holds a part to it, so the
        sensor reads the load the held part puts on the flange (MuJoCo counts a weld's force in
        the bodies' interaction forces). Returns that body's name."""
        tool = spec.body(self._arm.flange_body).add_body(name="ft_tool")
        tool.gravcomp = 1.0
        tool.add_site(name="ft", size=[0.004] * 3)
        self._add_ft_sensors(spec, "ft", "ft")
        return "ft_tool"

    def _on_sensor_rule(self, o, bottom_s: float) -> bool:
        """Does the FS6-120A carry this fixed object? The cell model says (§3.2.2 ii)."""
        rule = getattr(self.cell, "on_sensor", None)
        if rule is not None:
            return bool(rule(o.name))
        return o.location.frame == "S" and bottom_s > -1e-6

    def _build_static_object(self, parent, T_parent_mm, o, facets, hole_specs) -> None:
        """Geoms of a fixed object in `parent` (whose frame is T_parent in {B});
        holes in its top face are cut out."""
        kw = self._static_kw(o.friction)
        half = np.array(o.size_mm, float) / 2
        has_holes = any(s.kind == "hole" for s in o.sides.values())
        rgba = [0.55, 0.6, 0.7, 1] if has_holes else [0.45, 0.35, 0.25, 1]
        holes = []                                        # (side, index, centre_xy_obj_mm, HoleGeometry, T_side)
        for s in o.sides.values():
            if s.kind != "hole" or (self._cut is not None and s.name not in self._cut):
                continue
            T_side = s.pose.matrix()
            on_top = (o.shape == "box" and abs(T_side[2, 3] - half[2]) < 1e-6
                      and np.allclose(T_side[:3, 2], [0, 0, 1], atol=1e-9))
            if not on_top:
                raise SimError(f"{s.name}: the simulation cuts holes only in the top face of a box")
            R, c = s.diameter_mm / 2, s.chamfer_mm
            for k, (px, py) in enumerate(s.pattern_mm or ((0.0, 0.0),)):
                centre = T_side @ np.array([px, py, 0.0, 1.0])
                hg = hole_mod.HoleGeometry(R * MM, s.depth_mm * MM, c * MM,
                                           hole_mod.square_half_side(R * MM, c * MM))
                holes.append((s.name, k, centre[:2], hg, T_side @ G.translate(px, py, 0)))
        T_obj = _to_m(G.inverse(T_parent_mm) @ self.cell.object_in_base(o.name))   # in the parent
        if not holes:
            if o.shape == "box":
                parent.add_geom(name=f"fixed_{o.name}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                size=list(half * MM), rgba=rgba, **_pose_kw(T_obj), **kw)
            else:
                parent.add_geom(name=f"fixed_{o.name}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                                size=[o.diameter_mm / 2 * MM, o.length_mm / 2 * MM],
                                rgba=rgba, **_pose_kw(T_obj), **kw)
            return
        squares = [(cx, cy, hg.outer / MM) for _, _, (cx, cy), hg, _ in holes]
        for i, (cx, cy, hx, hy) in enumerate(tile_rectangle(half[0], half[1], squares)):
            parent.add_geom(name=f"fixed_{o.name}_{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                            size=[hx * MM, hy * MM, half[2] * MM], rgba=rgba,
                            **_pose_kw(T_obj @ _to_m(G.translate(cx, cy, 0))), **kw)
        T_world = _to_m(T_parent_mm)
        for side, k, _, hg, T_side in holes:
            T_H = T_obj @ _to_m(T_side)                   # {H} in the parent (m)
            # The fixed material of the hole's square (corners, floor) ...
            for g in hole_mod.add_hole_corners(parent, T_H, hg, o.size_mm[2] * MM, f"{side}_{k}", kw):
                g.rgba = rgba
            # ... and the rings, a body of their own that turns to face the peg.
            ring = parent.add_body(name=f"hole_{side}_{k}", **_pose_kw(T_H))
            for g in hole_mod.add_hole_rings(ring, hg, facets, f"{side}_{k}", kw):
                g.rgba = [0.6, 0.65, 0.75, 1]
            hole_specs.append((side, k, hg, T_world @ T_H, T_H))

    def _build_conveyor(self, spec) -> None:
        """The belt's top is the plane z = 0 of {C}; parts arrive along −x_C."""
        c = CONVEYOR
        L, W, H, end = c["length_mm"], c["width_mm"], c["thickness_mm"], c["beyond_end_mm"]
        belt = getattr(self.cell, "conveyor", None)
        if belt is not None and belt.given:       # the cell model's belt: feeder to pick point, and its run-out
            L, end = belt.length_mm + belt.run_out_mm, belt.run_out_mm
        T = self.cell.T_C_B.matrix() @ G.translate(end - L / 2, 0, -H / 2)
        spec.worldbody.add_geom(name="conveyor", type=mujoco.mjtGeom.mjGEOM_BOX,
                                size=[L / 2 * MM, W / 2 * MM, H / 2 * MM], rgba=[0.15, 0.15, 0.15, 1],
                                **_pose_kw(_to_m(T)), **self._static_kw(0.8))

    # -- movable parts ----------------------------------------------------
    def _build_part(self, spec, o, k: int) -> None:
        body = spec.worldbody.add_body(name=f"part_{o.name}", pos=self._parking(k))
        body.add_freejoint(name=f"free_{o.name}")
        kw = self._part_kw(o.friction)
        if pin_pattern.add_pinned_part(body, o, kw, [0.3, 0.7, 0.3, 1]):
            pass                                         # a bracket with pins (MULT_PEG_IN_HOLE)
        elif o.shape == "cylinder":
            body.add_geom(name=f"part_{o.name}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                          size=[o.diameter_mm / 2 * MM, o.length_mm / 2 * MM], mass=o.mass_kg,
                          rgba=[0.8, 0.8, 0.2, 1], **kw)
        else:
            body.add_geom(name=f"part_{o.name}", type=mujoco.mjtGeom.mjGEOM_BOX,
                          size=[v / 2 * MM for v in o.size_mm], mass=o.mass_kg,
                          rgba=[0.3, 0.7, 0.3, 1], **kw)
        spec.add_equality(name=f"grasp_{o.name}", type=mujoco.mjtEq.mjEQ_WELD,
                          objtype=mujoco.mjtObj.mjOBJ_BODY, name1=self._compliance.hand_body,
                          name2=f"part_{o.name}", active=False,
                          solref=list(S.EQ_SOLREF), solimp=list(self._compliance.weld_solimp))
        self._objects[o.name] = SimObject(o.name, o, -1, [], True, state="parked", park_index=k)

    @staticmethod
    def _parking(k: int) -> list[float]:
        x, y, z = PARKING_XYZ_M
        return [x + 0.3 * k, y, z]

    def _probe_table(self):
        """Every part end that can probe a hole: (body, centre in the body, m)."""
        rows = []
        self._part_names = [so.name for so in self._objects.values() if so.movable]
        self._part_bodies = np.array([self._objects[n].body for n in self._part_names], int)
        self._part_placed = np.zeros(len(self._part_names), bool)
        # bounding radius of each part about its frame's origin (m)
        self._part_radius = np.array([np.linalg.norm(self._objects[n].obj.size_mm) / 2 * MM + 0.005
                                      for n in self._part_names])
        part_of = []
        for k, name in enumerate(self._part_names):
            so = self._objects[name]
            for s in so.obj.sides.values():
                if s.kind != "end":
                    continue
                T = s.pose.matrix()
                for px, py in (s.pattern_mm or ((0.0, 0.0),)):
                    rows.append((so.body, (T @ np.array([px, py, 0.0, 1.0]))[:3] * MM))
                    part_of.append(k)
        self._probe_part = np.array(part_of, int)
        if not rows:
            return np.zeros(0, int), np.zeros((0, 3))
        return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])

    def _sensor_com_world(self) -> np.ndarray:
        if not self._sensor_parts:
            return np.zeros(3)
        ws = [(self.cell.objects[n].mass_kg, self.cell.object_in_base(n)[:3, 3] * MM) for n in self._sensor_parts]
        total = sum(w for w, _ in ws)
        return sum((w * p for w, p in ws), np.zeros(3)) / total

    # ------------------------------------------------------------- state
    def reset(self, seed: int | None = None) -> None:
        """Back to the start: arm at soft home, parts off-stage (LOCPIN-like
        parts assembled in their holes), sensor zeroed. With a seed, the
        scatter, vision and sensor noise restart from it (one trial, one seed)."""
        m, d = self.model, self.data
        if seed is not None:
            self.rng = np.random.default_rng(seed)
            self.sensor._rng = self.rng
        mujoco.mj_resetData(m, d)
        self.mounts.reset()
        home = self.robot.home_joints_deg
        d.qpos[self._jnt_qpos] = np.radians(home)
        d.ctrl[:] = self.arm.setpoints_rad(home)
        for so in self._objects.values():
            if so.movable:
                self._park(so)
                if so.obj.location.kind == "assembled":
                    self._place(so, self._assembled_pose_m(so.obj))
        self._targets_deg = home.copy()
        self.gripper.open()
        self._t_goal = 0.0
        self.step_count = 0
        for h in self._holes:
            m.body_quat[h.body] = h.quat_rel
        mujoco.mj_forward(m, d)
        self._turn_holes()
        mujoco.mj_forward(m, d)
        self._acc[:] = 0.0
        self._nacc = 0
        self.sensor.next_sample_s = 0.0
        self.sensor.sample(-self._fs6_now(), d.time)
        self.sensor.reset_bias()

    def _assembled_pose_m(self, obj) -> np.ndarray:
        """A part assembled in a hole, where the cell model seats it (on the
        hole's floor unless it gives a depth), a hair up so it starts free."""
        host = self.cell.sides[obj.location.assembled_in]
        lift = self.cell.side_in_base(host.name)[:3, 2] * 0.005
        return _to_m(G.translate(*lift) @ self.cell.object_in_base(obj.name))

    def _park(self, so: SimObject) -> None:
        m, d = self.model, self.data
        adr = m.jnt_qposadr[m.body_jntadr[so.body]]
        d.qpos[adr:adr + 3] = self._parking(so.park_index)
        d.qpos[adr + 3:adr + 7] = [1, 0, 0, 0]
        d.qvel[m.body_dofadr[so.body]:m.body_dofadr[so.body] + 6] = 0
        m.body_gravcomp[so.body] = 1.0
        for g in so.geoms:
            m.geom_contype[g] = 0
            m.geom_conaffinity[g] = 0
        d.eq_active[so.weld] = 0
        so.state = "parked"
        self._placed_changed()

    def _place(self, so: SimObject, T_m: np.ndarray) -> None:
        m, d = self.model, self.data
        adr = m.jnt_qposadr[m.body_jntadr[so.body]]
        d.qpos[adr:adr + 3] = T_m[:3, 3]
        d.qpos[adr + 3:adr + 7] = _quat(T_m[:3, :3])
        d.qvel[m.body_dofadr[so.body]:m.body_dofadr[so.body] + 6] = 0
        m.body_gravcomp[so.body] = 0.0
        for g in so.geoms:
            m.geom_contype[g] = S.GROUP_PART
            m.geom_conaffinity[g] = PART_MEETS
        so.state = "placed"
        self._placed_changed()

    # ------------------------------------------------------------ stepping
    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def step(self, n: int = 1) -> None:
        """Advance n physics steps; the sensor reads and the holes turn on schedule.

        The FS6-120A's reading is the mean load over its sample period, not
        the load at one instant: a sliding contact in MuJoCo's soft model
        chatters at a few hundred Hz (the convex model pushes sliding bodies
        apart at about μ·v), and the mean is what the momentum balance — and
        a strain gauge behind its filter — gives."""
        m, d = self.model, self.data
        sd, lo, hi = d.sensordata, self._fs6_span[0], self._fs6_span[1]
        acc = self._acc
        due = self.sensor.next_sample_s - 1e-12
        mounts = self.mounts
        for _ in range(int(n)):
            if mounts.active:
                mounts.before_step(m, d)
            mujoco.mj_step(m, d)
            acc += sd[lo:hi]
            self._nacc += 1
            if d.time >= due:
                self._events()
                due = self.sensor.next_sample_s - 1e-12
        self.step_count += int(n)

    def advance(self, seconds: float) -> None:
        """Advance by `seconds` of simulated time (whole steps, no drift)."""
        if seconds < 0:
            raise ValueError("cannot advance by a negative time")
        # Keep the goal on its own clock (so 240 cycles of 1/240 s are 1 s),
        # unless the sim was stepped on by other means since.
        base = self._t_goal if abs(self.time - self._t_goal) < self.timestep else self.time
        self._t_goal = base + seconds
        n = int(round((self._t_goal - self.time) / self.timestep))
        if n > 0:
            self.step(n)
        for hook in self.after_advance:      # the moving belt (runtime/sim/conveyor.py)
            hook()

    def _events(self) -> None:
        """At each sensor period: read the sensor (the period's mean load), then
        turn the hole rings to their probes for the next one."""
        if self.sensor.due(self.data.time):
            mean = self._acc / max(1, self._nacc) if self._nacc else self._fs6_now()
            self.sensor.sample(-mean, self.data.time)    # MuJoCo gives the plate's support; the load is its opposite
            self._acc[:] = 0.0
            self._nacc = 0
        self.compliance.slip(self.data)
        self._turn_holes()

    def _fs6_now(self) -> np.ndarray:
        """MuJoCo's force and torque sensors at {S} (the support of the plate), now."""
        return self.data.sensordata[self._fs6_span[0]:self._fs6_span[1]].copy()

    def _turn_holes(self) -> None:
        """Turn each hole's rings to face the part end probing it (hole.py), and
        switch its mouth (top ring, chamfer, corners) off while that end is
        down the bore with no other part about: the mouth cannot be touched
        then, and it is two thirds of the hole's facets."""
        if not self._holes:
            return
        d = self.data
        bodies, local = self._probes
        hp = self._hole_arrays
        placed = self._part_placed
        pts = np.empty((0, 3))
        if len(bodies):
            keep = placed[self._probe_part]
            bodies, local = bodies[keep], local[keep]
            if len(bodies):
                R = d.xmat[bodies].reshape(-1, 3, 3)
                pts = d.xpos[bodies] + (R @ local[:, :, None])[:, :, 0]
        centres = d.xpos[self._part_bodies[placed]]
        radius = self._part_radius[placed]
        # Cheap cull: which holes have a placed part anywhere near them?
        near = np.zeros(len(self._holes), bool)
        if len(centres):
            gap = np.linalg.norm(centres[None, :, :] - hp["o"][:, None, :], axis=2)
            near = (gap < hp["cull"][:, None] + radius[None, :]).any(axis=1)
        for k in np.flatnonzero(near | ~hp["mouth_on"]):
            h = self._holes[k]
            mouth_on = True
            if len(pts):
                rel = (pts - hp["o"][k]) @ hp["R"][k]                      # probes in {H}
                lateral = np.hypot(rel[:, 0], rel[:, 1])
                usable = (lateral < h.geometry.outer + 0.02) & (rel[:, 2] < 0.05) \
                    & (rel[:, 2] > -h.geometry.depth - 0.05)
                if usable.any():
                    idx = np.flatnonzero(usable)
                    # the end at or nearest the entrance (not the far end of the same part)
                    i = idx[np.argmin(lateral[idx] + np.maximum(rel[idx, 2], 0.0))]
                    if lateral[i] > 1e-9:
                        self.model.body_quat[h.body] = hole_mod.phase_quat(hp["q"][k], rel[i, :2])
                    if rel[i, 2] < -h.geometry.chamfer - 0.5 * MM:
                        # the end is down the bore; is any other part about the mouth?
                        crel = (centres - hp["o"][k]) @ hp["R"][k]
                        about = (np.hypot(crel[:, 0], crel[:, 1]) < h.geometry.outer + radius) \
                            & (crel[:, 2] > -h.geometry.depth - radius) & (crel[:, 2] < radius) \
                            & (self._part_bodies[placed] != bodies[i])
                        mouth_on = bool(about.any())
            if mouth_on != h.mouth_on:
                self.model.geom_contype[h.mouth] = S.GROUP_STATIC if mouth_on else 0
                h.mouth_on = mouth_on
                hp["mouth_on"][k] = mouth_on

    def _placed_changed(self) -> None:
        """Keep the table of parts that take part in contacts (not parked) current."""
        self._part_placed = np.array([self._objects[n].state != "parked" for n in self._part_names], bool)

    # ------------------------------------------------------------ the arm
    def arm_joints_deg(self) -> np.ndarray:
        """The joint angles as the encoders read them (the SIR-1's backlash is beyond them)."""
        return np.degrees(self.data.qpos[self._jnt_qpos])

    def joint_targets_deg(self) -> np.ndarray:
        return self._targets_deg.copy()

    def clip_joints_deg(self, q) -> np.ndarray:
        """The nearest joint vector inside the limits the servos are held to (the SIR-1: every
        motor range and θ3's), a hair inside, so the servos never press on a stop."""
        return self.arm.clip(q)

    def command_joints_deg(self, q) -> np.ndarray:
        """Set the servo targets (joint angles, degrees), clipped to the limits;
        returns what was commanded. The arm moves as the sim advances."""
        q = self.clip_joints_deg(q)
        self._targets_deg = q
        self.data.ctrl[:] = self.arm.setpoints_rad(q)
        return q.copy()

    def move_joints_deg(self, q, duration_s: float = 1.0, settle_s: float = 0.2) -> None:
        """Ramp the targets to q over `duration_s` (cosine profile), then settle."""
        start = self._targets_deg.copy()
        goal = self.clip_joints_deg(q)
        n = max(1, int(round(duration_s / (4 * self.timestep))))
        for i in range(1, n + 1):
            s = 0.5 - 0.5 * math.cos(math.pi * i / n)
            self.command_joints_deg(start + s * (goal - start))
            self.step(4)
        self.advance(settle_s)

    def hand_pose(self) -> np.ndarray:
        """The flange frame ({W} on the SIR-1) in {B} (4×4, mm) where it really is (with backlash)."""
        d = self.data
        t = np.eye(4)
        t[:3, :3] = d.xmat[self._wrist_body].reshape(3, 3)
        t[:3, 3] = d.xpos[self._wrist_body] / MM
        return t

    def _body_pose(self, body: int) -> np.ndarray:
        t = np.eye(4)
        t[:3, :3] = self.data.xmat[body].reshape(3, 3)
        t[:3, 3] = self.data.xpos[body] / MM
        return t

    def hand_pose_fk(self) -> np.ndarray:
        """The flange frame as the robot believes it: FK of the encoder angles."""
        return self.robot.forward(self.arm_joints_deg())

    def sensor_pose(self) -> np.ndarray:
        """The sensor frame {S} in {B} (4×4, mm) as the host knows it: T_S_B under the fixture,
        the flange by FK of the encoders at the flange."""
        return self.hand_pose_fk() if self.flange_sensor else self.cell.T_S_B.matrix()

    # ------------------------------------------------------------ parts
    def _object(self, name: str) -> SimObject:
        so = self._objects.get(name)
        if so is None:
            raise SimError(f"no object {name} in the simulated cell")
        return so

    def object_pose(self, name: str) -> np.ndarray:
        """Where a part really is: its object frame in {B} (4×4, mm)."""
        so = self._object(name)
        if not so.movable:
            return self.cell.object_in_base(name)
        d = self.data
        t = np.eye(4)
        t[:3, :3] = d.xmat[so.body].reshape(3, 3)
        t[:3, 3] = d.xpos[so.body] / MM
        return t

    def side_pose(self, side: str) -> np.ndarray:
        """Where a side really is, in {B} (4×4, mm)."""
        s = self.cell.sides[side]
        return self.object_pose(s.obj) @ s.pose.matrix()

    def present(self, obj_name: str) -> Frame:
        """Put the part on the conveyor (nominal pose plus scatter) and return
        the object frame in {B} as the vision system reports it (within the
        cell model's noise of the truth)."""
        so = self._object(obj_name)
        loc = so.obj.location
        if not so.movable or loc.kind != "presented":
            raise SimError(f"{obj_name} is not presented on the conveyor")
        if so.state == "held":
            raise SimError(f"{obj_name} is in the gripper")
        T_nom = self.cell.frame_matrix("C") @ loc.pose.matrix()
        actual = T_nom @ self._planar_noise(SCATTER_MM, SCATTER_DEG)
        self._place(so, _to_m(actual))
        mujoco.mj_forward(self.model, self.data)
        seen = actual @ self._planar_noise(loc.noise_mm, loc.noise_deg)
        return frame_from_matrix(seen)

    def locate(self, obj_name: str) -> np.ndarray:
        """The vision system's measure of a part lying in its view (the flip station): the true
        pose within the part's `noise` and `noise_angle` in the plane (4×4, mm). Which face is
        up it tells (assumed: a mark or the chamfered bore of a real washer shows it)."""
        so = self._object(obj_name)
        loc = so.obj.location
        return self.object_pose(obj_name) @ self._planar_noise(loc.noise_mm, loc.noise_deg)

    def _planar_noise(self, radius_mm: float, angle_deg: float) -> np.ndarray:
        """A shift uniform over a disc and a turn uniform in ±angle, in the plane."""
        r = radius_mm * math.sqrt(self.rng.uniform())
        a = self.rng.uniform(0, 2 * math.pi)
        return G.transform((r * math.cos(a), r * math.sin(a), 0.0), G.rot_z(self.rng.uniform(-angle_deg, angle_deg)))

    def grasp(self, obj_name: str) -> bool:
        """Close the gripper on the part. False (OBJFAIL) when the gripper is
        not around it; the part is then left where it is."""
        so = self._object(obj_name)
        if not so.movable or so.state == "parked":
            return False
        if any(o.state == "held" for o in self._objects.values()):
            raise SimError("the gripper already holds a part")
        T_G = self.hand_pose() @ self.cell.tool.matrix()
        T_obj = self.object_pose(obj_name)
        err = G.inverse(so.obj.grasp.matrix()) @ G.inverse(T_obj) @ T_G   # {G} in the expected {G}
        if err[2, 2] < 0:                # from the other side: a part turned over (FLIP_OVER)
            err = G.inverse(G.FLIP @ so.obj.grasp.matrix()) @ G.inverse(T_obj) @ T_G
        lateral = math.hypot(err[0, 3], err[1, 3])
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, err[2, 2]))))
        turn = math.degrees(math.atan2(err[1, 0], err[0, 0]))
        if lateral > GRASP_CAPTURE_MM or abs(err[2, 3]) > GRASP_AXIAL_MM or tilt > GRASP_TILT_DEG:
            return False
        if so.obj.shape == "box" and abs((turn + 90.0) % 180.0 - 90.0) > GRASP_TURN_DEG:
            return False
        # Hold the part where it is: the grasp error goes with it into mating.
        # The pads close at rest on it (the grasp's pivots start at zero).
        m, d = self.model, self.data
        if self._compliance.grasp_joints:
            self.compliance.zero(d, self._compliance.grasp_joints)
            mujoco.mj_forward(m, d)
        rel = G.inverse(self._body_pose(self.compliance.hand_body)) @ T_obj     # part in the hand, mm
        eq = so.weld
        m.eq_data[eq, 0:3] = 0.0                          # anchor: the part's origin
        m.eq_data[eq, 3:6] = rel[:3, 3] * MM
        m.eq_data[eq, 6:10] = _quat(rel[:3, :3])
        m.eq_data[eq, 10] = 1.0
        d.eq_active[eq] = 1
        m.body_gravcomp[so.body] = 1.0                    # the servos hold its weight
        so.state = "held"
        self.part_contacts(so.name)                      # the fingers hold it: no contact with the arm
        self.gripper.close_on(so.obj)
        mujoco.mj_forward(m, d)
        return True

    def release(self) -> None:
        """Open the gripper: the held part, if any, is free again."""
        for so in self._objects.values():
            if so.state == "held":
                self.data.eq_active[so.weld] = 0
                self.model.body_gravcomp[so.body] = 0.0
                so.state = "placed"
                self.part_contacts(so.name)
        self.gripper.open()

    def part_contacts(self, name: str) -> None:
        """A part's contact groups for its state: none while a fastening model holds it (the
        model is the contact: contacts/mount.py), GROUP_HELD in the fingers (not the arm),
        GROUP_PART otherwise."""
        so, m = self._objects[name], self.model
        if any(mt.part == name for mt in self.mounts.active):
            m.geom_contype[so.geoms] = 0
            m.geom_conaffinity[so.geoms] = 0
        elif so.state == "held":
            m.geom_contype[so.geoms] = S.GROUP_HELD
            m.geom_conaffinity[so.geoms] = S.GROUP_STATIC | S.GROUP_PART
        else:
            m.geom_contype[so.geoms] = S.GROUP_PART
            m.geom_conaffinity[so.geoms] = PART_MEETS

    def arm_contacts(self) -> list[tuple[str, str]]:
        """(arm shape, what it touches) for every contact of the links and the gripper now:
        each is unplanned (the held part does not touch the arm, see gripper.py)."""
        m = self.model
        return [(m.geom(a).name, self._what_is(b)) for a, b in self.gripper.contacts(self.data)]

    def _what_is(self, geom: int) -> str:
        """The cell's name of what a geom belongs to (a part, a fixed object, the conveyor...)."""
        m = self.model
        body = int(m.geom_bodyid[geom])
        for so in self._objects.values():
            if so.movable and so.body == body:
                return so.name
        name = m.geom(geom).name or m.body(body).name
        if name.startswith("fixed_"):
            rest = name[len("fixed_"):]
            return next((o for o in sorted(self.cell.objects, key=len, reverse=True)
                         if rest == o or rest.startswith(o + "_")), rest)
        for h in self._holes:
            if name.startswith(f"{h.side}_{h.index}_") or body == h.body:
                return f"{self.cell.sides[h.side].obj} (hole {h.side})"
        return name

    def carry_away(self, obj_name: str) -> None:
        """A part put down on the conveyor leaves the cell (the belt takes it): off-stage again."""
        self._park(self._object(obj_name))

    def held(self) -> str | None:
        return next((o.name for o in self._objects.values() if o.state == "held"), None)

    # ------------------------------------------------------------ sensing
    def _sensor_load(self) -> np.ndarray:
        """The true wrench the plate puts on the FS6-120A now, in {S} about its origin."""
        return -self._fs6_now()

    def contact_load(self) -> np.ndarray:
        """The same load summed by hand: the sensor-mounted parts' weight plus
        every contact force on them (a check on MuJoCo's sensor; slow). Under the fixture only."""
        if self.flange_sensor:
            raise SimError("contact_load sums the contacts on the parts under a fixture sensor; "
                           "this cell's sensor is at the flange")
        m, d = self.model, self.data
        n = d.ncon
        if not n:
            return self._dead_load.copy()
        f_tot = self._sensor_mass * m.opt.gravity
        m_tot = _cross(self._sensor_com - self._T_S[:3, 3], f_tot)
        if self._on_sensor.any():
            con = d.contact
            on = self._on_sensor
            g1, g2 = con.geom1[:n], con.geom2[:n]
            pick = np.flatnonzero(on[g1] != on[g2])
            if len(pick):
                # Elliptic cones: efc_force holds the normal and friction forces
                # in the contact frame (what mj_contactForce would copy out).
                forces = np.zeros((len(pick), 3))
                adr = con.efc_address[pick]
                dim = con.dim[pick]
                for j in range(3):
                    has = dim > j
                    forces[has, j] = d.efc_force[adr[has] + j]
                frames = con.frame[pick].reshape(-1, 3, 3)
                f = np.einsum("kji,kj->ki", frames, forces)          # on geom2, from geom1
                f[on[g1[pick]]] *= -1.0                               # make it: on the block
                r = con.pos[pick] - self._T_S[:3, 3]
                f_tot = f_tot + f.sum(axis=0)
                m_tot = m_tot + _cross(r.T, f.T).sum(axis=1)
        R = self._T_S[:3, :3].T
        return np.concatenate([R @ f_tot, R @ m_tot])

    def sensor_wrench(self, hole_side: str | None = None) -> np.ndarray:
        """The sensor's latest reading (N, N·m): saturated at its range,
        after RB, moments about its CF point, resolved (the FS6-120A: to
        0.1 N / 0.002 N·m), held between readings at the data rate. In {S}
        axes: the wrench the mounted parts exert on the sensor. With a hole
        side, the wrench the part exerts on that hole's part, in its frame {H}
        (the host's rotation, §5.3.1): pressing down reads Fz < 0 at either
        mount (at the flange the sensor reads its opposite).
        `sensor.over_range` tells whether the reading saturated."""
        w = self.sensor.reading()
        if hole_side is None:
            return w
        R = (G.inverse(self.sensor_pose()) @ self.cell.side_in_base(hole_side))[:3, :3].T
        sign = -1.0 if self.flange_sensor else 1.0
        return sign * np.concatenate([R @ w[:3], R @ w[3:]]) + 0.0

    def reset_bias(self) -> None:
        """RB: zero the sensor on its present reading."""
        self.sensor.reset_bias()

    def true_load(self) -> np.ndarray:
        """The exact load on the sensor now (no bias, no resolution), in {S}."""
        return self._sensor_load()

    def contact_force_n(self) -> float:
        """Size of the true total contact force on the sensor-mounted parts now (N); at the
        flange, on the held part (its weight is carried by the servos, as the SIR-1's is)."""
        load = self._sensor_load()
        if self.flange_sensor:
            return float(np.linalg.norm(load[:3]))
        w = self._sensor_mass * self.model.opt.gravity
        return float(np.linalg.norm(self._T_S[:3, :3] @ load[:3] - w))

    def penetration_um(self) -> float:
        """The deepest contact penetration now (µm), over every contact."""
        d = self.data
        if d.ncon == 0:
            return 0.0
        return max(0.0, -float(np.min(d.contact.dist[:d.ncon]))) / MM * 1000.0

    def peg_depth_mm(self, peg: str, hole_side: str) -> float:
        """True depth of a part end below a hole's entrance, along the hole's
        axis (mm, positive into the hole). `peg` is an end side or a part name
        (its first end)."""
        side = self._end_side(peg)
        p = self.side_pose(side)[:, 3]
        T_H = self.cell.side_in_base(hole_side)
        return float(-(G.inverse(T_H) @ p)[2])

    def _end_side(self, peg: str) -> str:
        if peg in self.cell.sides:
            return peg
        o = self.cell.objects.get(peg)
        if o is None:
            raise SimError(f"no part or side named {peg}")
        for s in o.sides.values():
            if s.kind == "end":
                return s.name
        raise SimError(f"{peg} has no end side")

    def warnings(self) -> dict[str, int]:
        """MuJoCo's warning counters that are not zero (should be empty)."""
        out = {}
        for i, w in enumerate(self.data.warning):
            if w.number:
                out[mujoco.mjtWarning(i).name] = int(w.number)
        return out
