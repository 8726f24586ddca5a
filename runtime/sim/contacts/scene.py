"""A standalone MuJoCo scene for one contact model, and constraint readings.

The physics options are the cell's (runtime/sim/settings.py), so that what a
model does here it does in the cell.
"""
from __future__ import annotations

import mujoco
import numpy as np

from runtime.sim import settings as S

MM = 1e-3


def to_m(t_mm: np.ndarray) -> np.ndarray:
    """A 4x4 pose in mm as MuJoCo's metres."""
    t = np.array(t_mm, float)
    t[:3, 3] *= MM
    return t


def quat(r: np.ndarray) -> np.ndarray:
    """MuJoCo's quaternion of a rotation matrix."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(r, float).flatten())
    return q


def standalone_spec() -> mujoco.MjSpec:
    """An empty world with the cell's timestep, cone, integrator and collider tolerances."""
    spec = mujoco.MjSpec()
    S.apply_physics(spec)
    return spec


contact_kw = S.contact_kw       # geom contact parameters as in the cell


def constraint_force(model: mujoco.MjModel, data: mujoco.MjData, kind: int, obj_id: int) -> float:
    """The summed force of the active constraint rows of one object (an equality, a joint's limit...).

    kind is a mujoco.mjtConstraint value; obj_id the equality's / joint's id. The models ask it
    every few physics steps of a few dozen rows, for objects of one or two rows: a Python scan of
    the ids is several times cheaper there than numpy's masks, and sums the same rows in the same order."""
    n = data.nefc
    if n == 0:
        return 0.0
    ids = data.efc_id[:n].tolist()
    rows = [r for r, i in enumerate(ids) if i == obj_id]
    if not rows:
        return 0.0
    types = data.efc_type
    rows = [r for r in rows if types[r] == kind]
    force = data.efc_force
    if len(rows) <= 2:
        return float(sum(float(force[r]) for r in rows))
    return float(np.sum(force[rows]))


def warnings(data: mujoco.MjData) -> dict[str, int]:
    """MuJoCo's warning counters that are not zero (instability, bad contacts, too many contacts)."""
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}
