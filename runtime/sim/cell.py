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

import mujoco
import numpy as np

from runtime import geometry as G
from runtime.geometry import Frame
from runtime.robots.base import Robot
from runtime.sim import gripper as gripper_mod
from runtime.sim import compliance as compliance_mod
from runtime.sim import contact_filter
from runtime.sim import hole as hole_mod
from runtime.sim import settings as S
from runtime.sim import sim_arm
from runtime.sim.fs6 import sensor_for
from runtime.sim.contacts.scene import quat as _quat, to_m as _to_m   # (imported from here by others too)
from runtime.sim.scene_build import (CONVEYOR, MM, PART_MEETS, SceneBuilder, SimError,  # noqa: F401 (re-exported)
                                     SimHole, SimObject, parking)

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
        scene = SceneBuilder(cell, self.arm, objects, holes, hole_facets, rcc)   # scene_build.py
        self.spec, self.model, self.mounts = scene.spec, scene.model, scene.mounts
        self._cut, self._arm, self._compliance = scene._cut, scene._arm, scene._compliance
        self._grip_body_name = scene._grip_body_name
        self._objects, self._holes, self._sensor_parts = scene._objects, scene._holes, scene._sensor_parts
        self._jnt_qpos, self._jnt_dof, self._wrist_body = scene._jnt_qpos, scene._jnt_dof, scene._wrist_body
        self._hole_arrays, self._probes = scene._hole_arrays, scene._probes
        self._part_names, self._part_bodies, self._part_radius = scene._part_names, scene._part_bodies, scene._part_radius
        self._part_placed, self._probe_part = scene._part_placed, scene._probe_part
        # per hole, in {H} (m): how far off the axis and how far above and below the bore a
        # probe may be to turn the rings, and how deep its end is down the bore past the chamfer
        self._hole_limits = [(h.geometry.outer + 0.02, -h.geometry.depth - 0.05, -h.geometry.chamfer - 0.5 * MM)
                             for h in self._holes]
        # _turn_holes' sieve: each hole's origin and axis (world, m), the usable lateral distance
        # squared and the lowest usable z (m), both widened by far more than rounding
        self._hole_sieve = [(tuple(h.T[:3, 3].tolist()), tuple(h.T[:3, 2].tolist()),
                             (lat * lat * (1 + 1e-6) + 1e-12, below - 1e-9), cull)
                            for h, (lat, below, _), cull in zip(self._holes, self._hole_limits,
                                                                self._hole_arrays["cull"].tolist())]
        # _turn_holes' rows of each hole (origin, rotation, base quaternion: views, as ever) and buffers
        self._hole_rows = [(self._hole_arrays["o"][k], self._hole_arrays["R"][k], self._hole_arrays["q"][k])
                           for k in range(len(self._holes))]
        self._turn_buf = np.zeros(4)
        self._body_quat, self._geom_contype = self.model.body_quat, self.model.geom_contype
        self._placed_changed()
        self._on_sensor, self._fs6_span, self._dead_load = scene._on_sensor, scene._fs6_span, scene._dead_load
        self._sensor_mass, self._sensor_com, self._T_S = scene._sensor_mass, scene._sensor_com, scene._T_S
        self.data = mujoco.MjData(self.model)
        contact_filter.install()            # the same contacts, fewer narrowphase calls (contact_filter.py)
        # the force and torque sensors' slots in sensordata (a view: MjData keeps its buffers)
        self._fs6_view = self.data.sensordata[self._fs6_span[0]:self._fs6_span[1]]
        self.gripper = gripper_mod.Gripper.of(self.model, cell)
        self.compliance = compliance_mod.ComplianceState(self.model, self._compliance)
        self._acc = np.zeros(6)
        self._nacc = 0
        self.sensor = sensor_for(cell.sensor, sensor_noise_counts, self.rng)
        self.mounts.bind(self)
        self.reset()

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
        d.qpos[adr:adr + 3] = parking(so.park_index)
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
        load, acc, step = self._fs6_view, self._acc, mujoco.mj_step
        due = self.sensor.next_sample_s - 1e-12
        mounts = self.mounts
        if mounts.active:
            for _ in range(int(n)):
                if mounts.active:
                    mounts.before_step(m, d)
                step(m, d)
                acc += load
                self._nacc += 1
                if d.time >= due:
                    self._events()
                    due = self.sensor.next_sample_s - 1e-12
        else:                   # no fastening model: nothing but _events can engage one
            nacc = self._nacc
            for _ in range(int(n)):
                step(m, d)
                acc += load
                nacc += 1
                if d.time >= due:
                    self._nacc = nacc
                    self._events()
                    nacc = self._nacc
                    due = self.sensor.next_sample_s - 1e-12
            self._nacc = nacc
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
        then, and it is two thirds of the hole's facets.

        It runs at every sensor period, so the tables that change only when a part
        is placed or parked are kept by _placed_changed, and the arithmetic on the
        probes is numpy's on the same arrays as ever (the turn must not change by a
        bit: a trial is a pure function of its seed)."""
        if not self._holes:
            return
        d = self.data
        hp = self._hole_arrays
        bodies, local3, part_bodies, radius, radius_l, bodies_l, part_bodies_l = self._live
        pts = None
        if bodies_l:
            R = d.xmat[bodies].reshape(-1, 3, 3)
            pts = d.xpos[bodies] + (R @ local3)[:, :, 0]
        centres = None                      # the placed parts' centres, taken when a test needs them
        # Which holes to look at: those with their mouth off (it may come back on), and those with a
        # placed part anywhere near (the cull: |centre - origin| < cull + radius, in plain floats, the
        # same sums as np.linalg.norm's) and a probe that may be usable. A hole with its mouth on and
        # no usable probe is left as it is by the exact test below, so skipping it changes nothing;
        # the sieve has a margin far beyond rounding.
        mouth = hp["mouth_on"]
        todo = []
        cs: list | None = None
        probes: list = []
        for k, ((ox, oy, oz), (ax, ay, az), (lat2, below), cull) in enumerate(self._hole_sieve):
            if not mouth[k]:
                todo.append(k)
                continue
            if pts is None:
                continue
            if cs is None:
                centres = d.xpos[part_bodies]
                cs, probes = centres.tolist(), pts.tolist()
            for (cx, cy, cz), r in zip(cs, radius_l):
                dx, dy, dz = cx - ox, cy - oy, cz - oz
                if math.sqrt(dx * dx + dy * dy + dz * dz) < cull + r:
                    break
            else:
                continue                                   # no placed part near
            for px, py, pz in probes:
                dx, dy, dz = px - ox, py - oy, pz - oz
                z = dx * ax + dy * ay + dz * az
                if below < z < 0.05 + 1e-9 and dx * dx + dy * dy + dz * dz - z * z < lat2:
                    todo.append(k)
                    break
        for k in todo:
            h = self._holes[k]
            limits = self._hole_limits[k]
            o_k, R_k, q_k = self._hole_rows[k]
            mouth_on = True
            if pts is not None:
                rel = (pts - o_k) @ R_k                                    # probes in {H}
                lateral = np.hypot(rel[:, 0], rel[:, 1])
                lat, z = lateral.tolist(), rel[:, 2].tolist()
                # the usable ends; of those, the one at or nearest the entrance (not the far end of the same part)
                best, i = None, -1
                for j in range(len(lat)):
                    if lat[j] < limits[0] and z[j] < 0.05 and z[j] > limits[1]:
                        score = lat[j] + max(z[j], 0.0)
                        if best is None or score < best:
                            best, i = score, j
                if i >= 0:
                    if lat[i] > 1e-9:
                        hole_mod.turn_to(self._body_quat[h.body], q_k, rel[i, 0], rel[i, 1], self._turn_buf)
                    if z[i] < limits[2]:
                        # the end is down the bore; is any other part about the mouth?
                        # a part a fastening model holds has no contacts of its own: it is never about the mouth
                        quiet = self._coupled_bodies() if self.mounts.active else []
                        if any(b != bodies_l[i] and b not in quiet for b in part_bodies_l):
                            others = part_bodies != bodies[i]
                            if quiet:
                                others &= np.array([b not in quiet for b in part_bodies_l], bool)
                            centres = d.xpos[part_bodies] if centres is None else centres
                            crel = (centres - hp["o"][k]) @ hp["R"][k]
                            about = (np.hypot(crel[:, 0], crel[:, 1]) < h.geometry.outer + radius) \
                                & (crel[:, 2] > -h.geometry.depth - radius) & (crel[:, 2] < radius) & others
                            mouth_on = bool(about.any())
                        else:
                            mouth_on = False
            if mouth_on != h.mouth_on:
                self._geom_contype[h.mouth] = S.GROUP_STATIC if mouth_on else 0
                h.mouth_on = mouth_on
                hp["mouth_on"][k] = mouth_on

    def _coupled_bodies(self) -> list[int]:
        """The bodies of the parts a fastening model holds now: their own contacts are off (the model is
        the contact, contacts/mount.py), so they cannot touch a hole's mouth."""
        return [self._objects[mt.part].body for mt in self.mounts.active]

    def _placed_changed(self) -> None:
        """Keep the table of parts that take part in contacts (not parked) current, and
        what _turn_holes takes from it: the placed parts' probes (bodies, centres in the
        body), their bodies and bounding radii."""
        self._part_placed = placed = np.array([self._objects[n].state != "parked" for n in self._part_names], bool)
        bodies, local = self._probes
        keep = placed[self._probe_part] if len(bodies) else np.zeros(0, bool)
        radius = self._part_radius[placed]
        bodies, part_bodies = bodies[keep], self._part_bodies[placed]
        self._live = (bodies, local[keep][:, :, None], part_bodies, radius, radius.tolist(),
                      bodies.tolist(), part_bodies.tolist())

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
    def sim_object(self, name: str) -> SimObject:
        """A part's MuJoCo body, geoms and state (placed, held, parked ...): for tests and tools."""
        return self._object(name)

    def place(self, so: SimObject, T_m: np.ndarray) -> None:
        """Put a free part at this pose (4x4, metres, world), at rest: for scenes set up by hand."""
        self._place(so, T_m)

    # the model's own slots and frames, for tests and tools that pose or probe the model by hand
    def arm_qpos_slots(self) -> np.ndarray:
        """The arm joints' indices in MjData.qpos, in joint order."""
        return self._jnt_qpos.copy()

    def flange_body(self) -> int:
        """The MuJoCo body of the flange (hand_pose's frame)."""
        return int(self._wrist_body)

    def hole_frame_m(self, side: str, index: int = 0) -> np.ndarray:
        """A simulated hole's frame {H} in the world (4×4, m): what its rings are built in."""
        h = next((h for h in self._holes if h.side == side and h.index == index), None)
        if h is None:
            raise SimError(f"no hole {side} (index {index}) in the simulated cell")
        return h.T.copy()

    def dead_load(self) -> np.ndarray:
        """The sensor-mounted parts' own weight as the sensor bears it, in {S}: true_load with nothing touching."""
        return self._dead_load.copy()

    def turn_holes(self) -> None:
        """Turn the holes' rings to the parts now (as each sensor period does): after a hand-made scene."""
        self._turn_holes()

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
        m_tot = np.cross(self._sensor_com - self._T_S[:3, 3], f_tot)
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
                m_tot = m_tot + np.cross(r, f).sum(axis=0)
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
