"""SCREW's depth, counted from where the thread caught: a reference the grasp does not move.

The encoders' depth of the bolt's tip carries the grasp's axial error (the cell's ±0.5 mm along the
part): a good joint held 0.49 mm higher in the fingers than believed reads 30.65 mm at its seat, past
a ±0.5 mm window about DEPTH 30. The touch-off of the guarded contact is no better (it stops on the
chamfer's lead-in force with the tip 0.3-0.4 mm above the mouth). What the fingers cannot move is the
thread's own signature in the encoders: before it catches the tip rests on the first flank at the
mouth and the depth stands still while the wrist turns; once it catches the depth grows by the pitch
per turn. The depth of that rest, fitted as a flat then a line of the pitch's slope (the catch's
angle unknown: anywhere on the first turn), is where the mouth is by the encoders; the advance
from it is the bolt's advance through the thread, whatever the grasp's error (and the push's
deflection of the arm, the same at rest and in the run-down). Epson's ScrewTighten likewise
counts ScrewLength from its approach point.
"""
from __future__ import annotations

import numpy as np

ENGAGED_PITCHES = 0.5      # the depth this far past the first reading: the thread has caught (the push
                           # settling after the guarded stop moves it far less: at rest 7-9 N against the
                           # 5 N F_d on the SIR-1, the depth held within 0.01 mm)


def mouth_depth(turned_deg, depth_mm, pitch_mm: float) -> tuple[float, float]:
    """(the rest's depth, the catch's angle) of a flat-then-pitch fit to (turned, depth) (least squares
    over every sample as the candidate catch)."""
    th, d = np.asarray(turned_deg, float), np.asarray(depth_mm, float)
    best = (np.inf, float(d[0]), float(th[0]))
    for k in range(len(th)):
        rest = float(d[: k + 1].mean())
        sse = float(((d - rest - pitch_mm * np.maximum(0.0, th - th[k]) / 360.0) ** 2).sum())
        if sse < best[0]:
            best = (sse, rest, float(th[k]))
    return best[1], best[2]


def track(n: dict, pitch_mm: float, turned: float, depth: float) -> None:
    """Record the run-down's start until the thread has clearly caught, then fit the mouth once:
    n["mouth"] (the encoders' depth of the rest), n["catch_deg"]."""
    if n.get("mouth") is not None:
        return
    samples = n.setdefault("rest_hist", [])
    samples.append((turned, depth))
    if depth - n["start"] >= ENGAGED_PITCHES * pitch_mm and len(samples) >= 2:
        th, d = zip(*samples)
        n["mouth"], n["catch_deg"] = mouth_depth(th, d, pitch_mm)
        n["rest_hist"] = []


def judged(n: dict, depth: float) -> float:
    """The depth the verdict takes: from the mouth once fitted, the encoders' before (no thread yet)."""
    return depth - n["mouth"] if n.get("mouth") is not None else depth
