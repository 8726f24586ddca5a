"""SCREW: a threaded pair as a helical coupling with load-dependent friction.

Physics
-------
The bolt has a slide s (advance into the hole) and a hinge θ (tightening
rotation) in the hole's frame. A fixed tendon ``s − u − P·θ/2π`` held at its
value by a tendon equality is the thread (DESIGN.md: a joint equality between
a hinge and a slide gives way under load; the tendon equality stays within
0.04 mm). ``u`` is the slide of the clamped joint behind the thread: it rests
on a stop while the bolt runs down and stretches against the joint's
stiffness k once the head seats, so the clamp force is F = k·|u| = k·P·Δθ/2π
with Δθ the angle turned past seating (the clamp-angle method).

The equality carries the axial force F; the helix turns it into the pitch
torque F·P/2π (≈ 0.16·P·F). The friction terms of the standard tightening
torque (ISO 16047, VDI 2230)

    T = F · (0.16·P + 0.58·μ_th·d2 + μ_b·D_b/2),   d2 = d − 0.6495·P (ISO 724)

are dry friction: every step the hinge's frictionloss is set from the last
step's forces, 0.58·μ_th·d2·|F_thread| + μ_b·D_b/2·F_head, so the run-down
torque is thread friction only, it rises at seating and then grows with the
clamp force; with the head loaded the thread is self-locking (friction loss
holds the hinge).

Ways it goes wrong (each an outcome of `run_down`, from the torque, angle and advance):
* ``no_engagement`` — the pitches of bolt and hole differ: the thread never
  catches, the bolt spins at the mouth without advancing;
* ``cross_thread`` — the bolt enters tilted beyond `cross_thread_tilt_deg`
  (assumed 2°): the flanks gall, friction grows with every turn and the torque
  reaches TORQTHR before the depth window (Epson's ScrewTighten checks the
  depth at the torque likewise), built up over turns where a seat's takes degrees;
* ``seated_high`` / ``seated_deep`` — the torque rose as at a seat (within a few times the
  angle the joint's stiffness needs from snug to TORQTHR) but short of the depth window or past
  it: the head seated elsewhere than the program's DEPTH (another bolt length, a hole of
  another depth, something under the head);
* ``bottomed`` — the thread is longer than the hole: the tip meets the floor
  and the torque rises with the head not seated;
* ``stripped`` — the axial force passes the thread's shear strength
  F_strip = τ·A_s with A_s ≈ 0.5·π·d·L_e (half the cylinder of the engaged
  length is thread; a first-order figure, VDI 2230 §5.5.5 refines it): the
  coupling lets go, the torque collapses;
* ``grasp_slip`` — the torque passes what the grip's friction carries
  (2·μ·F_grip·r): the actuator is force-limited to that torque, the part lags
  the wrist.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco

from runtime.sim.contacts.scene import MM, constraint_force

_EQ = mujoco.mjtConstraint.mjCNSTR_EQUALITY
_LIMIT = mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT

PITCH_MATCH_MM = 0.01        # pitches closer than this mate
CROSS_THREAD_TILT_DEG = 2.0  # assumed: a coarse M10 flank clearance tolerates about 2°
GALLING_NM_PER_TURN = 0.5    # assumed: cross-threaded flanks jam within two turns at the cell's torques
NUT_ARMATURE = 5.0           # kg: lets the stiff joint spring run at the cell's step (ω·dt ≈ 0.3)
HINGE_ARMATURE = 1e-4        # kg·m²: the wrist roll's inertia that turns the part
ROLL_KP = 50.0               # N·m/rad: the wrist roll's servo
STOP_SOLREF = (0.001, 1.0)   # the head's seat and the floor: as stiff as the step allows
STOP_SOLIMP = (0.99, 0.9999, 1e-5, 0.5, 2.0)
# Dry friction in MuJoCo is regularised: the friction row slips at a speed set by its impedance and the
# hinge's inverse inertia. d → 1 makes it hold (self-locking) and act in full at the roll's speed.
FRICTION_SOLIMP = (0.9999, 0.9999, 1e-3, 0.5, 2.0)
# The helix: at d = 0.99..0.999 it gave 0.04 mm under 390 N (18 % off the clamp-angle slope).
THREAD_SOLIMP = (0.9999, 0.9999, 1e-4, 0.5, 2.0)
STRIP_DEG = 30.0             # the torque stays collapsed this far: stripped, not a seating bounce
RAMP_S = 0.1                 # s: the roll accelerates to its speed


SNUG = 0.1                   # of TORQTHR: the torque past the run-down's friction, where the rise starts
SEAT_RISE_FACTOR = 3.0       # a seat reaches TORQTHR within this many times the joint's clamp angle


def verdict(depth_mm: float, target_mm: float, tol_mm: float, floor_mm: float | None, rise_deg: float,
            seat_rise_deg: float) -> str:
    """What TORQTHR reached at `depth_mm` means, from the controller's view: ``ok`` in the depth window;
    ``bottomed`` at the hole's floor (a thread longer than the hole); else by how the torque rose from
    snug to TORQTHR (`rise_deg` turned): within SEAT_RISE_FACTOR × `seat_rise_deg` (what the joint's
    clamp slope needs) a seat, ``seated_high`` short of the window or ``seated_deep`` past it; slower,
    over turns, the galling of a jam: ``cross_thread``."""
    if abs(depth_mm - target_mm) <= tol_mm:
        return "ok"
    if floor_mm is not None and abs(depth_mm - floor_mm) <= tol_mm:
        return "bottomed"
    if rise_deg <= SEAT_RISE_FACTOR * seat_rise_deg:
        return "seated_high" if depth_mm < target_mm else "seated_deep"
    return "cross_thread"


@dataclass(frozen=True)
class ThreadSpec:
    """A bolt in a threaded hole (mm, N, N/mm, MPa)."""
    d_mm: float                  # nominal diameter
    pitch_mm: float              # the bolt's pitch
    hole_pitch_mm: float         # the hole's pitch
    thread_length_mm: float      # the bolt's length under the head
    hole_depth_mm: float         # the hole's threaded depth
    head_bearing_mm: float       # the head's bearing diameter d_w
    hole_mm: float               # the clearance at the head (D_h of ISO 16047): the hole's diameter
    mu_thread: float
    mu_head: float
    joint_stiffness_n_mm: float  # clamped parts + bolt, in series
    shear_strength_mpa: float    # of the weaker thread
    slip_torque_nm: float        # what the grasp carries: 2·μ·F_grip·r
    tilt_deg: float = 0.0        # how tilted the bolt enters
    catch_deg: float = 90.0      # where on the first turn the thread catches
    prevailing_nm: float = 0.002  # assumed: torque to turn the unloaded thread

    @property
    def d2_mm(self) -> float:
        return self.d_mm - 0.6495 * self.pitch_mm

    @property
    def bearing_mm(self) -> float:
        return (self.head_bearing_mm + self.hole_mm) / 2

    @property
    def seat_mm(self) -> float:
        """The advance at which the head seats, or the tip bottoms (whichever comes first)."""
        return min(self.thread_length_mm, self.hole_depth_mm)

    @property
    def engaged_mm(self) -> float:
        return min(self.thread_length_mm, self.hole_depth_mm)

    @property
    def strip_force_n(self) -> float:
        return self.shear_strength_mpa * 0.5 * math.pi * self.d_mm * self.engaged_mm

    def torque_nm(self, clamp_n: float) -> float:
        """ISO 16047's tightening torque for a clamp force."""
        p, d2, db = self.pitch_mm * MM, self.d2_mm * MM, self.bearing_mm * MM
        return clamp_n * (0.16 * p + 0.58 * self.mu_thread * d2 + self.mu_head * db / 2)

    def clamp_n(self, angle_past_seat_deg: float) -> float:
        """The clamp force from the joint's stiffness after turning past seating."""
        return self.joint_stiffness_n_mm * self.pitch_mm * max(0.0, angle_past_seat_deg) / 360.0

    @property
    def seat_slope_nm_deg(self) -> float:
        """The torque's rise per degree past seating (the clamp-angle slope, ISO 16047's lever)."""
        return self.torque_nm(self.clamp_n(1.0))

    def seat_rise_deg(self, torque_stop_nm: float, snug_nm: float | None = None) -> float:
        """The angle from snug (`snug_nm`, default SNUG of the stop) to `torque_stop_nm` past seating."""
        snug = SNUG * torque_stop_nm if snug_nm is None else snug_nm
        return max(0.0, torque_stop_nm - snug) / self.seat_slope_nm_deg


def thread_from_cell(bolt, bolt_side, hole, slip_torque_nm: float, tilt_deg: float = 0.0) -> ThreadSpec:
    """The thread of a bolt's end in a threaded hole of the cell model (runtime.cellmodel Obj / Side)."""
    return ThreadSpec(d_mm=hole.diameter_mm, pitch_mm=bolt_side.thread_pitch_mm, hole_pitch_mm=hole.thread_pitch_mm,
                      thread_length_mm=bolt_side.param("thread_length", bolt.height_mm),
                      hole_depth_mm=hole.depth_mm, head_bearing_mm=bolt_side.param("head_diameter", 1.6 * hole.diameter_mm),
                      hole_mm=hole.diameter_mm, mu_thread=bolt.friction, mu_head=bolt.friction,
                      joint_stiffness_n_mm=hole.param("joint_stiffness", 2000.0),
                      shear_strength_mpa=hole.param("shear_strength", 200.0),
                      slip_torque_nm=slip_torque_nm, tilt_deg=tilt_deg)

@dataclass
class ScrewThread:
    """Handles of a thread in a compiled model, and the step hook that runs it."""
    spec: ThreadSpec
    prefix: str
    ids: dict = field(default_factory=dict)
    engaged: bool = False
    stripped: bool = False
    missed: bool = False         # the tip landed beside the mouth (mount.py's lead-in): it cannot catch
    _gall_turns0: float | None = None

    # ---------------------------------------------------------------- build
    @classmethod
    def add(cls, mj: mujoco.MjSpec, parent, ts: ThreadSpec, prefix: str = "thread", mass_kg: float = 0.03,
            start_mm: float = 0.0) -> "ScrewThread":
        """Add the bolt (body `<prefix>_bolt`) at the hole's mouth frame `parent` (z out of the hole)."""
        bolt = parent.add_body(name=f"{prefix}_bolt")
        r = ts.d_mm / 2 * MM
        bolt.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[r, ts.thread_length_mm / 2 * MM],
                      pos=[0, 0, ts.thread_length_mm / 2 * MM], mass=mass_kg, contype=0, conaffinity=0)
        travel = (ts.seat_mm + 5.0) * MM
        bolt.add_joint(name=f"{prefix}_s", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, -1],
                       range=[-travel, ts.seat_mm * MM], limited=mujoco.mjtLimited.mjLIMITED_TRUE, ref=0.0,
                       solref_limit=list(STOP_SOLREF), solimp_limit=list(STOP_SOLIMP))
        bolt.add_joint(name=f"{prefix}_rot", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, -1],
                       armature=HINGE_ARMATURE, frictionloss=ts.prevailing_nm,
                       solref_friction=list(STOP_SOLREF), solimp_friction=list(FRICTION_SOLIMP))
        nut = parent.add_body(name=f"{prefix}_nut")
        nut.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[1 * MM, 0, 0], mass=1e-3, contype=0, conaffinity=0)
        k = ts.joint_stiffness_n_mm / MM
        nut.add_joint(name=f"{prefix}_u", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, -1],
                      range=[-10 * MM, 0.0], limited=mujoco.mjtLimited.mjLIMITED_TRUE, stiffness=k, springref=0.0,
                      armature=NUT_ARMATURE, damping=2 * math.sqrt(k * NUT_ARMATURE))
        ten = mj.add_tendon(name=f"{prefix}_helix")
        ten.wrap_joint(f"{prefix}_s", 1.0)
        ten.wrap_joint(f"{prefix}_u", -1.0)
        ten.wrap_joint(f"{prefix}_rot", -ts.hole_pitch_mm * MM / (2 * math.pi))
        solimp = list(THREAD_SOLIMP)
        mj.add_equality(name=f"{prefix}_thread", type=mujoco.mjtEq.mjEQ_TENDON, name1=f"{prefix}_helix",
                        active=False, solref=[0.002, 1.0], solimp=solimp)
        # Before the thread catches, the tip rests on the first flank: the slide is held at the mouth.
        mj.add_equality(name=f"{prefix}_rest", type=mujoco.mjtEq.mjEQ_JOINT, name1=f"{prefix}_s",
                        data=[start_mm * MM] + [0.0] * 11, active=True, solref=[0.002, 1.0], solimp=solimp)
        # The wrist roll turns the part through the grasp, which carries at most the slip torque.
        act = mj.add_actuator(name=f"{prefix}_roll", target=f"{prefix}_rot", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=ROLL_KP, kv=2 * math.sqrt(ROLL_KP * HINGE_ARMATURE))
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-ts.slip_torque_nm, ts.slip_torque_nm]
        # The arm's axial push on the part.
        push = mj.add_actuator(name=f"{prefix}_push", target=f"{prefix}_s", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        push.gainprm[0] = 1.0
        return cls(ts, prefix)

    def bind(self, model: mujoco.MjModel) -> "ScrewThread":
        n = lambda t, s: mujoco.mj_name2id(model, t, f"{self.prefix}_{s}")  # noqa: E731
        J, E, A = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_EQUALITY, mujoco.mjtObj.mjOBJ_ACTUATOR
        self.ids = dict(s=n(J, "s"), rot=n(J, "rot"), u=n(J, "u"), thread=n(E, "thread"), rest=n(E, "rest"),
                        roll=n(A, "roll"), push=n(A, "push"), ten=n(mujoco.mjtObj.mjOBJ_TENDON, "helix"))
        self.ids.update(qs=model.jnt_qposadr[self.ids["s"]], qr=model.jnt_qposadr[self.ids["rot"]],
                        qu=model.jnt_qposadr[self.ids["u"]], vr=model.jnt_dofadr[self.ids["rot"]])
        return self

    # ------------------------------------------------------------ stepping
    def update(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Call before every mj_step: the catch and the stripping latches, and the friction of the last forces."""
        ts, i = self.spec, self.ids
        theta = float(data.qpos[i["qr"]])
        if not self.engaged and not self.stripped and not self.missed and abs(ts.pitch_mm - ts.hole_pitch_mm) < PITCH_MATCH_MM \
                and theta >= math.radians(ts.catch_deg):
            model.eq_data[i["thread"], 0] = data.ten_length[i["ten"]]   # hold the helix where it caught
            data.eq_active[i["thread"]] = 1
            data.eq_active[i["rest"]] = 0
            self.engaged = True
            self._gall_turns0 = theta / (2 * math.pi)
        f_thread = abs(constraint_force(model, data, _EQ, i["thread"])) if self.engaged else 0.0
        if self.engaged and f_thread > ts.strip_force_n:
            data.eq_active[i["thread"]] = 0           # the flanks shear off: the bolt stays where it is
            # held off the seat's limit, so that the two do not fight
            model.eq_data[i["rest"], 0] = min(float(data.qpos[i["qs"]]), (ts.seat_mm - 0.01) * MM)
            data.eq_active[i["rest"]] = 1
            self.engaged, self.stripped = False, True
            f_thread = 0.0
        f_head = abs(constraint_force(model, data, _LIMIT, i["s"]))
        friction = ts.prevailing_nm + 0.58 * ts.mu_thread * ts.d2_mm * MM * f_thread \
            + ts.mu_head * ts.bearing_mm * MM / 2 * f_head
        if self.engaged and ts.tilt_deg > CROSS_THREAD_TILT_DEG:
            friction += self._gall(theta)
        model.dof_frictionloss[i["vr"]] = friction

    def _gall(self, theta: float) -> float:
        """Cross-threaded flanks wedge tighter with every turn."""
        return GALLING_NM_PER_TURN * max(0.0, theta / (2 * math.pi) - (self._gall_turns0 or 0.0))

    def command(self, data: mujoco.MjData, roll_deg: float, push_n: float) -> None:
        """The wrist roll's set point and the arm's axial push."""
        data.ctrl[self.ids["roll"]] = math.radians(roll_deg)
        data.ctrl[self.ids["push"]] = push_n

    def read(self, model: mujoco.MjModel, data: mujoco.MjData) -> "ScrewState":
        ts, i = self.spec, self.ids
        advance = float(data.qpos[i["qs"]]) / MM
        clamp = ts.joint_stiffness_n_mm * max(0.0, -float(data.qpos[i["qu"]]) / MM)
        return ScrewState(
            turns=float(data.qpos[i["qr"]]) / (2 * math.pi),
            roll_turns=float(data.ctrl[i["roll"]]) / (2 * math.pi),
            advance_mm=advance,
            torque_nm=float(data.actuator_force[i["roll"]]),
            clamp_n=clamp,
            engaged=self.engaged, stripped=self.stripped,
            seated=advance >= ts.seat_mm - 0.05 and ts.thread_length_mm <= ts.hole_depth_mm,
            bottomed=advance >= ts.seat_mm - 0.05 and ts.thread_length_mm > ts.hole_depth_mm)


@dataclass(frozen=True)
class ScrewState:
    turns: float          # the part's rotation
    roll_turns: float     # the wrist's
    advance_mm: float
    torque_nm: float      # the torque the wrist applies (what a wrist sensor reads)
    clamp_n: float
    engaged: bool
    stripped: bool
    seated: bool
    bottomed: bool


@dataclass
class RunDown:
    """The record of a run-down: angle (deg), advance (mm), torque (N·m), clamp (N) per sample; its outcome."""
    angle_deg: list[float] = field(default_factory=list)
    advance_mm: list[float] = field(default_factory=list)
    torque_nm: list[float] = field(default_factory=list)
    clamp_n: list[float] = field(default_factory=list)
    outcome: str = ""
    final: ScrewState | None = None


def run_down(model: mujoco.MjModel, data: mujoco.MjData, thread: ScrewThread, torque_stop_nm: float,
             depth_mm: float, depth_tol_mm: float = 0.5, push_n: float = 5.0, speed_dps: float = 360.0,
             max_turns: float | None = None, slip_deg: float = 20.0, final_dps: float = 180.0,
             floor_mm: float | None = None) -> RunDown:
    """Turn the part at `speed_dps` with an axial push until the torque reaches `torque_stop_nm`.

    Two-stage like a nutrunner: two pitches before the depth, or once the
    torque passes a tenth of the stop, it turns at `final_dps` (the seat is
    met slowly and the joint's damping adds little to the torque).

    The controller's view only (torque, angle, advance): the outcome is
    ``ok`` (torque reached in the depth window), or `verdict`'s ``bottomed``, ``seated_high``,
    ``seated_deep``, ``cross_thread``; ``no_engagement`` (turned without advancing), ``stripped``
    (torque collapsed after it had risen), ``grasp_slip`` (the part lags the
    wrist) or ``no_torque`` (max_turns turned, torque never reached)."""
    ts = thread.spec
    if max_turns is None:
        max_turns = depth_mm / ts.pitch_mm + 3.0
    rec, dt = RunDown(), model.opt.timestep
    roll, peak, every = 0.0, 0.0, max(1, int(0.002 / dt))
    step, speed = 0, speed_dps
    start_mm = thread.read(model, data).advance_mm
    low_since = snug = None
    while True:
        roll += speed * dt * min(1.0, step * dt / RAMP_S)
        thread.command(data, roll, push_n)
        thread.update(model, data)
        mujoco.mj_step(model, data)
        step += 1
        st = thread.read(model, data)
        if step % every == 0:
            rec.angle_deg.append(st.turns * 360.0)
            rec.advance_mm.append(st.advance_mm)
            rec.torque_nm.append(st.torque_nm)
            rec.clamp_n.append(st.clamp_n)
        if st.turns > 0.1:                # past the start-up transient of the roll
            peak = max(peak, st.torque_nm)
            if st.torque_nm > 0.1 * torque_stop_nm or st.advance_mm > depth_mm - 2 * ts.pitch_mm:
                speed = min(speed, final_dps)
        # A torque that fell from a rise and stays low while the part turns on: the thread let go.
        if peak > 0.1 * torque_stop_nm and st.torque_nm < 0.2 * peak:
            low_since = st.turns if low_since is None else low_since
        else:
            low_since = None
        if snug is None and st.torque_nm >= SNUG * torque_stop_nm and st.turns > 0.1:
            snug = st.turns
        outcome = ""
        if st.torque_nm >= torque_stop_nm:
            outcome = verdict(st.advance_mm, depth_mm, depth_tol_mm, floor_mm, (st.turns - (snug or 0.0)) * 360.0,
                              ts.seat_rise_deg(torque_stop_nm))
        elif (st.roll_turns - st.turns) * 360.0 > slip_deg:
            outcome = "grasp_slip"
        elif low_since is not None and (st.turns - low_since) * 360.0 > STRIP_DEG:
            outcome = "stripped"
        elif st.turns >= 2.0 and st.advance_mm - start_mm < 0.25 * ts.pitch_mm * st.turns:
            outcome = "no_engagement"
        elif st.roll_turns >= max_turns:
            outcome = "no_torque"
        if outcome:
            rec.outcome, rec.final = outcome, st
            thread.command(data, st.turns * 360.0, 0.0)   # stop turning, stop pushing
            return rec
