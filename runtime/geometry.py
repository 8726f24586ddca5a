"""Homogeneous transforms for the frames of thesis §4.2 (mm, degrees).

A `Frame` is a pose given as xyz (mm) and roll/pitch/yaw (degrees) with
R = Rz(yaw) · Ry(pitch) · Rx(roll), the RPY convention of eq. 4.30.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np


def rot_x(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def transform(xyz=(0.0, 0.0, 0.0), rotation=None) -> np.ndarray:
    t = np.eye(4)
    if rotation is not None:
        t[:3, :3] = rotation
    t[:3, 3] = xyz
    return t


def inverse(t: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform: (R, p) -> (Rᵀ, -Rᵀp)."""
    rt = t[:3, :3].T
    out = np.zeros((4, 4))
    out[:3, :3] = rt
    out[:3, 3] = -(rt @ t[:3, 3])
    out[3, 3] = 1.0
    return out


def translate(x=0.0, y=0.0, z=0.0) -> np.ndarray:
    return transform((x, y, z))


FLIP = transform(rotation=rot_x(180.0))
"""Turns a side frame to face its mate: z out of one part is z into the other."""


@dataclass(frozen=True)
class Frame:
    xyz_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def matrix(self) -> np.ndarray:
        return _frame_matrix(tuple(self.xyz_mm), tuple(self.rpy_deg))


@functools.lru_cache(maxsize=4096)
def _frame_matrix(xyz, rpy) -> np.ndarray:
    m = transform(xyz, rpy_matrix(*rpy))
    m.flags.writeable = False     # shared by every caller: nobody may change it
    return m


def hand_roll_pitch(rotation: np.ndarray) -> tuple[float, float, float]:
    """Roll α and pitch β of a hand rotation for the 5-DOF SIR-1 (eq. 4.31–4.32, γ = 0).

    Returns (roll_deg, pitch_deg, residual): residual is the γ (degrees) the
    rotation would need, i.e. how far it is from what a 5-DOF arm can take.
    With R = Rz(α)·Ry(β)·Rx(γ) the orientation vector's z is o_z = cos β · sin γ,
    so γ = 0 exactly when o_z = 0 (at β = ±90° any γ folds into α).
    """
    r = rotation.tolist()
    nz, ox, oy, oz, az = r[2][0], r[0][1], r[1][1], r[2][1], r[2][2]
    alpha = _wrap(math.degrees(math.atan2(-ox, oy)))
    beta = _wrap(math.degrees(math.atan2(-nz, az)))
    residual = math.degrees(math.asin(min(1.0, abs(oz))))
    return alpha, beta, residual


def _wrap(deg: float) -> float:
    """An angle in (-180°, 180°], so that a hand pointing down reads pitch 180, not -180."""
    w = (deg + 180.0) % 360.0 - 180.0
    return 180.0 if w <= -180.0 + 1e-9 else w + 0.0


def moved_in_frame(t: np.ndarray, dx: float, dy: float, dz: float, drx_deg: float = 0.0,
                   dry_deg: float = 0.0) -> np.ndarray:
    """A pose given in some frame, shifted by (dx, dy, dz) and turned about that frame's x and y
    axes through the pose's own origin (the peg tip stays where it is while it tilts)."""
    out = t.copy()
    if drx_deg or dry_deg:
        out[:3, :3] = rot_x(drx_deg) @ rot_y(dry_deg) @ out[:3, :3]
    out[:3, 3] += (dx, dy, dz)
    return out
