"""The task planner (thesis Fig 2.4): each checked task -> robot-level primitives.

One expansion function per verb, named by the verb's record in tal/vocabulary.py. Every expansion follows the same outline:
fetch (REQ/GNT, §6), grasp, transfer, orient and position so that the held
side's frame {P} meets the assembly side's frame {H} (eq. 4.5), mate with the
verb's own force primitive, release, retract. Numbers come from the cell
model — part geometry, friction, the sensor, the cell's [defaults] — and from
the instruction's constraints, never from constants here.

Geometry: side frames have z out of the material. FIT and AGAINST put the
two side frames face to face (T_P^H = a 180° turn about x); COPLANAR makes
them coincide (T_P^H = I, eq. 4.5 literally). The wrist target is
T_W^B = T_H^B · T_P^H · (T_P^W)^-1 (eq. 4.4).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import math

import numpy as np

from runtime import footprint, geometry, jaws, mechanics, plan as P
from runtime.cellmodel import CellModel, Side
from tal.checker import Task, standout_mm
from tal.diagnostics import Diagnostic, Span
from tal.vocabulary import VERBS


class PlanningError(Exception):
    def __init__(self, message: str, at_side: bool = False):
        super().__init__(message)
        self.message = message
        self.at_side = at_side      # the fault is where the part goes (point at the assembly side)


@dataclass
class _World:
    """Where the planner believes each part is (object frame in {B})."""
    poses: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class _Ctx:
    cell: CellModel
    task: Task
    world: _World
    prims: list = field(default_factory=list)
    flipped: bool = False    # FLIP_OVER: after the flip the part is held from its other side
    cache: dict = field(default_factory=dict)   # wrist poses already solved (shared by all tasks)

    # ---- numbers ------------------------------------------------------
    @property
    def d(self):
        return self.cell.defaults

    def param(self, name, default):
        return self.task.params.get(name, default)

    @property
    def speed(self) -> float:
        return self.d.speed_mm_s

    @property
    def mate_speed(self) -> float:
        return self.param("SPEED", self.d.guarded_speed_mm_s)

    @property
    def timeout(self) -> float:
        return self.param("TIMEOUT", self.d.timeout_s)

    @property
    def held(self) -> Side:
        return self.cell.sides[self.task.obj_side]

    @property
    def target(self) -> Side:
        return self.cell.sides[self.task.asm_side]

    @property
    def guarded(self) -> bool:
        return self.task.modifier != "FREE_MOVE"

    def approach_mm(self) -> float:
        o = self.cell.objects[self.task.obj]
        return max(o.height_mm, self.d.approach_mm)

    # ---- frames -------------------------------------------------------
    def target_in_base(self) -> np.ndarray:
        host = self.target.obj
        return self.world.poses[host] @ self.target.pose.matrix()

    def relation_turn(self) -> np.ndarray:
        return np.eye(4) if self.task.relation == "COPLANAR" else geometry.FLIP

    def wrist_at_target(self, lift_mm: float, turn_deg: float = 0.0) -> np.ndarray:
        """Wrist pose with the held side `lift_mm` above the assembly side along its z (negative: below),
        turned `turn_deg` about that z."""
        return (self.target_in_base() @ geometry.translate(0, 0, lift_mm) @ geometry.transform(rotation=geometry.rot_z(turn_deg))
                @ self.relation_turn() @ geometry.inverse(self.T_P_W()))

    def grasp(self) -> np.ndarray:
        g = self.cell.objects[self.task.obj].grasp.matrix()
        # the flip station turns the part 180° about its own x axis under the gripper
        return geometry.FLIP @ g if self.flipped else g

    def T_P_W(self) -> np.ndarray:
        """The held side's frame {P} in the wrist frame (the thesis's T_P^W)."""
        return self.cell.tool.matrix() @ geometry.inverse(self.grasp()) @ self.held.pose.matrix()

    def wrist_at_object(self, obj_pose: np.ndarray, lift_mm: float) -> np.ndarray:
        """Wrist pose that grasps a part whose object frame is at obj_pose, raised by lift_mm along -approach."""
        grasp_b = obj_pose @ self.grasp()
        return grasp_b @ geometry.translate(0, 0, -lift_mm) @ geometry.inverse(self.cell.tool.matrix())

    def axis_out(self) -> tuple[float, float, float]:
        """Unit vector out of the assembly side, in {B}."""
        z = self.target_in_base()[:3, 2]
        return float(z[0]), float(z[1]), float(z[2])

    def axis_in(self):
        return tuple(-v for v in self.axis_out())

    # ---- primitive helpers -------------------------------------------
    def emit(self, prim_cls, **kw):
        self.prims.append(prim_cls(line=self.task.line, **kw))

    def move_to_target(self, lift_mm: float, why: str):
        """Free motion with the held side lift_mm above the assembly side."""
        key = ("T", self.target.name, self.held.name, self.task.relation, self.flipped, lift_mm,
               self.world.poses[self.target.obj].tobytes())
        if key not in self.cache:
            self.cache[key] = P.pose_of(self.wrist_at_target(lift_mm))
        self._move(self.cache[key], why, "")

    def move_to_object(self, obj_pose: np.ndarray, lift_mm: float, why: str, grant: str = ""):
        """Free motion to grasp (lift_mm = 0) or hover over a part whose frame is at obj_pose."""
        key = ("O", self.task.obj, self.flipped, lift_mm, obj_pose.tobytes())
        if key not in self.cache:
            self.cache[key] = P.pose_of(self.wrist_at_object(obj_pose, lift_mm))
        self._move(self.cache[key], why, grant)

    def _move(self, pose, why: str, grant: str):
        self.emit(P.MoveFree, pose=pose, speed_mm_s=self.speed, grant=grant, why=why)

    def width(self) -> float:
        return jaws.jaw_width_mm(self.cell.objects[self.task.obj])     # across the jaws (gripper y)


# ------------------------------------------------------------- the phases

def fetch(c: _Ctx):
    """Object presentation, tracking and grasping (Fig 2.4 steps 1–2)."""
    obj = c.task.obj
    # the conveyor presents a part at its nominal pose, also one that came back to it
    nominal = c.cell.object_in_base(obj)
    up = c.approach_mm()
    c.emit(P.Request, obj=obj)
    c.move_to_object(nominal, up, "approach", grant=obj)
    c.move_to_object(nominal, 0.0, "grasp", grant=obj)
    c.emit(P.Grasp, obj=obj, width_mm=c.width())
    c.move_to_object(nominal, up, "lift", grant=obj)


def pick_assembled(c: _Ctx):
    """Grasp a part that sits in the assembly (removals)."""
    obj = c.task.obj
    pose = c.world.poses[obj]
    up = c.approach_mm()
    c.move_to_object(pose, up, "approach")
    c.move_to_object(pose, 0.0, "grasp")
    c.emit(P.Grasp, obj=obj, width_mm=c.width())


def position(c: _Ctx) -> float:
    """Orient and position {P} over {H} (Fig 2.4 step 3); returns the approach distance."""
    up = c.approach_mm()
    c.move_to_target(up, "transfer")
    return up


def contact(c: _Ctx, up: float, stop_force: float):
    """Bring {P} onto {H}: guarded unless FREE_MOVE.

    Free motion brings {P} to POSITION_MARGINS contact margins above {H}
    (the location and grasp uncertainty); only that last stretch, and one
    margin beyond, is guarded at the slow mating speed.
    """
    if c.guarded:
        margin = _contact_margin(c)
        c.move_to_target(POSITION_MARGINS * margin, "position")
        c.emit(P.MoveGuarded, direction=c.axis_in(), distance_mm=(POSITION_MARGINS + 1) * margin,
               speed_mm_s=c.mate_speed, stop_force_n=stop_force, contact=True, why="contact")
    else:
        c.move_to_target(0.0, "position")


# Free motion stops this many contact margins short of the contact (the grasp
# adds its own error along the approach), the guarded move covers the rest.
POSITION_MARGINS = 3

# A guarded move may run this far past the nominal contact before it reports
# a miss (at least; more where the vision's noise is larger).
MIN_OVERTRAVEL_MM = 1.0


def _contact_margin(c: _Ctx) -> float:
    o = c.cell.objects[c.task.obj]
    return max(o.location.noise_mm, c.cell.objects[c.target.obj].location.noise_mm, MIN_OVERTRAVEL_MM)


def release_and_retract(c: _Ctx, up: float):
    c.emit(P.Release, obj=c.task.obj, width_mm=c.width())
    c.emit(P.Mated, obj=c.task.obj, side=c.task.obj_side, relation=c.task.relation, asm_side=c.task.asm_side)
    c.move_to_target(up, "retract")


def settle(c: _Ctx, depth_mm: float):
    """Record where the part now is, for later tasks."""
    obj_side = c.held.pose.matrix()
    c.world.poses[c.task.obj] = (c.target_in_base() @ geometry.translate(0, 0, -depth_mm) @ c.relation_turn()
                                 @ geometry.inverse(obj_side))


def _conveyor_put_pose(c: _Ctx) -> np.ndarray:
    o = c.cell.objects[c.task.obj]
    return c.cell.T_C_B.matrix() @ geometry.translate(0, 0, o.height_mm / 2.0)


def insertion_depth(c: _Ctx) -> float:
    held, target = c.held, c.target
    hole = target if target.kind == "hole" else held
    stand = standout_mm(c.cell, held) if held.kind == "end" else hole.depth_mm
    return float(c.param("DEPTH", min(hole.depth_mm, c.d.max_depth_mm, stand)))


def peg_and_hole(c: _Ctx) -> tuple[Side, Side]:
    return (c.held, c.target) if c.held.kind == "end" else (c.target, c.held)


def friction(c: _Ctx) -> float:
    # the larger μ of the two parts: the conservative one for wedging and jamming
    return max(c.cell.objects[c.task.obj].friction, c.cell.objects[c.target.obj].friction)


# ------------------------------------------------------------- the verbs

def _fetch_and_mate(c: _Ctx, depth: float, contact_force: float, mate):
    """The outline every fitting verb shares (Fig 2.4): fetch, position, guarded contact,
    the verb's own mating primitives (`mate()`), release, retract."""
    fetch(c)
    up = position(c)
    contact(c, up, contact_force)
    mate()
    release_and_retract(c, up)
    settle(c, depth)


def _insert(c: _Ctx, pins: int):
    peg, hole = peg_and_hole(c)
    depth = insertion_depth(c)
    # FORCETHR is the threshold as written; the default is per pin
    fz1 = float(c.param("FORCETHR", c.d.insertion_force_n * pins))
    th = mechanics.insertion_thresholds(hole.diameter_mm, peg.diameter_mm, friction(c), fz1,
                                        c.d.angular_error_deg, depth)
    _fetch_and_mate(c, depth, th.fz_th1_n, lambda: c.emit(
        P.Insert, obj=c.task.obj, peg_side=c.held.name, hole_side=c.target.name, depth_mm=depth,
        speed_mm_s=c.mate_speed, fz_th1_n=th.fz_th1_n, fz_th2_n=th.fz_th2_n, fx_th_n=th.fx_th_n, fy_th_n=th.fy_th_n,
        mx_th_nm=th.mx_th_nm, my_th_nm=th.my_th_nm, max_rep=int(c.param("MAXREP", c.d.max_rep)),
        timeout_s=c.timeout, force_limit_n=c.d.force_limit_n, torque_limit_nm=c.d.torque_limit_nm,
        strategy=str(c.param("STRATEGY", "AUTO")).lower(), pins=pins,
        peg_d_mm=peg.diameter_mm, hole_d_mm=hole.diameter_mm, chamfer_mm=hole.chamfer_mm,
        moment_stop_nm=float(c.param("TORQTHR", 0.0))))
    settle(c, resting_depth(c, depth))


def resting_depth(c: _Ctx, depth: float) -> float:
    """Where an inserted part ends up once let go: in a clearance fit whose hole points up it
    slides down to the hole's floor (the simulator's peg does; later tasks find it there)."""
    held, target = c.held, c.target
    if held.kind != "end" or target.kind != "hole" or float(np.dot(c.axis_out(), (0.0, 0.0, 1.0))) < 0.7:
        return depth
    return max(depth, target.depth_mm)


def simp_peg_in_hole(c: _Ctx):
    _insert(c, 1)


def mult_peg_in_hole(c: _Ctx):
    _insert(c, c.held.count)


def _press(c: _Ctx, depth: float, force: float, why: str):
    c.emit(P.Press, direction=c.axis_in(), distance_mm=depth, force_n=force, speed_mm_s=c.mate_speed,
           timeout_s=c.timeout, why=why)


def push_twist(c: _Ctx):
    depth = insertion_depth(c)
    push = float(c.param("FORCETHR", c.d.insertion_force_n))
    angle = float(c.param("ANGLE", c.target.twist_deg or c.held.twist_deg))

    def mate():
        _press(c, depth, push, "seat")
        c.emit(P.Twist, obj=c.task.obj, angle_deg=angle, push_force_n=push,
               torque_limit_nm=float(c.param("TORQTHR", c.d.torque_limit_nm)), timeout_s=c.timeout)
    _fetch_and_mate(c, depth, push, mate)


def peg_retain(c: _Ctx):
    depth = float(c.param("DEPTH", (c.held if c.held.kind == "hole" else c.target).depth_mm))
    force = float(c.param("FORCETHR", c.d.press_force_n))
    _fetch_and_mate(c, depth, c.d.contact_force_n, lambda: _press(c, depth, force, "retain"))


def screw(c: _Ctx):
    depth = insertion_depth(c)
    pitch = c.target.thread_pitch_mm
    push = float(c.param("FORCETHR", c.d.contact_force_n))
    torque = float(c.param("TORQTHR", c.d.screw_torque_nm))

    def mate():
        strokes = screw_strokes(c, depth / pitch + SCREW_SPARE_TURNS)
        for k, (back, turn) in enumerate(strokes):
            if k:      # release, turn back with the gripper open, regrasp where the part now is
                c.emit(P.Release, obj=c.task.obj, width_mm=c.width())
                advance = pitch * sum(t for _, t in strokes[:k]) / 360.0
                for via in turn_back_vias(c, strokes[k - 1][0] - strokes[k - 1][1], back):
                    c.emit(P.MoveFree, pose=P.pose_of(c.wrist_at_target(-advance, turn_deg=via)),
                           speed_mm_s=c.speed, why="turn_back")
                c.emit(P.Grasp, obj=c.task.obj, width_mm=c.width())
            c.emit(P.Screw, obj=c.task.obj, hole_side=c.target.name, turns=turn / 360.0, pitch_mm=pitch,
                   torque_nm=torque, push_force_n=push, timeout_s=c.timeout, depth_mm=depth,
                   stroke=k + 1, strokes=len(strokes))
    _fetch_and_mate(c, depth, push, mate)


# Beyond depth / pitch: the thread catches within the first turn, and the head turns on past
# seating until the torque (the clamp angle, a fraction of a turn at the cell's torques).
SCREW_SPARE_TURNS = 1.0
ROLL_MARGIN_DEG = 5.0        # strokes stop this short of the last joint's range


def screw_strokes(c: _Ctx, turns: float) -> list[tuple[float, float]]:
    """(turn back, turn) in degrees for each wrist-roll stroke of a run-down of `turns`.

    The cell's robot turns the part with its last joint: the first stroke turns from the
    position pose's roll to the end of that joint's range (less a margin); each next one turns
    back first with the gripper open (`turn back`: the roll about the side's axis, loosening
    sense, from the planned orientation) to the other end, and turns through the whole range."""
    robot = c.cell.robot
    pose = c.wrist_at_target(0.0)
    q = np.asarray(robot.nearest(pose, robot.home_joints_deg).joints_deg, dtype=float)
    lo, hi = robot.joint_limits_deg[-1]
    q1 = q.copy()
    q1[-1] += 1.0
    turned = robot.forward(q1)[:3, :3] @ robot.forward(q)[:3, :3].T
    spin = np.array([turned[2, 1] - turned[1, 2], turned[0, 2] - turned[2, 0], turned[1, 0] - turned[0, 1]])
    sense = 1.0 if float(spin @ np.asarray(c.axis_in())) > 0 else -1.0   # + the joint tightens (about the axis in)
    tighten = (hi - q[-1] if sense > 0 else q[-1] - lo) - ROLL_MARGIN_DEG
    loosen = (q[-1] - lo if sense > 0 else hi - q[-1]) - ROLL_MARGIN_DEG
    if tighten + loosen <= 0:
        raise PlanningError(f"the {robot.name}'s last joint has no room to turn {c.task.obj} at {c.target.name}")
    left = turns * 360.0
    out = [(0.0, min(max(tighten, 0.0), left))]
    left -= out[0][1]
    while left > 1e-6:
        out.append((loosen, min(tighten + loosen, left)))
        left -= out[-1][1]
    return [s for s in out if s[1] > 0]


TURN_BACK_VIA_DEG = 90.0     # a turn back's waypoints on a roll of more than a turn: well under 180°


def turn_back_vias(c: _Ctx, start_deg: float, back_deg: float) -> list[float]:
    """The rolls (as wrist_at_target's turn_deg) a turn back passes from `start_deg` to `back_deg`.

    A pose names its roll modulo 360°: where the last joint covers more than a turn (the UR5e's
    ±360°) a pose has two roll solutions, and the cell goes to the nearer one, so a turn back of
    more than half a turn would stop short (and the next stroke run the joint into its limit).
    There it goes by waypoints under half a turn apart; a roll of a turn or less has one
    solution a pose, and goes straight."""
    lo, hi = c.cell.robot.joint_limits_deg[-1]
    if hi - lo <= 360.0:
        return [back_deg]
    n = max(1, math.ceil(abs(back_deg - start_deg) / TURN_BACK_VIA_DEG))
    return [start_deg + (back_deg - start_deg) * (j + 1) / n for j in range(n)]


def force_fit(c: _Ctx):
    depth = insertion_depth(c)
    force = float(c.param("FORCETHR", c.d.press_force_n))
    _fetch_and_mate(c, depth, c.d.contact_force_n, lambda: _press(c, depth, force, "press_fit"))


def rmv_loc_pin(c: _Ctx):
    pick_assembled(c)
    pull_out(c, _engaged_mm(c))
    take_away(c, c.approach_mm())


def pull_out(c: _Ctx, engaged: float):
    """Free the part from its side: a force-limited PULL while it is engaged (GUARDED), then lift it clear."""
    pose = c.world.poses[c.task.obj]
    if c.guarded:
        c.emit(P.Pull, obj=c.task.obj, direction=c.axis_out(), distance_mm=engaged + _contact_margin(c),
               force_limit_n=float(c.param("FORCETHR", c.d.force_limit_n)), speed_mm_s=c.mate_speed,
               timeout_s=c.timeout)
    c.move_to_object(pose, engaged + c.approach_mm(), "lift")


def _engaged_mm(c: _Ctx) -> float:
    """How deep the part sits in its side now (from the planner's world)."""
    side_b = c.world.poses[c.task.obj] @ c.held.pose.matrix()
    return max(0.0, float(-(geometry.inverse(c.target_in_base()) @ side_b)[2, 3]))


def take_away(c: _Ctx, up: float):
    put = _conveyor_put_pose(c)
    c.move_to_object(put, up, "away")
    c.move_to_object(put, 0.0, "put_down")
    c.emit(P.Release, obj=c.task.obj, width_mm=c.width())
    c.emit(P.Mated, obj=c.task.obj, side=c.task.obj_side, relation=c.task.relation, asm_side=c.task.asm_side,
           removed=True)
    c.move_to_object(put, up, "retract")
    c.world.poses[c.task.obj] = put


def _place(c: _Ctx, hold_force: float | None = None, dwell: tuple[float, str] | None = None, flip: bool = False):
    fetch(c)
    if flip:
        c.emit(P.Flip, obj=c.task.obj)
        c.flipped = True
    up = position(c)
    contact(c, up, c.param("FORCETHR", c.d.contact_force_n) if hold_force is None else c.d.contact_force_n)
    if hold_force is not None:
        # past contact the force builds through the arm's compliance, besides the parts' location noise
        c.emit(P.Press, direction=c.axis_in(), distance_mm=_contact_margin(c) + c.d.hold_travel_mm, force_n=hold_force,
               speed_mm_s=c.mate_speed, timeout_s=c.timeout, why="hold")
    if dwell is not None:
        c.emit(P.Dwell, seconds=dwell[0], action=dwell[1])
    release_and_retract(c, up)
    settle(c, 0.0)


def flip_over(c: _Ctx):
    # After the flip station the part is held from its other side: turn the grasp about the part's x axis.
    _place(c, flip=True)


def prov_temp_sup(c: _Ctx):
    _place(c)


def crip_sht(c: _Ctx):
    _place(c, hold_force=float(c.param("FORCETHR", c.d.press_force_n)),
           dwell=(float(c.param("DWELL", c.d.crimp_time_s)), "crimp"))


def weld_sold(c: _Ctx):
    _place(c, hold_force=float(c.param("FORCETHR", c.d.contact_force_n)),
           dwell=(float(c.param("DWELL", c.d.weld_time_s)), "weld"))


def rmv_temp_sup(c: _Ctx):
    pick_assembled(c)
    pull_out(c, 0.0)
    take_away(c, c.approach_mm())


CLEARANCE_TOL_MM = 0.05     # parts may touch (a sheet resting on a support), not interpenetrate


def initial_world(cell: CellModel) -> _World:
    w = _World()
    for name in cell.objects:
        w.poses[name] = cell.object_in_base(name)
    return w


class Planner:
    """Plans tasks in order, keeping where the parts are between calls (the REPL plans one at a time)."""

    def __init__(self, cell: CellModel):
        self.cell = cell
        self.world = initial_world(cell)
        # the parts standing in the cell now (not on the conveyor, not carried away)
        self.placed = {n for n, o in cell.objects.items() if o.location.kind in ("fixed", "assembled")}
        self._overlaps: dict = {}
        self._poses: dict = {}
        # An expansion depends only on the task (less its line) and where its two parts are, so a
        # task that comes again in the same situation is expanded once (long programs repeat a lot).
        self._memo: dict = {}

    def plan(self, t: Task) -> P.Step:
        """The step of one task; raises PlanningError. The world moves on only when it succeeds."""
        cell, world = self.cell, self.world
        host = cell.sides[t.asm_side].obj
        key = (t.verb, t.obj, t.obj_side, t.relation, t.asm_side, t.modifier, tuple(sorted(t.params.items())),
               world.poses[t.obj].tobytes(), world.poses[host].tobytes())
        hit = self._memo.get(key)
        if hit is None:
            before = world.poses[t.obj]
            ctx = _Ctx(cell, t, world, cache=self._poses)
            try:
                VERBS[t.verb].expand(ctx)     # the verb's expansion, named by its record
            except PlanningError:
                world.poses[t.obj] = before
                raise
            hit = self._memo[key] = (tuple(ctx.prims), world.poses[t.obj])
            prims = hit[0]
        else:
            prims = tuple(_relined(p, t.line) for p in hit[0])
            world.poses[t.obj] = hit[1]
        if VERBS[t.verb].removes:
            self.placed.discard(t.obj)
        else:
            self._clearance(t, host)
            self.placed.add(t.obj)
        return P.Step(t.line, t.source, prims, int(t.params.get("MAXTRY", 0)), t.depends_on)

    def _clearance(self, t: Task, host: str):
        """The part where the task leaves it must not overlap any other part standing in the cell."""
        cell, poses = self.cell, self.world.poses
        me = cell.objects[t.obj]
        for other in sorted(self.placed - {t.obj, host}):
            # parts already nested in one another (a pin in its hole) are not compared again
            if cell.objects[other].location.kind == "assembled" and cell.sides[cell.objects[other].location.assembled_in].obj == t.obj:
                continue
            key = (t.obj, other, poses[t.obj].tobytes(), poses[other].tobytes())
            depth = self._overlaps.get(key)
            if depth is None:
                depth = self._overlaps[key] = footprint.overlap_mm(me, poses[t.obj], cell.objects[other], poses[other])
            if depth > CLEARANCE_TOL_MM:
                raise PlanningError(f"{t.obj} at {t.asm_side} would overlap {other} by {depth:.1f} mm", at_side=True)


def plan_tasks(cell: CellModel, tasks: list[Task], cell_path: str,
               settled: dict[int, np.ndarray] | None = None) -> tuple[P.Plan, list[Diagnostic]]:
    """The plan of the tasks. `settled`, when given, gets each planned line's part pose where
    the planner leaves it (an inserted peg slid to its hole's floor), for the path check."""
    planner = Planner(cell)
    steps, diags = [], []
    for t in tasks:
        try:
            steps.append(planner.plan(t))
            if settled is not None:
                settled[t.line] = planner.world.poses[t.obj].copy()
        except PlanningError as exc:
            diags.append(planning_diagnostic(exc, t))
    return P.Plan(cell.name, cell_path, tuple(steps)), diags


def planning_diagnostic(exc: PlanningError, t: Task) -> Diagnostic:
    span = (t.asm_span if exc.at_side else t.span) or Span.point(t.line, 1)
    return Diagnostic(exc.message, span,
                      "choose another side, or take the other part away first" if exc.at_side else None)


def _relined(p: P.Primitive, line: int) -> P.Primitive:
    return P.same_on_line(p, line)

