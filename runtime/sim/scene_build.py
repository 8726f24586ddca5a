"""Building the simulated cell's MuJoCo scene (mujoco.MjSpec) from the cell model.

SceneBuilder(cell, arm, ...) adds to one MjSpec, in this order: the physics options, the
robot (runtime/sim/sim_arm.py), a flange sensor when the cell mounts one there, the passive
compliance and the gripper (compliance.py), the floor, the fixed objects with their holes
cut as rings of facets (hole.py) and the FS6-120A under them, the conveyor, the movable
parts (off-stage, each with its grasp weld) and the fastening contact models
(contacts/mount.py); then compiles it and resolves every name the simulation needs
to MuJoCo ids and arrays (joints, hole tables, the probe table, the sensor's span and
dead load). runtime/sim/cell.py's SimCell takes the result over and steps and senses it;
nothing here runs after the build.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from runtime import geometry as G
from runtime.cellmodel import Obj
from runtime.sim import compliance as compliance_mod
from runtime.sim import hole as hole_mod
from runtime.sim import pin_pattern
from runtime.sim import settings as S
from runtime.sim.contacts.mount import Mounts
from runtime.sim.contacts.scene import quat as _quat, to_m as _to_m
from runtime.sim.tiling import tile_rectangle

MM = 1e-3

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


def _pose_kw(t_m: np.ndarray) -> dict:
    return {"pos": list(t_m[:3, 3]), "quat": list(_quat(t_m[:3, :3]))}


def parking(k: int) -> list[float]:
    """Where the k-th movable part waits off-stage (m)."""
    x, y, z = PARKING_XYZ_M
    return [x + 0.3 * k, y, z]


class SceneBuilder:
    """The MjSpec and compiled model of a cell, and the ids SimCell steps and senses with.

    `arm` is runtime.sim.sim_arm's arm for the cell's robot; `holes` the hole sides to cut
    (None: all), `objects` the movable parts to include (None: all); see SimCell.from_cell."""

    def __init__(self, cell, arm, objects, holes, hole_facets: int, rcc=None):
        self.cell = cell
        self.flange_sensor = cell.sensor.on_flange
        self._cut = None if holes is None else set(holes)
        if self._cut is not None:
            bad = [h for h in self._cut if h not in cell.sides or cell.sides[h].kind != "hole"]
            if bad:
                raise SimError(f"no hole side named {', '.join(sorted(bad))} in the cell")
        spec = mujoco.MjSpec()
        spec.modelname = f"tal_{cell.name}"
        self._options(spec)
        self._arm = arm.build(spec, cell.tool.xyz_mm)
        # the body the gripper and the grasp weld hang from: the flange, or the sensor's tool side
        self._grip_body_name = self._build_flange_sensor(spec) if self.flange_sensor else self._arm.flange_body
        arm.add_gripper(spec.body(self._grip_body_name), cell.tool.xyz_mm)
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
        # fastening contacts, hung from what the fixed parts stand on: the FS6-120A's plate, or the
        # world (the table) when the sensor rides on the flange
        host, T_host = ("world", np.eye(4)) if self.flange_sensor else ("fs6_plate", cell.T_S_B.matrix())
        self.mounts = Mounts(spec, cell, host, T_host, [o.name for o in movable])
        self.spec = spec
        self.model = spec.compile()
        self._resolve(hole_specs)

    def _resolve(self, hole_specs) -> None:
        """Names to ids, and the arrays the step loop and the sensor use."""
        m, cell = self.model, self.cell
        self._jnt_qpos = np.array([m.joint(j).qposadr[0] for j in self._arm.joints])
        self._jnt_dof = np.array([m.joint(j).dofadr[0] for j in self._arm.joints])
        self._wrist_body = m.body(self._arm.flange_body).id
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
        self._sensor_mass = sum(cell.objects[n].mass_kg for n in self._sensor_parts)
        self._sensor_com = self._sensor_com_world()
        self._T_S = _to_m(cell.T_S_B.matrix())
        self._probes = self._probe_table()
        f_dead = self._sensor_mass * m.opt.gravity           # the fixture's own weight
        m_dead = np.cross(self._sensor_com - self._T_S[:3, 3], f_dead)
        self._dead_load = np.concatenate([self._T_S[:3, :3].T @ f_dead, self._T_S[:3, :3].T @ m_dead])

    # -- options and contact parameters -------------------------------------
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
        body = spec.worldbody.add_body(name=f"part_{o.name}", pos=parking(k))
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
