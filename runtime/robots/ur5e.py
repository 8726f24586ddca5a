"""The Universal Robots UR5e: D-H forward kinematics and closed-form inverse
kinematics with all eight branches and their ±360° aliases.

The numbers live in ur5e.toml (UR's published D-H table, ranges, speeds,
masses); this module holds the arm's structure, which the closed form relies
on and load_ur5e checks: twists 90°, 0, 0, 90°, −90°, 0; a1 = a4 = a5 = a6 = 0;
d2 = d3 = 0; no joint offsets. Joint angles are the D-H θ1..θ6 in degrees,
A_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i); the pose is the flange (D-H frame 6)
in the base frame, mm.

Inverse kinematics (the usual UR closed form, e.g. Hawkins 2013, derived
again here for these frames):
    wrist centre p5 = p − d6·z6 (the flange's z axis z6 = a).
    θ1 = atan2(p5y, p5x) ± atan2(√(r² − d4²), d4) + 90°,  r = |p5| in xy:
         the two SHOULDER branches (left / right).
    z1 = (sin θ1, −cos θ1, 0), the axis of joints 2, 3, 4:
    θ5 = ±atan2(√((a·x1)² + a_z²), a·z1): the two WRIST branches.
    θ6 = atan2(−o·z1 / s5, n·z1 / s5).
    T14 = A1⁻¹ · T · A6⁻¹ · A5⁻¹; the point p3 = p14 − d4·z1 is a planar
    two-link problem in frame 1: θ3 = ±atan2(s3, c3), the two ELBOW
    branches, θ2 = atan2(p3y, p3x) − atan2(a3 s3, a2 + a3 c3), and
    θ4 = atan2 of T14's x axis − θ2 − θ3.
Every angle comes from atan2 of square roots of clamped non-negative
numbers, so no pose gives a NaN; what is out of reach raises Unreachable.

Singularities (each gives fewer, merged solutions and a warning, never NaN):
    wrist     θ5 = 0 or 180°: the axes of joints 2, 3, 4 and 6 are parallel,
              so the arm can move through a one-parameter family of
              solutions. The two wrist branches merge; θ6 is chosen and
              θ2, θ3, θ4 solved for it: inverse() takes θ6 = 0, nearest()
              leaves θ6 where it is.
    shoulder  the wrist centre on the cylinder of radius d4 about the base
              axis (r = d4): the two shoulder branches merge into one; closer
              to the axis than d4 is out of reach.
    elbow     the arm stretched (θ3 = 0): elbow up and down merge.
Near a singularity the solutions are exact but joints move far for a small
pose change; the benchmark (python -m runtime.robots.bench) keeps away.
"""
from __future__ import annotations

import functools
import itertools
import math
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import numpy.typing as npt

from .base import (BodyData, DHLink, FloatArray, Flange, LinkShape, RobotBase, RobotDataError,
                   Solution, Solutions, Sourced, Unreachable, finite_pose, finite_vector,
                   raise_violations)
from .data import load_robot_data, read_robot_toml

JOINT_NAMES = ("BASE", "SHOULDER", "ELBOW", "WRIST 1", "WRIST 2", "WRIST 3")
_TWISTS_DEG = (90.0, 0.0, 0.0, 90.0, -90.0, 0.0)
_ZERO_A = (0, 3, 4, 5)          # a1, a4, a5, a6 = 0
_ZERO_D = (1, 2)                # d2, d3 = 0

# Below these the branches are taken to have merged (a singularity). Taking
# sin θ5 = 0 turns the flange by up to that angle (1e-9 rad); at the shoulder
# and the elbow the pose is insensitive to the merged angle to first order,
# so their looser thresholds move the flange by ~1e-12 mm.
_SINGULAR_WRIST_SIN = 1e-9      # sin θ5
_SINGULAR_ELBOW_SIN = 1e-6      # sin θ3
_SINGULAR_MM = 1e-6             # √(r² − d4²)
_REACH_SLACK_MM = 1e-9          # rounding allowed at the edge of the workspace
_SAME_DEG = 1e-7                # two solutions closer than this are one


def dh_transform(theta_rad: float, link: DHLink) -> FloatArray:
    """A_i = Rz(θ)·Tz(d)·Tx(a)·Rx(α)."""
    al = math.radians(link.alpha_deg)
    return _dh(theta_rad, math.cos(al), math.sin(al), link.a_mm, link.d_mm)


def _dh(theta_rad: float, ca: float, sa: float, a: float, d: float) -> FloatArray:
    ct, st = math.cos(theta_rad), math.sin(theta_rad)
    return np.array([[ct, -st * ca, st * sa, a * ct],
                     [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])


def _wrap_rad(x: float) -> float:
    """Into (−π, π]."""
    return x - 2.0 * math.pi * math.ceil((x - math.pi) / (2.0 * math.pi))


def _new_solution(q: tuple, found: list) -> bool:
    """q is not within _SAME_DEG of every joint of any solution found (one merged by a singularity)."""
    for other in found:
        for x, y in zip(q, other):
            if abs(x - y) >= _SAME_DEG:
                break
        else:
            return False
    return True


class Ur5e(RobotBase):
    """The UR5e built from the data in ur5e.toml."""

    kind = "ur5e"

    def __init__(self, data: dict[str, Any], source: str = "ur5e.toml"):
        self.source = source
        load_robot_data(self._load, data, source)

    # ------------------------------------------------------------ data
    def _load(self, data: dict[str, Any]) -> None:
        src = self.source
        self.name = str(data.get("name", "UR5e"))
        rows = data["links"]
        if [str(r["joint"]) for r in rows] != list(JOINT_NAMES):
            raise RobotDataError(f"{src}: [[links]] must be {', '.join(JOINT_NAMES)} in that order")
        links = tuple(DHLink(float(r["a_mm"]), float(r["alpha_deg"]), float(r["d_mm"])) for r in rows)
        for i, link in enumerate(links):
            if (link.alpha_deg != _TWISTS_DEG[i] or (i in _ZERO_A and link.a_mm != 0.0)
                    or (i in _ZERO_D and link.d_mm != 0.0)):
                raise RobotDataError(
                    f"{src}: link {i + 1} ({link}) does not have the UR structure the closed-form "
                    "kinematics assume (twists 90, 0, 0, 90, -90, 0; only a2, a3, d1, d4, d5, d6 non-zero)")
        if links[1].a_mm == 0.0 or links[2].a_mm == 0.0 or links[3].d_mm <= 0.0 or links[5].d_mm == 0.0:
            raise RobotDataError(f"{src}: a2, a3 and d6 must be non-zero and d4 positive")
        self.links = links
        self.joint_names = JOINT_NAMES
        limits = []
        for r in rows:
            lo, hi = (float(v) for v in r["range_deg"])
            if not lo < hi:
                raise RobotDataError(f"{src}: {r['joint']}: range_deg must be [low, high]")
            limits.append((lo, hi))
        self.joint_limits_deg = tuple(limits)
        self.joint_speed_limits_deg_s = Sourced(
            tuple(float(r["speed_deg_s"]) for r in rows), "UR5e datasheet", False)
        self.max_tip_speed_mm_s = float(data["max_tip_speed_mm_s"])
        self.flange = Flange(str(data["flange"]["description"]), np.eye(4))
        self.home_joints_deg = finite_vector(data["home"]["joints_deg"], 6, f"{src}: [home] joints_deg")
        if self.joint_violations(self.home_joints_deg):
            raise RobotDataError(f"{src}: [home] is beyond a joint limit")
        servo = data["servo"]
        assumed = bool(servo["assumed"])
        self.body = BodyData(
            links=links,
            masses_kg=Sourced(tuple(float(r["mass_kg"]) for r in rows), "UR D-H article", False),
            centres_of_mass_mm=tuple(
                (float(r["com_mm"][0]), float(r["com_mm"][1]), float(r["com_mm"][2])) for r in rows),
            servo_stiffness_nm_rad=Sourced(tuple(float(v) for v in servo["stiffness_nm_rad"]),
                                           str(servo["source"]), assumed),
            servo_damping_ratio=float(servo["damping_ratio"]),
            armature_kg_m2=Sourced(tuple(float(v) for v in servo["armature_kg_m2"]),
                                   str(servo["armature_source"]), True),
            shapes=tuple(_shape(r, src) for r in data.get("shapes", ())))
        if len(self.body.servo_stiffness_nm_rad.values) != 6 or len(self.body.armature_kg_m2.values) != 6:
            raise RobotDataError(f"{src}: [servo] needs 6 stiffness and 6 armature values")
        self._d1, self._a2, self._a3 = links[0].d_mm, links[1].a_mm, links[2].a_mm
        self._d4, self._d5, self._d6 = links[3].d_mm, links[4].d_mm, links[5].d_mm

    @property
    def reach_mm(self) -> float:
        """Farthest the wrist centre gets from the shoulder (arm stretched)."""
        return abs(self._a2) + abs(self._a3)

    # ------------------------------------------------------ kinematics
    def forward(self, joints_deg: npt.ArrayLike) -> FloatArray:
        q = np.radians(finite_vector(joints_deg, 6, "joints"))
        t = np.eye(4)
        for theta, (ca, sa, a, d) in zip(q.tolist(), self._dh_constants):
            t = t @ _dh(theta, ca, sa, a, d)
        return t

    @functools.cached_property
    def _dh_constants(self) -> tuple[tuple[float, float, float, float], ...]:
        """Each link's cos α, sin α, a and d: what dh_transform computes of them on every call."""
        out = []
        for link in self.links:
            al = math.radians(link.alpha_deg)
            out.append((math.cos(al), math.sin(al), link.a_mm, link.d_mm))
        return tuple(out)

    def inverse(self, pose: npt.ArrayLike) -> Solutions:
        """Every branch and every ±360° alias within the joint limits."""
        branches, warnings = self._branches(finite_pose(pose), wrist_hint_rad=0.0)
        found = [q for b in branches for q in self._aliases(b)]
        if not found:
            self._none_within_limits(branches)
        return Solutions(tuple(found), warnings)

    def nearest(self, pose: npt.ArrayLike, current_joints_deg: npt.ArrayLike) -> Solution:
        current = finite_vector(current_joints_deg, 6, "current joints")
        return self._nearest_of(pose, current, None)

    def move_joints(self, pose: npt.ArrayLike, current_joints_deg: npt.ArrayLike) -> Solution:
        """Where a move to `pose` ends: the nearest solution on the arm's present shoulder and
        elbow branches (the wrist branch free), as an industrial controller keeps a move's arm
        configuration (Stäubli's `config` with ssame/esame, ABB's ConfJ): the plain nearest
        solution can be the other shoulder when the wrist 3 has half a turn to go, and the
        joint-interpolated sweep to it swings the whole arm over the base (flip_over.tal: the
        elbow came down on LOCPIN1). A pose the present configuration cannot take raises
        Unreachable naming the branch it would need; the arm never changes branch on its own."""
        current = finite_vector(current_joints_deg, 6, "current joints")
        keep = self.configuration(current)
        try:
            return self._nearest_of(pose, current, keep)
        except Unreachable:
            other = self._nearest_of(pose, current, None)        # raises when no branch reaches it
            raise Unreachable(f"the pose needs {self._branch_words(self.configuration(other.joints_deg), keep)} "
                              f"(the nearest solution is {_joints_text(other.joints_deg)}); the {self.name} "
                              "keeps its shoulder and elbow branches in a move: plan a via pose the "
                              "present branches reach, or start from the other branch") from None

    def configuration(self, joints_deg: npt.ArrayLike) -> tuple[int, int]:
        """(shoulder, elbow) branch of these joints, each +1 or −1, 0 where the two are one
        (a singularity). Shoulder +1: θ1 = ψ + φ + 90° of the closed form (home's branch): the
        wrist centre behind frame 1's x axis, x1·p5 = a2 c2 + a3 c23 + d5 s234 < 0; elbow: the
        sign of θ3 (home: +)."""
        t2, t3, t4 = (math.radians(float(v)) for v in np.asarray(joints_deg, float)[1:4])
        x = self._a2 * math.cos(t2) + self._a3 * math.cos(t2 + t3) + self._d5 * math.sin(t2 + t3 + t4)
        s3 = math.sin(t3)
        return (0 if abs(x) < _SINGULAR_MM else (1 if x < 0 else -1),
                0 if abs(s3) < _SINGULAR_ELBOW_SIN else (1 if s3 > 0 else -1))

    @staticmethod
    def _branch_words(need: tuple[int, int], have: tuple[int, int]) -> str:
        words = [what for what, n, h in zip(("the other shoulder branch", "the other elbow branch"), need, have)
                 if n and h and n != h]
        return " and ".join(words) or "another branch"

    def _nearest_of(self, pose: npt.ArrayLike, current: FloatArray, keep: tuple[int, int] | None) -> Solution:
        branches, warnings = self._branches(finite_pose(pose), wrist_hint_rad=math.radians(current[5]),
                                            as_lists=True, keep=keep)
        # The distance is a sum over joints and the limits are per joint, so
        # each joint's alias is chosen on its own. The inner loop of every
        # Cartesian move (500 times a simulated second on the UR5e): plain
        # floats, and a branch is left as soon as its partial sum of squares
        # is no better than the best (the sum only grows: the same choice).
        cur = current.tolist()
        best: list[float] | None = None
        best_cost = math.inf
        bounds = self._alias_bounds
        for branch in branches:
            cost = 0.0
            pick = []
            for v, c, (lo, hi) in zip(branch, cur, bounds):
                near, gap = math.nan, math.inf
                for x in (v, v + 360.0, v - 360.0):
                    if lo <= x <= hi and abs(x - c) < gap:
                        near, gap = x, abs(x - c)
                if gap == math.inf:
                    break
                pick.append(near)
                cost += gap * gap
                if cost >= best_cost:
                    break
            else:
                if cost < best_cost:
                    best, best_cost = pick, cost
        if best is None:
            self._none_within_limits([np.array(b) for b in branches])
        return Solution(np.array(best), warnings)

    @functools.cached_property
    def _alias_bounds(self) -> tuple[tuple[float, float], ...]:
        """Each joint's limits widened by the 1e-9° of rounding an alias may be off by."""
        return tuple((lo - 1e-9, hi + 1e-9) for lo, hi in self.joint_limits_deg)

    def _none_within_limits(self, branches: list[FloatArray]) -> NoReturn:
        """Unreachable, naming the limits the first branch breaks."""
        raise_violations(self.joint_violations(branches[0]))
        raise Unreachable("no solution is within the joint limits")

    def _branches(self, t: FloatArray, wrist_hint_rad: float, as_lists: bool = False,
                  keep: tuple[int, int] | None = None) -> tuple[list, tuple[str, ...]]:
        """The up to eight closed-form solutions (degrees, each in (−180°, 180°]),
        merged where a singularity makes two the same, and the warnings: arrays, or
        tuples of floats with `as_lists`; with `keep` (configuration()), only those on
        its shoulder and elbow branches (a merged one is on both). Plain floats: this
        is the inner loop of every Cartesian move."""
        d1, d4, d5, d6, a2, a3 = self._d1, self._d4, self._d5, self._d6, self._a2, self._a3
        (nx, ox, ax, px), (ny, oy, ay, py), (nz, oz, az, pz) = t[:3].tolist()
        wx, wy, wz = px - d6 * ax, py - d6 * ay, pz - d6 * az          # wrist centre p5
        r = math.hypot(wx, wy)
        if r < d4 - _REACH_SLACK_MM:
            raise Unreachable(f"the wrist centre is {r:.1f} mm from the base axis; the {self.name} "
                              f"cannot bring it closer than d4 = {d4:g} mm")
        side = math.sqrt(max(0.0, (r - d4) * (r + d4)))
        warnings: list[str] = []
        psi = math.atan2(wy, wx)
        if side < _SINGULAR_MM:
            warnings.append("shoulder singularity: the wrist centre is on the cylinder of radius "
                            f"d4 = {d4:g} mm about the base axis; the two shoulder branches are one")
            shoulders = [psi + math.pi / 2.0]
        else:
            phi = math.atan2(side, d4)
            shoulders = [psi + phi + math.pi / 2.0, psi - phi + math.pi / 2.0]
            if keep is not None and keep[0]:
                shoulders = [shoulders[0 if keep[0] > 0 else 1]]
        longest, shortest = abs(a2) + abs(a3), abs(abs(a2) - abs(a3))

        out: list[tuple[float, ...]] = []
        too_far: list[float] = []          # the elbow span each missed branch would need
        too_near: list[float] = []
        for t1 in shoulders:
            s1, c1 = math.sin(t1), math.cos(t1)
            # frame 1: x1 = (c1, s1, 0), y1 = (0, 0, 1), z1 = (s1, −c1, 0) = joints 2-4's axis
            c5 = ax * s1 - ay * c1
            s5_abs = math.hypot(ax * c1 + ay * s1, az)
            if s5_abs < _SINGULAR_WRIST_SIN:
                wrists = [(0.0 if c5 > 0.0 else math.pi, _wrap_rad(wrist_hint_rad))]
                if not any(w.startswith("wrist") for w in warnings):
                    warnings.append(f"wrist singularity: θ5 = {0 if c5 > 0.0 else 180}°, the axes "
                                    "of joints 2, 3, 4 and 6 are parallel and one joint is free; "
                                    f"θ6 = {math.degrees(_wrap_rad(wrist_hint_rad)):g}° was chosen")
            else:
                n1, o1 = nx * s1 - ny * c1, ox * s1 - oy * c1              # n·z1, o·z1
                wrists = [(math.atan2(s5, c5), math.atan2(-o1 / s5, n1 / s5))
                          for s5 in (s5_abs, -s5_abs)]
            for t5, t6 in wrists:
                s5, c5w, s6, c6 = math.sin(t5), math.cos(t5), math.sin(t6), math.cos(t6)
                # z4 = −y5 = −(s6 n + c6 o);  x4 = c5 x5 − s5 z5, x5 = c6 n − s6 o, z5 = a
                z4 = (-(s6 * nx + c6 * ox), -(s6 * ny + c6 * oy), -(s6 * nz + c6 * oz))
                x4 = (c5w * (c6 * nx - s6 * ox) - s5 * ax, c5w * (c6 * ny - s6 * oy) - s5 * ay,
                      c5w * (c6 * nz - s6 * oz) - s5 * az)
                # origin of frame 4 = p5 − d5·z4, in frame 1; its z1 part is d4 (p3 = p4 − d4·z1)
                qx, qy, qz = wx - d5 * z4[0], wy - d5 * z4[1], wz - d5 * z4[2] - d1
                u, v = qx * c1 + qy * s1, qz
                rho = math.hypot(u, v)
                if rho > longest + _REACH_SLACK_MM:
                    too_far.append(rho)
                    continue
                if rho < shortest - _REACH_SLACK_MM:
                    too_near.append(rho)
                    continue
                c3 = (rho * rho - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
                s3_abs = math.sqrt(max(0.0, (longest - rho) * (longest + rho)
                                       * (rho - shortest) * (rho + shortest))) / (2.0 * abs(a2 * a3))
                elbows = (s3_abs,) if s3_abs < _SINGULAR_ELBOW_SIN else (s3_abs, -s3_abs)
                if len(elbows) == 2 and keep is not None and keep[1]:
                    elbows = (keep[1] * s3_abs,)
                if len(elbows) == 1 and not any(w.startswith("elbow") for w in warnings):
                    warnings.append("elbow singularity: the arm is stretched (θ3 = 0); "
                                    "elbow up and down are one")
                t234 = math.atan2(x4[2], x4[0] * c1 + x4[1] * s1)
                for s3 in elbows:
                    t3 = math.atan2(s3, c3)
                    t2 = math.atan2(v, u) - math.atan2(a3 * s3, a2 + a3 * c3)
                    q = (math.degrees(_wrap_rad(t1)), math.degrees(_wrap_rad(t2)),
                         math.degrees(_wrap_rad(t3)), math.degrees(_wrap_rad(t234 - t2 - t3)),
                         math.degrees(_wrap_rad(t5)), math.degrees(_wrap_rad(t6)))
                    if _new_solution(q, out):
                        out.append(q)
        if not out:
            if too_far:
                raise Unreachable(f"out of reach: joint 2 to joint 4 would span {min(too_far):.1f} mm; "
                                  f"the {self.name}'s upper arm and forearm reach {longest:.1f} mm")
            raise Unreachable(f"too close: joint 2 to joint 4 would span {max(too_near):.1f} mm; the "
                              f"{self.name}'s arm cannot fold closer than {shortest:.1f} mm")
        return (out if as_lists else [np.array(q) for q in out]), tuple(warnings)

    def _aliases(self, q: FloatArray) -> list[FloatArray]:
        """q with each joint also shifted by ±360° where its range allows, within all limits."""
        choices = []
        for v, (lo, hi) in zip(q.tolist(), self.joint_limits_deg):
            vals = [v + k for k in (0.0, 360.0, -360.0) if lo - 1e-9 <= v + k <= hi + 1e-9]
            if not vals:
                return []
            choices.append(vals)
        return list(np.array(list(itertools.product(*choices))))


def _joints_text(q: FloatArray) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in q) + ")°"


def _shape(r: dict[str, Any], src: str) -> LinkShape:
    """One [[shapes]] row: a link's solid for contact."""
    link, kind, radius = int(r["link"]), str(r["kind"]), float(r["radius_mm"])
    if not 1 <= link <= len(JOINT_NAMES) or kind not in ("capsule", "cylinder") or not radius > 0:
        raise RobotDataError(f"{src}: [[shapes]] {r.get('name')!r}: link 1..6, kind capsule or cylinder, "
                             "radius_mm > 0")
    a, b = (finite_vector(r[k], 3, f"{src}: [[shapes]] {k}") for k in ("from_mm", "to_mm"))
    return LinkShape(link, str(r["name"]), kind, (float(a[0]), float(a[1]), float(a[2])),
                     (float(b[0]), float(b[1]), float(b[2])), radius)


def load_ur5e(path: str | Path | None = None) -> Ur5e:
    """Load the UR5e from a TOML file (default: the ur5e.toml beside this module)."""
    data, source = read_robot_toml(__package__ or "runtime.robots", "ur5e.toml", path)
    return Ur5e(data, source)


@functools.lru_cache(maxsize=1)
def default_robot() -> Ur5e:
    """The UR5e of the packaged ur5e.toml, loaded once (the `tal.robots` entry point)."""
    return load_ur5e()
