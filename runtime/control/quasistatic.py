"""A small quasi-static peg-in-hole contact model that implements MatingIO.

A fake for tests and for the bench when MuJoCo is not wanted - not the cell
simulator.  Each control cycle the robot's servo target (the commanded peg-tip
pose) moves; the peg, held through a compliant arm, settles where the arm
spring balances the contact forces.  Contacts are stiff penalty springs:

* the tip rim against the hole wall, the chamfer cone or the top face,
* the peg's side against the bore's top edge (where the chamfer ends) - with
  the rim contact this gives Whitney's two-point contact,
* the tip against the hole bottom.

Friction is Coulomb with a stiff elastic pre-slide (an anchor per contact,
slid back to the cone's edge when the force exceeds mu·N), along the wall and
the peg's axis, down the chamfer, and in the plane of the face.  Pushing a
peg tilted by more than C/mu into the bore squeezes it between the edge and
the wall until friction holds any push: it wedges, as eq. 3.2 says.

Units: mm, N, N·mm, radians inside; the wrench is reported in N and N·m.
State q = (x, y, z, rx, ry): tip position in {H} and small tilt angles.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .io import sensor_reading

_EZ = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class HoleGeometry:
    """Defaults: the thesis cell's operation 2 (§5.4.1) with its 1 mm 45° chamfer and μ = 0.5."""
    hole_d_mm: float = 25.460
    peg_d_mm: float = 25.427
    chamfer_w_mm: float = 1.0      # radial width of the chamfer
    chamfer_h_mm: float = 1.0      # its depth (w = h: 45°)
    hole_depth_mm: float = 40.0
    peg_length_mm: float = 45.0
    mu: float = 0.5


@dataclass(frozen=True)
class ArmCompliance:
    """The arm + gripper as springs about a compliance centre on the peg axis.

    A position-servoed arm with backlash (the SIR-1's joints 1 and 5, §5.4.2)
    is soft: a few N/mm at the tool."""
    lateral_n_mm: float = 5.0
    axial_n_mm: float = 20.0
    angular_nmm_rad: float = 2.0e4
    centre_mm: float = 0.0          # height of the compliance centre above the tip


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else v


class _Contact:
    __slots__ = ("kind", "side", "point", "normal", "delta", "mu")

    def __init__(self, kind, side, point, normal, delta, mu):
        self.kind, self.side = kind, side    # side: horizontal unit vector
        self.point, self.normal, self.delta, self.mu = point, normal, delta, mu


# Directions sampled around the rim and the edge; the best sample is refined
# by a parabola so the contact point moves smoothly.
_N_DIR = 48
_PHI = np.linspace(0.0, 2 * math.pi, _N_DIR, endpoint=False)
_COS, _SIN = np.cos(_PHI), np.sin(_PHI)


def _refine(values: np.ndarray, k: int) -> float:
    """Angle of the peak near sample k (parabola through its neighbours)."""
    a, b, c = values[k - 1], values[k], values[(k + 1) % _N_DIR]
    den = a - 2 * b + c
    off = 0.0 if not np.isfinite(den) or den >= -1e-15 else 0.5 * (a - c) / den
    return _PHI[k] + max(-0.5, min(0.5, off)) * (2 * math.pi / _N_DIR)


class QuasiStaticPegHole:
    """MatingIO over the quasi-static model.

    ``offset_mm`` and ``tilt_deg`` are the robot's unknown errors: the peg
    starts there while the robot believes it is on the hole axis."""

    def __init__(self, geometry: HoleGeometry = HoleGeometry(),
                 arm: ArmCompliance = ArmCompliance(), *,
                 offset_mm=(0.0, 0.0), tilt_deg=(0.0, 0.0),
                 start_height_mm: float = 1.0, cycle_s: float = 1 / 240,
                 contact_n_mm: float = 1.0e4, noise_n: float = 0.0,
                 seed: Optional[int] = None):
        self.g, self.arm = geometry, arm
        self.cycle_s = cycle_s
        self.k_n = contact_n_mm          # wall stiffness: 1 µm per 10 N
        self.k_t = contact_n_mm          # pre-slide stiffness of friction
        self.noise_n = noise_n
        self._rng = np.random.default_rng(seed)
        self._cone_cos = 1.0 / math.hypot(1.0, geometry.chamfer_w_mm / geometry.chamfer_h_mm)
        self.R = geometry.hole_d_mm / 2
        self.r = geometry.peg_d_mm / 2
        self.qc = np.array([offset_mm[0], offset_mm[1], start_height_mm,
                            math.radians(tilt_deg[0]), math.radians(tilt_deg[1])])
        self.q = self.qc.copy()
        self._slide: list = []          # (kind, side, elastic pre-slide in mm)
        self._M: np.ndarray | None = None   # stiffness kept for chord Newton
        self._M_sig: tuple[str, ...] = ()
        self._t = 0.0
        h = arm.centre_mm
        # Arm spring: energy 1/2 (J dq)^T K (J dq), J maps tip pose errors to
        # the compliance centre's displacement and the tilt errors.
        J = np.eye(5)
        J[0, 4], J[1, 3] = h, -h
        K = np.diag([arm.lateral_n_mm, arm.lateral_n_mm, arm.axial_n_mm,
                     arm.angular_nmm_rad, arm.angular_nmm_rad])
        self._K_arm = J.T @ K @ J
        self._force = np.zeros(3)       # on the hole, N
        self._moment = np.zeros(3)      # on the hole about the tip, N·mm
        self._settle()

    # -- MatingIO -------------------------------------------------------------
    def wrench(self) -> np.ndarray:
        f = self._force
        if self.noise_n:
            f = f + self._rng.normal(0.0, self.noise_n, 3)
        return sensor_reading(f, self._moment / 1000.0)

    def move(self, dx_mm, dy_mm, dz_mm, drx_deg=0.0, dry_deg=0.0) -> None:
        start = self.qc
        target = start + np.array([dx_mm, dy_mm, dz_mm,
                                   math.radians(drx_deg), math.radians(dry_deg)])
        self._t += self.cycle_s
        saved = (self.q, self._slide, self._M, self._M_sig)
        # Where the contact set changes abruptly one solve may not find the
        # equilibrium; then follow the command in finer sub-steps.
        for parts in (1, 4, 16):
            ok = True
            for k in range(1, parts + 1):
                self.qc = start + (target - start) * (k / parts)
                ok = self._settle() and ok
                if not ok and parts < 16:
                    break
            if ok or parts == 16:
                break
            self.q, self._slide, self._M, self._M_sig = saved
        self.qc = target

    def depth_mm(self) -> float:
        # The robot knows its commanded pose (steppers, open loop), not the
        # deflection of its own compliance nor its initial lateral error.
        return -self.qc[2]

    def time_s(self) -> float:
        return self._t

    # -- for tests ------------------------------------------------------------
    def true_depth_mm(self) -> float:
        return -self.q[2]

    def true_pose(self) -> np.ndarray:
        return self.q.copy()

    # -- the model ------------------------------------------------------------
    def _axis(self, q) -> np.ndarray:
        return _unit(np.array([math.tan(q[4]), -math.tan(q[3]), 1.0]))

    def _penetrations(self, z: np.ndarray, rho: np.ndarray) -> np.ndarray:
        """Penetration into the hole part of points at heights z and radii rho
        (-inf where free): the nearest of top face, chamfer cone, bore wall."""
        R, cw, ch = self.R, self.g.chamfer_w_mm, self.g.chamfer_h_mm
        d_face = np.where((rho > R + cw) & (z < 0.0), -z, np.inf)
        d_cham = np.where((z >= -ch) & (z < 0.0),
                          (rho - R - cw * (z + ch) / ch) * self._cone_cos, np.inf)
        d_wall = np.where(z < -ch, rho - R, np.inf)
        d = np.minimum(np.minimum(d_face, d_cham), d_wall)
        return np.where(np.isfinite(d), d, -np.inf)

    def _surface(self, x: np.ndarray):
        """(penetration, kind, normal onto the peg) for one point."""
        R, cw, ch = self.R, self.g.chamfer_w_mm, self.g.chamfer_h_mm
        z = float(x[2])
        rho = max(math.hypot(x[0], x[1]), 1e-12)
        ur = np.array([x[0] / rho, x[1] / rho, 0.0])
        best = (-math.inf, "", _EZ)
        if z >= 0.0:
            return best
        if rho > R + cw:
            best = (-z, "face", _EZ)
        if z >= -ch:
            d = (rho - R - cw * (z + ch) / ch) * self._cone_cos
            if best[1] == "" or d < best[0]:
                best = (d, "chamfer", (-ur + (cw / ch) * _EZ) * self._cone_cos)
        elif best[1] == "" or rho - R < best[0]:
            best = (rho - R, "wall", -ur)
        return best

    def _contacts(self, q) -> list:
        g = self.g
        p = q[:3]
        a = self._axis(q)
        R, r, ch = self.R, self.r, g.chamfer_h_mm
        # An orthonormal basis e1, e2 of the peg's cross-section.
        e1 = _unit(np.array([a[2], 0.0, -a[0]]))
        e2 = np.array([a[1] * e1[2] - a[2] * e1[1], a[2] * e1[0] - a[0] * e1[2],
                       a[0] * e1[1] - a[1] * e1[0]])
        out = []

        def peaks(values):
            """Samples that are local maxima with a positive value: each is a
            separate contact (the rim can touch the face and the chamfer at once)."""
            left, right = np.roll(values, 1), np.roll(values, -1)
            return np.flatnonzero((values > 0.0) & (values >= left) & (values > right))

        # The tip rim (bottom edge of the peg) against face, chamfer and wall.
        X = p + r * (_COS[:, None] * e1 + _SIN[:, None] * e2)
        delta = self._penetrations(X[:, 2], np.hypot(X[:, 0], X[:, 1]))
        # A flat contact (rim on the face) is a plateau; a nanometre's tilt
        # towards the tip's offset puts its one contact point mid-arc.
        off = math.hypot(p[0], p[1])
        if off > 1e-12:
            delta = delta + 1e-9 * (X[:, 0] * p[0] + X[:, 1] * p[1]) / (off * r)
        for k in peaks(delta):
            phi = _refine(delta, k)
            x = p + r * (math.cos(phi) * e1 + math.sin(phi) * e2)
            d, kind, n = self._surface(x)
            if d > 0.0:
                side = _unit(np.array([x[0], x[1], 0.0]))
                out.append(_Contact(kind, side, x, n, d, g.mu))
        zmin = float(np.min(X[:, 2]))
        if zmin < -g.hole_depth_mm:
            x = X[int(np.argmin(X[:, 2]))]
            out.append(_Contact("bottom", _EZ, x, _EZ, -g.hole_depth_mm - zmin, 0.0))

        # The peg's side against the bore's top edge (circle R at z = -ch).
        if p[2] < -ch:
            s0 = (-ch - p[2]) / a[2]
            if s0 <= g.peg_length_mm:
                A = p + s0 * a
                va = _COS * a[0] + _SIN * a[1]
                reach = _COS * A[0] + _SIN * A[1] + r * np.sqrt(1.0 + (va / a[2]) ** 2)
                # The side point must be above the tilted bottom face; below it
                # the rim makes the contact.
                on_side = s0 + r * va / np.sqrt(1.0 - va ** 2) >= 0.0
                dl = np.where(on_side, reach - R, -np.inf)
                for k in peaks(dl):
                    psi = _refine(dl, k)
                    v = np.array([math.cos(psi), math.sin(psi), 0.0])
                    d = float(A[0] * v[0] + A[1] * v[1]
                              + r * math.sqrt(1.0 + ((v @ a) / a[2]) ** 2) - R)
                    if d > 0.0:
                        outward = _unit(v - (v @ a) * a)
                        point = np.array([R * v[0], R * v[1], -ch])
                        out.append(_Contact("edge", v, point, -outward, d, g.mu))
        return out

    @staticmethod
    def _jacobian(point, tip) -> np.ndarray:
        """d(point)/dq for a point fixed to the peg: translation, then small
        rotations about x and y through the tip."""
        b = point - tip
        G = np.zeros((3, 5))
        G[:, :3] = np.eye(3)
        G[:, 3] = (0.0, -b[2], b[1])
        G[:, 4] = (b[2], 0.0, -b[0])
        return G

    def _friction(self, c: _Contact, G: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Friction force on the peg at contact c.

        The elastic pre-slide e (a tangential vector) carries over from the last
        equilibrium plus the peg's motion at the contact since then; beyond
        mu·N the contact slides and the force sits on the cone's edge."""
        n = c.normal
        e = self._previous_slide(c) + G @ (q - self._q_prev)
        e = e - (e @ n) * n
        ft = -self.k_t * e
        limit = c.mu * self.k_n * c.delta
        size = float(np.linalg.norm(ft))
        return ft if size <= limit else ft * (limit / size)

    def _previous_slide(self, c: _Contact) -> np.ndarray:
        """The pre-slide this contact had last cycle: same kind, nearby side."""
        for kind, side, e in self._slide:
            if kind == c.kind and side @ c.side > 0.7:
                return e
        return np.zeros(3)

    def _balance(self, q):
        """Net generalised force on the peg, the contacts and their forces on
        the peg."""
        Q = -self._K_arm @ (q - self.qc)
        contacts = self._contacts(q)
        forces = []
        for c in contacts:
            G = self._jacobian(c.point, q[:3])
            f = self.k_n * c.delta * c.normal
            if c.mu > 0.0:
                f = f + self._friction(c, G, q)
            forces.append(f)
            Q += G.T @ f
        return Q, contacts, forces

    _SCALE = np.array([1.0, 1.0, 1.0, 100.0, 100.0])   # rad -> ~mm at the rim

    def _stiffness(self, q, Q0) -> np.ndarray:
        """-dQ/dq by finite differences: the contact normals, lever arms and
        stick/slip all move with q, which an analytic form gets wrong."""
        K = np.empty((5, 5))
        for k in range(5):
            h = 1e-7 / self._SCALE[k]
            dq = np.zeros(5)
            dq[k] = h
            K[:, k] = (Q0 - self._balance(q + dq)[0]) / h
        return K

    def _settle(self) -> bool:
        """Newton iterations from the last equilibrium to the new one, with
        short steps so the peg follows its path instead of jumping to another
        equilibrium (the contact set changes along the way).  The stiffness is
        kept between cycles while the contact set stays the same (chord
        Newton): it is the costly part.  Returns whether it converged; if not,
        the state is the iterate with the smallest residual."""
        self._q_prev = q = self.q.copy()
        scale = self._SCALE
        max_step = 0.05                                      # mm (scaled)
        Q, contacts, forces = self._balance(q)
        best = (float(np.linalg.norm(Q / scale)), q, contacts, forces)
        converged = False
        self.iterations = 0
        for it in range(30):
            self.iterations += 1
            sig = tuple(c.kind for c in contacts)
            if not contacts:
                M = self._K_arm
            elif self._M is None or sig != self._M_sig or it >= 3:
                M = self._M = self._stiffness(q, Q)
                self._M_sig = sig
            else:
                M = self._M
            dq = np.linalg.solve(M, Q)
            big = float(np.max(np.abs(dq * scale))) / max_step
            if big > 1.0:
                dq = dq / big
            norm0 = float(np.linalg.norm(Q / scale))
            step = 1.0
            # Backtrack only when a step overshoots wildly: a strict descent
            # test would keep the peg from ever entering a contact.
            for _ in range(6):
                trial = self._balance(q + step * dq)
                if np.linalg.norm(trial[0] / scale) <= 10.0 * norm0 + 1.0:
                    break
                step *= 0.5
            q = q + step * dq
            Q, contacts, forces = trial
            res = float(np.linalg.norm(Q / scale))
            if res < best[0]:
                best = (res, q, contacts, forces)
            # Converged when the imbalance is far below a sensor count (0.1 N)
            # or the peg has stopped moving.
            if res < 1e-3 or np.max(np.abs(step * dq * scale)) < 1e-6:
                converged = True
                break
        if not converged:
            _, q, contacts, forces = best
        self.q = q
        # Commit: keep each contact's pre-slide; report the wrench on the hole.
        slide = []
        force = np.zeros(3)
        moment = np.zeros(3)
        for c, f in zip(contacts, forces):
            n = c.normal
            slide.append((c.kind, c.side, -(f - (f @ n) * n) / self.k_t))
            force -= f
            moment -= np.cross(c.point - q[:3], f)
        self._slide = slide
        self._force, self._moment = force, moment
        return converged
