"""Homogeneous transforms for the frames of thesis §4.2 (mm, degrees).

A `Frame` is a pose given as xyz (mm) and roll/pitch/yaw (degrees) with
R = Rz(yaw) · Ry(pitch) · Rx(roll), the RPY convention of eq. 4.30.
"""
from __future__ import annotations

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
    r = t[:3, :3]
    out = np.eye(4)
    out[:3, :3] = r.T
    out[:3, 3] = -r.T @ t[:3, 3]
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
        return transform(self.xyz_mm, rpy_matrix(*self.rpy_deg))


def hand_roll_pitch(rotation: np.ndarray) -> tuple[float, float, float]:
    """Roll α and pitch β of a hand rotation for the 5-DOF SIR-1 (eq. 4.31–4.32, γ = 0).

    Returns (roll_deg, pitch_deg, residual): residual is how far (in degrees) the
    rotation is from one with γ = 0, i.e. from what a 5-DOF arm can take.
    """
    n, o, a = rotation[:, 0], rotation[:, 1], rotation[:, 2]
    alpha = np.degrees(np.arctan2(-o[0], o[1]))
    beta = np.degrees(np.arctan2(-n[2], a[2]))
    alpha, beta = _wrap(alpha), _wrap(beta)
    rebuilt = rot_z(alpha) @ rot_y(beta)
    cos_err = np.clip((np.trace(rebuilt.T @ rotation) - 1.0) / 2.0, -1.0, 1.0)
    return float(alpha), float(beta), float(np.degrees(np.arccos(cos_err)))


def _wrap(deg: float) -> float:
    """An angle in (-180°, 180°], so that a hand pointing down reads pitch 180, not -180."""
    w = (deg + 180.0) % 360.0 - 180.0
    return 180.0 if w <= -180.0 + 1e-9 else w + 0.0
