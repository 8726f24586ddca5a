"""The one interface every arm offers (`Robot`), and what it returns.

A robot is found by the cell model's `[robot] kind` (runtime.robots.registry)
and answers in its base frame {B}: lengths in mm, angles in degrees, a pose
as a 4×4 homogeneous transform of the flange in {B}. The flange is the frame
tools are mounted on; the cell adds the tool (T_G^flange) itself.

`RobotBase` implements the parts that follow from forward/inverse kinematics
and the limits (nearest solution, nearest reachable pose, limit checks), so
an arm module writes only its kinematics and data. Using it is optional: the
registry accepts any object that has what `Robot` lists.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, Sequence, runtime_checkable

import numpy as np
import numpy.typing as npt

from .pose import pose_error, rotvec_from_matrix

FloatArray = npt.NDArray[np.float64]
"""Joint vectors (degrees) and 4×4 poses (mm)."""

ANGLE_EPS_DEG = 1e-9
"""Float slack when comparing a joint with its limit."""


class Unreachable(ValueError):
    """A pose the arm cannot take: out of reach, or beyond a joint's range.

    `joint` names the first joint at fault (None when the point is simply out
    of reach); `violations` lists every joint limit the pose breaks.
    """

    def __init__(self, message: str, *, joint: str | None = None,
                 violations: Sequence["Violation"] = ()):
        super().__init__(message)
        self.joint = joint
        self.violations = tuple(violations)


class RobotDataError(ValueError):
    """A robot's TOML (or a replacement) is missing something or inconsistent."""


@dataclass(frozen=True)
class Violation:
    """One joint beyond its range: `value` is what the pose needs."""

    joint: str
    value: float
    low: float
    high: float
    unit: str      # "°" or " steps"
    what: str = ""

    def message(self) -> str:
        if self.unit == "°":
            text = (f"{self.joint} needs {self.value:.1f}° but its range is "
                    f"{self.low:g}°..{self.high:g}°")
        else:
            text = (f"{self.joint} needs {int(self.value)} steps but its range is "
                    f"{int(self.low)}..{int(self.high)} steps")
        return f"{text} ({self.what})" if self.what else text

    def as_dict(self) -> dict[str, object]:
        return {"joint": self.joint, "value": self.value, "low": self.low, "high": self.high,
                "unit": self.unit.strip(), "message": self.message()}


def raise_violations(violations: Sequence[Violation]) -> None:
    """Raise Unreachable naming the first joint at fault, if there is any."""
    if violations:
        raise Unreachable("; ".join(v.message() for v in violations),
                          joint=violations[0].joint, violations=violations)


@dataclass(frozen=True)
class DHLink:
    """One row of a standard D-H table: A = Rz(θ + offset)·Tz(d)·Tx(a)·Rx(α)."""

    a_mm: float
    alpha_deg: float
    d_mm: float
    theta_offset_deg: float = 0.0


@dataclass(frozen=True)
class Sourced:
    """Figures with where they come from; `assumed` when no one published them."""

    values: tuple[float, ...]
    source: str
    assumed: bool


@dataclass(frozen=True)
class LinkShape:
    """A solid of one link, for contact: a capsule or a cylinder of `radius_mm` from `from_mm` to
    `to_mm`, in D-H frame `link` (the frame joint `link` turns, at the link's far end, as com_mm)."""

    link: int                                   # 1-based
    name: str
    kind: str                                   # "capsule" | "cylinder"
    from_mm: tuple[float, float, float]
    to_mm: tuple[float, float, float]
    radius_mm: float


@dataclass(frozen=True)
class BodyData:
    """What the MuJoCo arm is built from: the D-H chain (body i carries joint i
    about its z axis and holds body i+1 at Tz(d)·Tx(a)·Rx(α)), link masses
    (kg) and centres of mass (mm, in D-H frame i), and the position servos:
    stiffness on each joint (N·m/rad), damping ratio, reflected inertia; and
    the links' solids for contact (none: a visual arm)."""

    links: tuple[DHLink, ...]
    masses_kg: Sourced
    centres_of_mass_mm: tuple[tuple[float, float, float], ...] | None
    servo_stiffness_nm_rad: Sourced
    servo_damping_ratio: float
    armature_kg_m2: Sourced
    shapes: tuple[LinkShape, ...] = ()


@dataclass(frozen=True, eq=False)
class Flange:
    """The tool flange: its frame in the last D-H frame, and its standard."""

    description: str
    in_last_frame: FloatArray


@dataclass(frozen=True, eq=False)
class Solution:
    """One joint vector (degrees) for a pose, with what the caller should know
    (a singularity, a free joint that was chosen)."""

    joints_deg: FloatArray
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Solutions:
    """Every joint vector within the limits that puts the flange at a pose."""

    all: tuple[FloatArray, ...]
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Approach:
    """The reachable pose nearest a target: the joints, the pose they give,
    and how far it is from the target (mm, and degrees of rotation)."""

    joints_deg: FloatArray
    pose: FloatArray
    residual_mm: float
    residual_deg: float
    warnings: tuple[str, ...] = field(default=())

    @property
    def reached(self) -> bool:
        return self.residual_mm <= 1e-6 and self.residual_deg <= 1e-6


@runtime_checkable
class Robot(Protocol):
    """An arm, as the compiler, the executor and the simulator see it."""

    @property
    def kind(self) -> str:
        """The `[robot] kind` it is registered under, e.g. "ur5e"."""
        ...

    @property
    def name(self) -> str:
        """The arm's name for people, e.g. "UR5e"."""
        ...

    @property
    def joint_names(self) -> tuple[str, ...]: ...

    @property
    def joint_count(self) -> int: ...

    @property
    def joint_limits_deg(self) -> tuple[tuple[float, float], ...]:
        """Each joint's own range; joint_violations() may check more (coupled limits)."""
        ...

    @property
    def joint_speed_limits_deg_s(self) -> Sourced: ...

    @property
    def max_tip_speed_mm_s(self) -> float: ...

    @property
    def flange(self) -> Flange: ...

    @property
    def home_joints_deg(self) -> FloatArray: ...

    @property
    def body(self) -> BodyData: ...

    def forward(self, joints_deg: npt.ArrayLike) -> FloatArray:
        """The flange pose in {B} (4×4, mm) at these joints (degrees)."""
        ...

    def inverse(self, pose: npt.ArrayLike) -> Solutions:
        """Every solution within the limits; raises Unreachable if there is none."""
        ...

    def nearest(self, pose: npt.ArrayLike, current_joints_deg: npt.ArrayLike) -> Solution:
        """The solution nearest the current joints; raises Unreachable if there is none."""
        ...

    def move_joints(self, pose: npt.ArrayLike, current_joints_deg: npt.ArrayLike) -> Solution:
        """Where a move to `pose` from the current joints ends (the executor's and the checks'
        rule: nearest(), or a robot's own, e.g. the UR5e keeps its arm configuration)."""
        ...

    def closest_reachable(self, pose: npt.ArrayLike, current_joints_deg: npt.ArrayLike) -> Approach:
        """The pose nearest `pose` the arm can take from near the current joints."""
        ...

    def joint_violations(self, joints_deg: npt.ArrayLike) -> list[Violation]:
        """Every limit these joints break (empty when they are within them all)."""
        ...


def finite_vector(values: npt.ArrayLike, n: int, what: str) -> FloatArray:
    """`values` as n finite floats, or ValueError (not Unreachable) saying what is wrong."""
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.shape != (n,):
        raise ValueError(f"{what} needs {n} values, got {v.size}")
    if not np.isfinite(v).all():          # the method: np.all's wrapper costs more than the test, per cycle
        raise ValueError(f"{what} must be finite numbers")
    return v


def finite_pose(pose: npt.ArrayLike) -> FloatArray:
    """`pose` as a finite rigid 4×4 transform, or ValueError."""
    t = np.asarray(pose, dtype=float)
    if t.shape != (4, 4) or not np.isfinite(t).all():
        raise ValueError("a pose must be a finite 4x4 matrix")
    r = t[:3, :3]
    if (np.max(np.abs(r.T @ r - np.eye(3))) > 1e-6 or np.linalg.det(r) < 0.0
            or np.max(np.abs(t[3] - (0.0, 0.0, 0.0, 1.0))) > 0.0):
        raise ValueError("a pose's rotation must be orthonormal and right-handed, its last row 0 0 0 1")
    return t


def joint_distance(a: FloatArray, b: FloatArray) -> float:
    """How far apart two joint vectors are: Euclidean, in degrees."""
    return float(np.linalg.norm(a - b))


class RobotBase:
    """Nearest solution, nearest reachable pose and box limits, from the
    subclass's forward(), inverse() and data. Subclasses set `kind`, `name`,
    `joint_names`, `joint_limits_deg`, `joint_speed_limits_deg_s`,
    `max_tip_speed_mm_s`, `flange`, `home_joints_deg` and `body`."""

    kind: str
    name: str
    joint_names: tuple[str, ...]
    joint_limits_deg: tuple[tuple[float, float], ...]
    joint_speed_limits_deg_s: Sourced
    max_tip_speed_mm_s: float
    flange: Flange
    home_joints_deg: FloatArray
    body: BodyData

    @property
    def joint_count(self) -> int:
        return len(self.joint_names)

    def forward(self, joints_deg: npt.ArrayLike) -> FloatArray:
        raise NotImplementedError

    def inverse(self, pose: npt.ArrayLike) -> Solutions:
        raise NotImplementedError

    def joint_violations(self, joints_deg: npt.ArrayLike) -> list[Violation]:
        q = finite_vector(joints_deg, self.joint_count, "joints")
        out = []
        for name, value, (lo, hi) in zip(self.joint_names, q, self.joint_limits_deg):
            if not lo - ANGLE_EPS_DEG <= value <= hi + ANGLE_EPS_DEG:
                out.append(Violation(name, float(value), lo, hi, "°"))
        return out

    def nearest(self, pose: npt.ArrayLike, current_joints_deg: npt.ArrayLike) -> Solution:
        current = finite_vector(current_joints_deg, self.joint_count, "current joints")
        found = self.inverse(pose)
        best = min(found.all, key=lambda q: joint_distance(q, current))
        return Solution(best, found.warnings)

    def move_joints(self, pose: npt.ArrayLike, current_joints_deg: npt.ArrayLike) -> Solution:
        return self.nearest(pose, current_joints_deg)

    def closest_reachable(self, pose: npt.ArrayLike, current_joints_deg: npt.ArrayLike) -> Approach:
        target = finite_pose(pose)
        current = finite_vector(current_joints_deg, self.joint_count, "current joints")
        try:
            sol = self.nearest(target, current)
        except Unreachable:
            q = self._nearest_by_search(target, current)
            reached = self.forward(q)
            mm, deg = pose_error(target, reached)
            return Approach(q, reached, mm, deg, ("the pose is out of reach: this is the nearest "
                                                  "pose the arm takes from the current joints",))
        reached = self.forward(sol.joints_deg)
        mm, deg = pose_error(target, reached)
        return Approach(sol.joints_deg, reached, mm, deg, sol.warnings)


    def _nearest_by_search(self, target: FloatArray, current: FloatArray) -> FloatArray:
        """Damped least squares from the current joints, and from the solution
        for the target pulled toward the base until it is reachable (which
        puts the arm on the right side when the current joints are far from
        it): the better of the two."""
        starts = [current]
        for fraction in np.linspace(0.95, 0.05, 19):
            pulled = target.copy()
            pulled[:3, 3] *= fraction
            try:
                starts.append(self.nearest(pulled, current).joints_deg)
                break
            except Unreachable:
                continue
        found = [damped_least_squares(self, target, q) for q in starts]
        return min(found, key=lambda q: float(np.sum(np.square(_pose_residual(target, self.forward(q))))))


# Weight of one radian of orientation error against 1 mm of position error in
# the nearest-reachable search: a 100 mm lever.
_ROTATION_LEVER_MM = 100.0


def damped_least_squares(robot: Robot, target: FloatArray, start: FloatArray,
                         iterations: int = 300) -> FloatArray:
    """Joints (within the limits) whose flange pose is locally nearest `target`,
    searched from `start` by damped least squares on a numerical Jacobian; a
    step that would break a limit is halved until it does not."""
    q = np.array(start, dtype=float)
    if robot.joint_violations(q):
        q = np.array([min(max(v, lo), hi) for v, (lo, hi) in zip(q, robot.joint_limits_deg)])
    lam = 1.0

    def residual(joints: FloatArray) -> FloatArray:
        return _pose_residual(target, robot.forward(joints))

    r = residual(q)
    cost = float(r @ r)
    h = 1e-6
    for _ in range(iterations):
        jac = np.column_stack([(residual(q + h * e) - r) / h for e in np.eye(q.size)])
        step = -np.linalg.solve(jac.T @ jac + lam * np.eye(q.size), jac.T @ r)
        improved = False
        for _halving in range(30):
            trial = q + step
            if not robot.joint_violations(trial):
                rt = residual(trial)
                ct = float(rt @ rt)
                if ct < cost:
                    q, r, cost, improved = trial, rt, ct, True
                    break
            step = step / 2.0
        if not improved or float(np.max(np.abs(step))) < 1e-12:
            break
        lam = max(lam / 3.0, 1e-9)
    return q


def _pose_residual(target: FloatArray, pose: FloatArray) -> FloatArray:
    """(position error mm, rotation error as a rotation vector × lever)."""
    rotvec = rotvec_from_matrix(target[:3, :3].T @ pose[:3, :3])
    return np.concatenate([pose[:3, 3] - target[:3, 3], _ROTATION_LEVER_MM * rotvec])
