"""The SIR-1 arm: D-H data, forward and inverse kinematics, joint and step
limits, motor steps, and the fine-motion look-up table.

Thesis: §4.2–4.6 (frames, Table 4.1, eq. 4.6–4.32), §5.3.2 and Table 5.1,
Appendices C, D and G. The numbers live in sir1.toml; this module holds the
arm's structure (twists −90°, 0, 0, 90°, 0 and zero offsets, which the
closed forms below rely on; load_sir1 checks the data still has them).

Frames
    {B}  the base frame of §4.2: origin on the shoulder axis (d1 = 0), z up
         along the base axis, x forward (θ1 = 0 points the arm along +x).
    {W}  the hand frame = D-H frame 5: origin at the wrist point (d5 = 0,
         where the pitch and roll axes meet); z = the approach vector a
         (from the wrist toward the fingers), y = the orientation vector o,
         x = the normal vector n. Tools are added by the cell (T_P^W).

Joint angles are the D-H θ1..θ5 in degrees. The A-matrices reduce to
    R = Rz(θ1) · Ry(θ2+θ3+θ4) · Rz(θ5),
    p = (cos θ1 · ρ, sin θ1 · ρ, −(a2 sin θ2 + a3 sin(θ2+θ3))),
        ρ = a2 cos θ2 + a3 cos(θ2+θ3)                       (eq. 4.16–4.18)
so a positive θ2, θ3, θ4 turns its link downward.

Roll and pitch (the hand orientation of §4.5.3)
    pitch β = θ2 + θ3 + θ4: the approach vector's angle from straight up,
              in the arm's vertical plane: 0° up, 90° horizontal pointing
              away from the base axis, 180° straight down. Reported in
              [−90°, 270°).
    roll  α = θ1 − θ5: the hand's turn about its approach vector, stated as
              a heading. With the hand pointing down, R = Rz(α)·Ry(180°):
              o = Rz(α)·ŷ and n = −Rz(α)·x̂. Reported in (−180°, 180°].
    Where the hand points down (β = 180°) or θ5 = 0, R is exactly the
    eq. 4.30 rotation Rz(α)·Ry(β) (γ = 0) and α, β are what eq. 4.31–4.32
    give. Elsewhere no 5-axis SIR-1 pose has the rotation Rz(α)·Ry(β) (its
    approach vector must lie in the arm's vertical plane), and eq. 4.20–4.21
    and 4.31–4.32 are then not inverses of each other; this definition keeps
    FK and IK exact inverses everywhere and agrees with the thesis wherever
    the thesis is self-consistent.

Where this module differs from the thesis (see also sir1.toml):
    * a2 = 250 mm, a3 = 204 mm as Table 4.1 (the C listing swaps them);
      real π (const.h: 3.14); elbow 0.023°/step (Appendix D: 0.02).
    * eq. 4.6 as printed has S α_{i−1} in row 3; it is S α_i. Eq. 4.8
      should read n_y = S1 C234 C5 + C1 S5 and eq. 4.11
      o_y = −S1 C234 S5 + C1 C5 (derived here from the A-matrices).
    * eq. 4.28 as printed subtracts from Atan2(Pz, ·); with Pz = −(a2 S2 +
      a3 S23) (eq. 4.18) and the text's −θ2 = ψ + σ it is
      θ2 = Atan2(−Pz, √(Px²+Py²)) − Atan2(a3 S3, a2 + a3 C3).
      (comp_angle() in Appendix C has yet another sign.)
    * The four-bar linkage: the elbow motor sets θ2 + θ3 (Appendix C,
      O3 = step·0.023 − O2); the pitch has its zero with the hand along the
      forearm (θ4 = 90°), where the listing has none.
    * Joint ranges: Table 4.1's Range column read as motor angles from soft
      home (sir1.toml, decision 6); step limits are those ranges in steps,
      not Appendix D's (kept as `listing_step_limits`).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, NamedTuple, Sequence

import numpy as np
import numpy.typing as npt

# The error and limit types every robot shares (imported here too, as before).
from .base import RobotDataError, Unreachable, Violation, raise_violations
from .base import finite_vector as _finite_vector
from .data import load_robot_data, read_robot_toml

JOINT_NAMES = ("BASE", "SHOULDER", "ELBOW", "WRIST PITCH", "WRIST ROLL")
"""The motors in MOVE/READ order, named as Appendix C's error()."""

# The structure the closed forms assume (Table 4.1): twists and zero offsets.
_TWISTS_DEG = (-90.0, 0.0, 0.0, 90.0, 0.0)
_ANGLE_EPS = 1e-9  # degrees of float slack when comparing with a limit


@dataclass(frozen=True, eq=False)
class Pose:
    """The hand frame {W} in {B}: position (mm), roll/pitch (deg), rotation."""

    xyz_mm: np.ndarray
    roll_deg: float
    pitch_deg: float
    rotation: np.ndarray
    matrix: np.ndarray

    def as_dict(self) -> dict:
        return {"xyz_mm": [float(v) for v in self.xyz_mm],
                "roll_deg": float(self.roll_deg),
                "pitch_deg": float(self.pitch_deg),
                "rotation": [[float(v) for v in row] for row in self.rotation]}


class Reach(NamedTuple):
    joints_deg: np.ndarray
    steps: tuple[int, ...]


@dataclass(frozen=True)
class Motor:
    name: str
    letter: str
    step_deg: float
    coupling: tuple[float, ...]
    nu_at_zero_steps_deg: float
    range_deg: tuple[float, float]
    step_limits: tuple[int, int]
    listing_step_limits: tuple[int, int] | None
    table_4_1_range_deg: tuple[float, float] | None
    what: str


@dataclass(frozen=True, eq=False)
class FineMove:
    """One row of the fine-motion table (§5.3.2, Table 5.1).

    `steps` is the move in motor steps (B, S, E, P, R), `full_steps` the
    10 mm / 10° move it was reduced from, `divisor` their ratio (gcd method)
    or None. `size` is the move measured through FK along its own axis (mm
    or degrees, signed as Table 5.1), `delta` the whole measured change
    (dx, dy, dz in the table's frame in mm, droll, dpitch in degrees), and
    `error` the size of the rest of `delta` relative to |size|, with 1 mm
    counted like 1°.
    """

    direction: str
    steps: tuple[int, ...]
    full_steps: tuple[int, ...]
    divisor: int | None
    size: float
    unit: str
    delta: np.ndarray
    error: float

    def as_dict(self) -> dict:
        return {"direction": self.direction, "steps": list(self.steps),
                "full_steps": list(self.full_steps), "divisor": self.divisor,
                "size": self.size, "unit": self.unit,
                "delta": [float(v) for v in self.delta], "error": self.error}


FINE_DIRECTIONS = ("-X", "+X", "-Y", "+Y", "-Z", "+Z", "-pitch", "+pitch", "-roll", "+roll")
"""Rows of the fine-motion table, in Table 5.1's order."""


def _wrap180(deg: float) -> float:
    """Into (−180, 180]."""
    return deg - 360.0 * math.ceil((deg - 180.0) / 360.0)


def _wrap_pitch(deg: float) -> float:
    """Into [−90, 270): up, out, down and slightly past it read naturally."""
    return (deg + 90.0) % 360.0 - 90.0


def _int_pair(values: Sequence[Any], what: str) -> tuple[int, int]:
    if len(values) != 2:
        raise ValueError(f"{what} must be [low, high]")
    return int(values[0]), int(values[1])


def _float_pair(values: Sequence[Any], what: str) -> tuple[float, float]:
    if len(values) != 2:
        raise ValueError(f"{what} must be [low, high]")
    return float(values[0]), float(values[1])


def _round_half_up(x: float) -> int:
    return int(math.floor(x + 0.5))


def _rz(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def dh_matrix(theta_deg: float, d_mm: float, a_mm: float, alpha_deg: float) -> np.ndarray:
    """A_i^{i−1} of eq. 4.6: Rot(z, θ) Tran(z, d) Tran(x, a) Rot(x, α)."""
    ct, st = math.cos(math.radians(theta_deg)), math.sin(math.radians(theta_deg))
    ca, sa = math.cos(math.radians(alpha_deg)), math.sin(math.radians(alpha_deg))
    return np.array([[ct, -st * ca, st * sa, a_mm * ct],
                     [st, ct * ca, -ct * sa, a_mm * st],
                     [0.0, sa, ca, d_mm],
                     [0.0, 0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Servo:
    """The position servos on the motor angles (sir1.toml [servo]): what a contact meets."""
    stiffness_nm_rad: tuple[float, ...]
    damping_ratio: float
    armature_kg_m2: tuple[float, ...]


@dataclass(frozen=True)
class Backlash:
    """A dead band after the servo of one joint (sir1.toml [backlash], §5.4.2)."""
    joint: int                  # 1..5
    band_deg: float             # free within ± this
    friction_nm: float
    spring_nm_rad: float


def _passive(data: dict) -> tuple[Servo | None, tuple[Backlash, ...]]:
    """The arm's servo stiffness and backlash, when the file gives them (the simulated arm needs them)."""
    sv = data.get("servo")
    servo = None if sv is None else Servo(tuple(float(v) for v in sv["stiffness_nm_rad"]),
                                          float(sv["damping_ratio"]),
                                          tuple(float(v) for v in sv["armature_kg_m2"]))
    if servo is not None and (len(servo.stiffness_nm_rad) != 5 or len(servo.armature_kg_m2) != 5):
        raise RobotDataError("[servo] needs 5 stiffnesses and 5 armatures")
    bl = data.get("backlash", {})
    rows = list(zip(bl.get("joints", ()), bl.get("band_deg", ()), bl.get("friction_nm", ()),
                    bl.get("spring_nm_rad", ())))
    if len(rows) != len(bl.get("joints", ())) or any(not 1 <= int(j) <= 5 for j, *_ in rows):
        raise RobotDataError("[backlash]: joints (1..5), band_deg, friction_nm, spring_nm_rad of one length")
    return servo, tuple(Backlash(int(j), float(b), float(f), float(k)) for j, b, f, k in rows)


class Sir1Model:
    """The SIR-1 kinematic model built from the data in sir1.toml."""

    def __init__(self, data: dict, source: str = "sir1.toml"):
        self.source = source
        load_robot_data(self._load, data, source)

    # ------------------------------------------------------------ data
    def _load(self, data: dict) -> None:
        src = self.source
        self.name = str(data.get("name", "SIR-1"))
        links = data["links"]
        if len(links) != 5:
            raise RobotDataError(f"{src}: [[links]] must have 5 rows, has {len(links)}")
        self.links = tuple((float(l["alpha_deg"]), float(l["a_mm"]), float(l["d_mm"])) for l in links)
        for i, (alpha, a, d) in enumerate(self.links):
            if alpha != _TWISTS_DEG[i] or d != 0.0 or (a != 0.0 and i not in (1, 2)):
                raise RobotDataError(
                    f"{src}: link {i + 1} (alpha {alpha}, a {a}, d {d}) does not have the "
                    "SIR-1 structure the closed-form kinematics assume "
                    "(twists -90, 0, 0, 90, 0; offsets 0; only a2 and a3 non-zero)")
        self.a2, self.a3 = self.links[1][1], self.links[2][1]
        if not (self.a2 > 0 and self.a3 > 0):
            raise RobotDataError(f"{src}: a2 and a3 must be positive")

        motors = data["motors"]
        if [m["name"] for m in motors] != list(JOINT_NAMES):
            raise RobotDataError(f"{src}: [[motors]] must be {', '.join(JOINT_NAMES)} in that order")
        built = []
        for m in motors:
            step = float(m["step_deg"])
            lo, hi = (float(v) for v in m["range_deg"])
            nu0 = float(m["nu_at_zero_steps_deg"])
            if step <= 0 or lo >= hi:
                raise RobotDataError(f"{src}: motor {m['name']}: bad step_deg or range_deg")
            listing = m.get("listing_step_limits")
            table = m.get("table_4_1_range_deg")
            built.append(Motor(
                name=m["name"], letter=str(m["letter"]), step_deg=step,
                coupling=tuple(float(c) for c in m["coupling"]),
                nu_at_zero_steps_deg=nu0, range_deg=(lo, hi),
                # Table 4.1's ranges in steps, to the nearest step so that a
                # joint exactly at its limit is also exactly at its step limit.
                step_limits=(_round_half_up((lo - nu0) / step), _round_half_up((hi - nu0) / step)),
                listing_step_limits=_int_pair(listing, "listing_step_limits") if listing else None,
                table_4_1_range_deg=_float_pair(table, "table_4_1_range_deg") if table else None,
                what=str(m.get("what", ""))))
        self.motors = tuple(built)
        self.coupling = np.array([m.coupling for m in self.motors])
        if self.coupling.shape != (5, 5) or abs(np.linalg.det(self.coupling)) < 1e-9:
            raise RobotDataError(f"{src}: the motor couplings must form an invertible 5x5 matrix")
        self._coupling_inv = np.linalg.inv(self.coupling)
        self._step_deg = np.array([m.step_deg for m in self.motors])
        self._nu0 = np.array([m.nu_at_zero_steps_deg for m in self.motors])
        # 360° shifts are only free for a motor that drives a single joint
        self._single_joint = tuple(
            int(np.flatnonzero(row)[0]) if np.count_nonzero(row) == 1 and row.max() == 1.0 else None
            for row in self.coupling)

        lo3, hi3 = data["elbow_up"]["theta3_range_deg"]
        self.theta3_range_deg = (float(lo3), float(hi3))
        self.max_tip_speed_mm_s = float(data["max_tip_speed_mm_s"])
        self.speed_levels = int(data.get("speed_levels", 8))
        self.servo, self.backlash = _passive(data)
        gripper = data.get("gripper", {})
        self.gripper_letter = str(gripper.get("letter", "G"))
        self.gripper_open_steps = int(gripper["open_steps"]) if "open_steps" in gripper else None

    @property
    def reach_mm(self) -> float:
        """Farthest the wrist point gets from the shoulder axis origin."""
        return self.a2 + self.a3

    @property
    def step_limits(self) -> tuple[tuple[int, int], ...]:
        """Enforced absolute step limits per motor (B, S, E, P, R)."""
        return tuple(m.step_limits for m in self.motors)

    @property
    def listing_step_limits(self) -> tuple[tuple[int, int] | None, ...]:
        """Appendix D's step limits, for reference only (see sir1.toml)."""
        return tuple(m.listing_step_limits for m in self.motors)

    @property
    def home_joints_deg(self) -> np.ndarray:
        """The D-H angles at zero steps (soft home)."""
        return self._coupling_inv @ self._nu0

    # ------------------------------------------------------ kinematics
    def dh_matrices(self, joints_deg: npt.ArrayLike) -> list[np.ndarray]:
        """A1..A5 of eq. 4.6 with Table 4.1."""
        q = _finite_vector(joints_deg, 5, "joints")
        return [dh_matrix(q[i], d, a, alpha) for i, (alpha, a, d) in enumerate(self.links)]

    def dh_product(self, joints_deg: npt.ArrayLike) -> np.ndarray:
        """A1·A2·A3·A4·A5, the plain product (what fk's closed form must equal)."""
        t = np.eye(4)
        for a in self.dh_matrices(joints_deg):
            t = t @ a
        return t

    def fk(self, joints_deg: npt.ArrayLike) -> Pose:
        """Forward kinematics: the hand frame {W} in {B} (closed form of A1..A5)."""
        q = _finite_vector(joints_deg, 5, "joints")
        t1, t2, t3, t4, t5 = q
        t23 = math.radians(t2 + t3)
        r2 = math.radians(t2)
        rho = self.a2 * math.cos(r2) + self.a3 * math.cos(t23)
        height = self.a2 * math.sin(r2) + self.a3 * math.sin(t23)
        c1, s1 = math.cos(math.radians(t1)), math.sin(math.radians(t1))
        xyz = np.array([c1 * rho, s1 * rho, -height])
        pitch = t2 + t3 + t4
        rot = _rz(t1) @ _ry(pitch) @ _rz(t5)
        matrix = np.eye(4)
        matrix[:3, :3] = rot
        matrix[:3, 3] = xyz
        for arr in (xyz, rot, matrix):
            arr.setflags(write=False)
        return Pose(xyz, _wrap180(t1 - t5), _wrap_pitch(pitch), rot, matrix)

    def ik(self, x: float, y: float, z: float, roll_deg: float, pitch_deg: float) -> np.ndarray:
        """Inverse kinematics, closed form, elbow up (eq. 4.19–4.29).

        Returns θ1..θ5 (degrees). Raises Unreachable when no arm pose puts
        the wrist point there; joint ranges are NOT checked (see reach()).
        θ4 and θ5 are taken modulo 360° to fall inside their ranges when
        they can. A point behind the base axis is reached by turning the
        base (θ1 = Atan2(y, x)), never by leaning back over it.
        """
        x, y, z, roll_deg, pitch_deg = _finite_vector((x, y, z, roll_deg, pitch_deg), 5, "pose")
        a2, a3 = self.a2, self.a3
        t1 = math.degrees(math.atan2(y, x)) if (x or y) else 0.0          # eq. 4.19
        rho = math.hypot(x, y)
        w = math.sqrt(rho * rho + z * z)                                   # eq. 4.22
        c3 = (w * w - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)                 # eq. 4.26
        if c3 > 1.0 + 1e-12:
            raise Unreachable(f"the point is {w:.1f} mm from the shoulder; "
                              f"the arm reaches {a2 + a3:.1f} mm")
        if c3 < -1.0 - 1e-12:
            raise Unreachable(f"the point is {w:.1f} mm from the shoulder; "
                              f"the arm cannot fold closer than {abs(a2 - a3):.1f} mm")
        c3 = min(1.0, max(-1.0, c3))
        s3 = math.sqrt(1.0 - c3 * c3)                                      # elbow up
        t3 = math.degrees(math.atan2(s3, c3))                              # eq. 4.27
        t2 = _wrap180(math.degrees(math.atan2(-z, rho) - math.atan2(a3 * s3, a2 + a3 * c3)))  # eq. 4.28, corrected
        t4 = pitch_deg - t2 - t3                                           # eq. 4.29, θ234 = β
        t5 = t1 - roll_deg                                                 # α = θ1 − θ5
        return self._fit_turns(np.array([t1, t2, t3, t4, t5]))

    def ik_matrix(self, hand_in_base: np.ndarray, tolerance_deg: float = 1e-6) -> np.ndarray:
        """IK from a 4×4 hand frame T_W^B (e.g. from eq. 4.5), via eq. 4.19–4.21.

        A 5-axis arm can only take rotations whose approach vector lies in
        its vertical plane; a frame tilted out of it by more than
        `tolerance_deg` is Unreachable.
        """
        t = np.asarray(hand_in_base, dtype=float)
        if t.shape != (4, 4) or not np.isfinite(t).all():
            raise ValueError("the hand frame must be a finite 4x4 matrix")
        n, o, a, p = t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3]
        t1 = math.atan2(p[1], p[0]) if (p[0] or p[1]) else 0.0
        c1, s1 = math.cos(t1), math.sin(t1)
        sideways = math.degrees(math.asin(max(-1.0, min(1.0, c1 * a[1] - s1 * a[0]))))
        if abs(sideways) > tolerance_deg:
            raise Unreachable(f"the hand would have to tilt {sideways:.2f}° sideways out of the "
                              "arm's vertical plane; the 5-axis SIR-1 cannot")
        t5 = math.degrees(math.atan2(-s1 * n[0] + c1 * n[1], -s1 * o[0] + c1 * o[1]))  # eq. 4.20
        t234 = math.degrees(math.atan2(c1 * a[0] + s1 * a[1], a[2]))                   # eq. 4.21
        return self.ik(p[0], p[1], p[2], math.degrees(t1) - t5, t234)

    def _fit_turns(self, q: np.ndarray) -> np.ndarray:
        """Shift single-joint motors by whole turns into their ranges where possible."""
        q = q.copy()
        for motor, j in zip(self.motors, self._single_joint):
            if j is None:
                continue
            lo, hi = motor.range_deg
            centre = 0.5 * (lo + hi)
            q[j] = centre + _wrap180(q[j] - centre)
            for shift in (0.0, 360.0, -360.0):
                if lo - _ANGLE_EPS <= q[j] + shift <= hi + _ANGLE_EPS:
                    q[j] += shift
                    break
        return q

    def jacobian(self, joints_deg: npt.ArrayLike) -> np.ndarray:
        """d(x, y, z, roll, pitch) / d(θ1..θ5): mm and degrees per degree."""
        q = _finite_vector(joints_deg, 5, "joints")
        t1, t2, t23 = (math.radians(v) for v in (q[0], q[1], q[1] + q[2]))
        rho = self.a2 * math.cos(t2) + self.a3 * math.cos(t23)
        height = self.a2 * math.sin(t2) + self.a3 * math.sin(t23)
        c1, s1 = math.cos(t1), math.sin(t1)
        k = math.pi / 180.0
        d_rho = (-height, -self.a3 * math.sin(t23))        # ∂ρ/∂θ2, ∂ρ/∂θ3
        d_h = (rho, self.a3 * math.cos(t23))                # ∂h/∂θ2, ∂h/∂θ3
        jac = np.zeros((5, 5))
        jac[0:3, 0] = (-s1 * rho * k, c1 * rho * k, 0.0)
        for col, (dr, dh) in zip((1, 2), zip(d_rho, d_h)):
            jac[0:3, col] = (c1 * dr * k, s1 * dr * k, -dh * k)
        jac[3] = (1.0, 0.0, 0.0, 0.0, -1.0)
        jac[4] = (0.0, 1.0, 1.0, 1.0, 0.0)
        return jac

    def point_velocity_mm_s(self, joints_deg: npt.ArrayLike, rates_deg_s: npt.ArrayLike,
                            offset_in_hand_mm: npt.ArrayLike = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Velocity in {B} (mm/s) of a point fixed in the hand frame {W}
        (e.g. the finger tips, whose speed §2.4 caps at max_tip_speed_mm_s)
        when the joints turn at `rates_deg_s`."""
        q = _finite_vector(joints_deg, 5, "joints")
        rates = np.radians(_finite_vector(rates_deg_s, 5, "joint rates"))
        pose = self.fk(q)
        jac = self.jacobian(q)
        v_wrist = jac[0:3] @ np.degrees(rates)
        c1, s1 = math.cos(math.radians(q[0])), math.sin(math.radians(q[0]))
        shoulder_axis = np.array([-s1, c1, 0.0])          # z1 = z2 = z3 of the D-H frames
        omega = (np.array([0.0, 0.0, 1.0]) * rates[0] + shoulder_axis * (rates[1] + rates[2] + rates[3])
                 + pose.rotation[:, 2] * rates[4])          # joint 5 turns about the approach vector
        arm = pose.rotation @ np.asarray(offset_in_hand_mm, dtype=float)
        return v_wrist + np.cross(omega, arm)

    # ---------------------------------------------------- motors, steps
    def motor_angles(self, joints_deg: npt.ArrayLike) -> np.ndarray:
        """ν = coupling·θ: what each motor sets (the elbow: θ2 + θ3)."""
        return self.coupling @ _finite_vector(joints_deg, 5, "joints")

    def steps_exact(self, joints_deg: npt.ArrayLike) -> np.ndarray:
        """Absolute motor steps (B, S, E, P, R) as real numbers, before rounding."""
        return (self.motor_angles(joints_deg) - self._nu0) / self._step_deg

    def joints_to_steps(self, joints_deg: npt.ArrayLike) -> tuple[int, ...]:
        """Absolute motor steps (B, S, E, P, R), to the nearest step; the gripper is separate."""
        return tuple(_round_half_up(s) for s in self.steps_exact(joints_deg))

    def steps_to_joints(self, steps: npt.ArrayLike) -> np.ndarray:
        """D-H angles θ1..θ5 from absolute motor steps (B, S, E, P, R)."""
        s = _finite_vector(steps, 5, "steps")
        return self._coupling_inv @ (s * self._step_deg + self._nu0)

    # ----------------------------------------------------------- limits
    def joint_violations(self, joints_deg: npt.ArrayLike) -> list[Violation]:
        """Every joint range the pose breaks (empty when it is within them all)."""
        q = _finite_vector(joints_deg, 5, "joints")
        nu = self.coupling @ q
        out = []
        for motor, value in zip(self.motors, nu):
            lo, hi = motor.range_deg
            if not lo - _ANGLE_EPS <= value <= hi + _ANGLE_EPS:
                out.append(Violation(motor.name, float(value), lo, hi, "°", motor.what))
            if motor.name == "ELBOW":
                lo3, hi3 = self.theta3_range_deg
                if not lo3 - _ANGLE_EPS <= q[2] <= hi3 + _ANGLE_EPS:
                    out.append(Violation("ELBOW", float(q[2]), lo3, hi3, "°",
                                         "θ3 between the arms; elbow up keeps it in this range"))
        return out

    def check_joints(self, joints_deg: npt.ArrayLike) -> None:
        """Raise Unreachable naming the joint if any joint is beyond its range."""
        raise_violations(self.joint_violations(joints_deg))

    def step_violations(self, steps: npt.ArrayLike) -> list[Violation]:
        s = _finite_vector(steps, 5, "steps")
        out = []
        for motor, value in zip(self.motors, s):
            lo, hi = motor.step_limits
            if not lo <= value <= hi:
                out.append(Violation(motor.name, float(value), lo, hi, " steps", motor.what))
        return out

    def check_steps(self, steps: npt.ArrayLike) -> None:
        """Raise Unreachable naming the motor if any step count is beyond its limit."""
        raise_violations(self.step_violations(steps))

    def reach(self, x: float, y: float, z: float, roll_deg: float, pitch_deg: float) -> Reach:
        """IK plus every limit check: the joints and absolute steps for a pose."""
        q = self.ik(x, y, z, roll_deg, pitch_deg)
        self.check_joints(q)
        steps = self.joints_to_steps(q)
        self.check_steps(steps)
        return Reach(q, steps)

    def reachable(self, x: float, y: float, z: float, roll_deg: float, pitch_deg: float) -> bool:
        try:
            self.reach(x, y, z, roll_deg, pitch_deg)
        except Unreachable:
            return False
        return True

    def radial_reach(self, z_mm: float, pitch_deg: float = 180.0, resolution_mm: float = 0.01,
                     margin_deg: float = 0.0) -> list[tuple[float, float]]:
        """Intervals of radius from the base axis where the wrist point can be
        at height z with this pitch (base and roll free, i.e. θ1 = θ5 = 0),
        keeping `margin_deg` from every joint limit. Used to place the
        fixture and the conveyor."""
        def ok(r: float) -> bool:
            try:
                q = self.ik(r, 0.0, z_mm, 0.0, pitch_deg)
            except Unreachable:
                return False
            return not self._violations_with_margin(q, margin_deg)

        coarse = 1.0
        radii = np.arange(0.0, self.reach_mm + coarse, coarse)
        flags = [ok(r) for r in radii]
        intervals = []
        start = None
        for i, flag in enumerate(flags):
            if flag and start is None:
                start = _edge(ok, radii[i - 1], radii[i], resolution_mm) if i else radii[i]
            if not flag and start is not None:
                intervals.append((float(start), float(_edge(ok, radii[i], radii[i - 1], resolution_mm))))
                start = None
        if start is not None:
            intervals.append((float(start), float(radii[-1])))
        return intervals

    def _violations_with_margin(self, q: np.ndarray, margin_deg: float) -> bool:
        nu = self.coupling @ q
        for motor, value in zip(self.motors, nu):
            lo, hi = motor.range_deg
            if not lo + margin_deg - _ANGLE_EPS <= value <= hi - margin_deg + _ANGLE_EPS:
                return True
        lo3, hi3 = self.theta3_range_deg
        return not lo3 + margin_deg - _ANGLE_EPS <= q[2] <= hi3 - margin_deg + _ANGLE_EPS

    def joint_margins(self, joints_deg: npt.ArrayLike) -> dict[str, float]:
        """Degrees from each limit (negative: beyond it), the elbow-up θ3 as 'ELBOW θ3'."""
        q = _finite_vector(joints_deg, 5, "joints")
        nu = self.coupling @ q
        out = {m.name: float(min(v - m.range_deg[0], m.range_deg[1] - v)) for m, v in zip(self.motors, nu)}
        lo3, hi3 = self.theta3_range_deg
        out["ELBOW θ3"] = float(min(q[2] - lo3, hi3 - q[2]))
        return out

    # ------------------------------------------------------ fine motion
    # Table 5.1 against this model. With the listing's lengths (a2 = 204,
    # a3 = 250), the hand down at about (282, 0, +144) mm with θ5 = 180°, and
    # the axes of the hand frame {W} there (x_W = x_B, y_W = −y_B,
    # z_W = −z_B), method "smallest" (tolerance 0.15) gives Table 5.1's
    # shoulder and elbow steps exactly: X rows (∓3, ±1), 0.34 mm against its
    # 0.3; Z rows (±1, ±5), 0.51 mm against 0.5 — and the signs of its Y and
    # roll rows (tests/test_sir1_fine_motion.py checks this). So the
    # thesis's fixture stood ABOVE the shoulder axis, where Appendix D's step
    # limits keep the wrist, and the table is in the hand's axes (Appendix G
    # moves down, +z_W, with (0, 2, 10)). The differences:
    #   * Pitch sign: eq. 4.32's β = Atan2(S234 C5, C234) runs against θ4
    #     when cos θ5 < 0; this model's pitch is θ2+θ3+θ4 and does not flip.
    #   * Y: the thesis turns the base alone (1 step, "1.0 mm"; 0.24° at
    #     282 mm is 1.18 mm). That also turns the hand 0.24° about z; holding
    #     the roll, as §5.3.2 asks, needs a roll step for every ~4 base steps.
    #   * X and Z leave out the pitch motor. Holding the pitch while the
    #     forearm turns needs 1 pitch step per ~8 elbow steps (0.023/0.18):
    #     0 in the X row's 1 elbow step, 1 in the Z row's 5.
    #   * Roll: one roll step is 0.9° (Appendix C's factor), not the 0.18°
    #     the table repeats from the pitch row.
    #   * "gcd": exactly dividing the rounded 10 mm increments rarely
    #     reduces them (the pitch compensation and rounding make them
    #     coprime); the thesis's (−3, 1) is what the "smallest" search finds.
    #   * At this model's own table height (wrist at z = −150 mm) the forearm
    #     is steep, so Z is done mostly by the shoulder and X by the elbow,
    #     the other way round from Table 5.1.
    def fine_motion_table(self, joints_deg: npt.ArrayLike, *, method: str = "gcd", tolerance: float = 0.1,
                          translation_mm: float = 10.0, rotation_deg: float = 10.0,
                          frame: np.ndarray | None = None) -> tuple[FineMove, ...]:
        """The fine-motion look-up table of §5.3.2 at a pose.

        For each row of FINE_DIRECTIONS the arm is moved by `translation_mm`
        along the axis (of {B}, or of `frame`, a 3×3 rotation of that frame
        in {B} such as R_S^B) or by `rotation_deg` in pitch or roll, the rest
        of the pose held (IK), and the motor-step increments are reduced:

        method "gcd"       as the thesis: the rounded increments divided by
                           their greatest common divisor. A generic pose
                           gives coprime increments, so the "reduced" move
                           is often the whole 10 mm.
        method "smallest"  the smallest integer multiple of the increments'
                           direction whose measured move strays from the
                           axis by at most `tolerance` of its size: what
                           Table 5.1's small rows (−3, 1) are in effect.

        Sizes are measured through FK from the pose rounded to whole steps.
        """
        if method not in ("gcd", "smallest"):
            raise ValueError(f"unknown fine-motion method {method!r} (gcd, smallest)")
        axes = np.eye(3) if frame is None else np.asarray(frame, dtype=float)
        base_steps = np.array(self.joints_to_steps(joints_deg))
        base_joints = self.steps_to_joints(base_steps)
        base_pose = self.fk(base_joints)
        base_vec = self._pose_vector(base_pose, axes)
        rows = []
        for direction in FINE_DIRECTIONS:
            sign = -1.0 if direction[0] == "-" else 1.0
            axis = direction[1:]
            target = np.zeros(5)  # change wanted in (x, y, z, roll, pitch) of the table frame
            index = {"X": 0, "Y": 1, "Z": 2, "roll": 3, "pitch": 4}[axis]
            target[index] = sign * (translation_mm if index < 3 else rotation_deg)
            xyz = base_pose.xyz_mm + axes @ target[:3]
            q1 = self.ik(xyz[0], xyz[1], xyz[2], base_pose.roll_deg + target[3],
                         base_pose.pitch_deg + target[4])
            for j in self._single_joint:  # the short way round, not a whole turn
                if j is not None:
                    q1[j] = base_joints[j] + _wrap180(q1[j] - base_joints[j])
            exact = self.steps_exact(q1) - base_steps
            full = np.array([_round_half_up(v) for v in exact])

            def measure(steps: np.ndarray) -> tuple[np.ndarray, float, float]:
                moved = self._pose_vector(self.fk(self.steps_to_joints(base_steps + steps)), axes)
                delta = moved - base_vec
                delta[3:] = [_wrap180(v) for v in delta[3:]]
                size = float(delta[index])
                rest = delta.copy()
                rest[index] = 0.0
                err = float(np.linalg.norm(rest) / abs(size)) if size else math.inf
                return delta, size, err

            if method == "gcd":
                divisor = math.gcd(*(int(v) for v in full)) or 1
                steps = full // divisor
            else:
                divisor = None
                steps = full
                peak = float(np.max(np.abs(exact))) or 1.0
                for m in range(1, int(np.max(np.abs(full))) + 1):
                    trial = np.array([_round_half_up(v * m / peak) for v in exact])
                    if not trial.any():
                        continue
                    _, size, err = measure(trial)
                    if size * sign > 0 and err <= tolerance:
                        steps = trial
                        break
            delta, size, err = measure(steps)
            delta.setflags(write=False)
            rows.append(FineMove(direction, tuple(int(v) for v in steps), tuple(int(v) for v in full),
                                 divisor, size, "mm" if index < 3 else "deg", delta, err))
        return tuple(rows)

    @staticmethod
    def _pose_vector(pose: Pose, axes: np.ndarray) -> np.ndarray:
        """(x, y, z) in the table's frame, roll, pitch."""
        return np.concatenate([axes.T @ pose.xyz_mm, [pose.roll_deg, pose.pitch_deg]])


def _edge(ok: Callable[[float], bool], bad_r: float, good_r: float, resolution: float) -> float:
    """Bisect between a failing and a passing radius down to `resolution`."""
    while abs(good_r - bad_r) > resolution:
        mid = 0.5 * (bad_r + good_r)
        if ok(mid):
            good_r = mid
        else:
            bad_r = mid
    return good_r


def load_sir1(path: str | Path | None = None) -> Sir1Model:
    """Load the model from a TOML file (default: the sir1.toml beside this module)."""
    data, source = read_robot_toml(__package__, "sir1.toml", path)
    return Sir1Model(data, source)


@functools.lru_cache(maxsize=1)
def default_model() -> Sir1Model:
    """The model of the packaged sir1.toml, loaded once."""
    return load_sir1()


def fine_motion_table(joints_deg: npt.ArrayLike, **options: Any) -> tuple[FineMove, ...]:
    """Sir1Model.fine_motion_table on the default model."""
    return default_model().fine_motion_table(joints_deg, **options)


def __getattr__(name: str) -> dict[str, tuple[int, int] | None]:
    """STEP_LIMITS / LISTING_STEP_LIMITS: {letter: (lo, hi)} of the default
    model, for the device layer (the gripper has none: None). Computed on
    first use, so importing this module reads no file."""
    if name in ("STEP_LIMITS", "LISTING_STEP_LIMITS"):
        model = default_model()
        limits = model.step_limits if name == "STEP_LIMITS" else model.listing_step_limits
        out = {m.letter: lim for m, lim in zip(model.motors, limits)}
        out[model.gripper_letter] = None
        return out
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
