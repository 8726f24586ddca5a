"""Do two parts overlap where the plan puts them? (Clearance checks at planning time.)

Parts stand upright in the thesis cell, so their footprints are compared in
the horizontal plane — circles for cylinders, turned rectangles for boxes — with
their height intervals; a part that is not upright falls back to its axis-aligned
bounding box. Touching (within `tol`) is not overlapping: a sheet may rest on
a support.
"""
from __future__ import annotations

import math

import numpy as np

UPRIGHT = 1e-6


def extent(obj) -> np.ndarray:
    """Half the part's size along its own x, y, z (mm)."""
    if obj.shape == "cylinder":
        return np.array([obj.diameter_mm / 2, obj.diameter_mm / 2, obj.length_mm / 2])
    return np.array(obj.size_mm) / 2.0


def _z_interval(obj, pose):
    if obj.shape == "cylinder":
        ex = ey = obj.diameter_mm / 2
        ez = obj.length_mm / 2
    else:
        ex, ey, ez = (v / 2 for v in obj.size_mm)
    r = pose[2].tolist()                 # floats: this runs per sample of every swept path checked
    half = abs(r[0]) * ex + abs(r[1]) * ey + abs(r[2]) * ez
    return r[3] - half, r[3] + half


def overlap_mm(a, pose_a: np.ndarray, b, pose_b: np.ndarray) -> float:
    """How deep part `a` at pose_a and part `b` at pose_b interpenetrate (mm; ≤ 0: apart or touching)."""
    za, zb = _z_interval(a, pose_a), _z_interval(b, pose_b)
    dz = min(za[1], zb[1]) - max(za[0], zb[0])
    if dz <= 0:
        return dz
    upright = all(abs(abs(p[2, 2]) - 1.0) < UPRIGHT for p in (pose_a, pose_b))
    if not upright:
        ha, hb = np.abs(pose_a[:3, :3]) @ extent(a), np.abs(pose_b[:3, :3]) @ extent(b)
        d = (ha + hb) - np.abs(pose_a[:3, 3] - pose_b[:3, 3])
        return float(min(d.min(), dz))
    return min(_planar(a, pose_a, b, pose_b), dz)


def _planar(a, pa, b, pb) -> float:
    if a.shape == "cylinder" and b.shape == "cylinder":
        return a.diameter_mm / 2 + b.diameter_mm / 2 - math.dist(pa[:2, 3], pb[:2, 3])
    if a.shape == "cylinder":
        return _circle_rect(pa[:2, 3], a.diameter_mm / 2, b, pb)
    if b.shape == "cylinder":
        return _circle_rect(pb[:2, 3], b.diameter_mm / 2, a, pa)
    return _rect_rect(a, pa, b, pb)


def _circle_rect(centre, radius, box, pose) -> float:
    r = pose[:2, :2]
    local = r.T @ (np.asarray(centre) - pose[:2, 3])
    half = np.array(box.size_mm[:2]) / 2.0
    outside = np.abs(local) - half
    if np.all(outside <= 0):                       # centre inside the rectangle
        return radius + float(-outside.max())
    return radius - float(np.linalg.norm(np.maximum(outside, 0.0)))


def _rect_rect(a, pa, b, pb) -> float:
    """Separating axes of two turned rectangles: the smallest overlap along any of their four axes."""
    ca, cb = pa[:2, 3], pb[:2, 3]
    ha, hb = np.array(a.size_mm[:2]) / 2, np.array(b.size_mm[:2]) / 2
    ra, rb = pa[:2, :2], pb[:2, :2]
    depth = math.inf
    for axis in (ra[:, 0], ra[:, 1], rb[:, 0], rb[:, 1]):
        pa_ = abs(ra[:, 0] @ axis) * ha[0] + abs(ra[:, 1] @ axis) * ha[1]
        pb_ = abs(rb[:, 0] @ axis) * hb[0] + abs(rb[:, 1] @ axis) * hb[1]
        depth = min(depth, pa_ + pb_ - abs((cb - ca) @ axis))
    return float(depth)
