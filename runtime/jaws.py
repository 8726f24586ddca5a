"""The gripper's jaws: they close along the gripper frame's y axis, always.

A real two-finger gripper cannot turn its jaws; the cell model's `grasp` frame
(the gripper frame {G} in the part's frame) says how the hand meets the part, so
the width the jaws close on is the part's extent along {G}'s y axis. The planner's
GRASP width and the simulator's fingers (runtime/sim/gripper.py) both come from here.
"""
from __future__ import annotations

import numpy as np

# The fingers (runtime/sim/gripper.py builds them, tal/path_checks.py checks them): boxes FINGER_WIDE_MM
# wide (across the jaws' axis) and FINGER_THICK_MM thick (along it), from the palm's face, PALM_MM
# beyond the wrist or flange face, to the grip frame {G}: the cell model's `tool`.
FINGER_THICK_MM = 8.0
FINGER_WIDE_MM = 10.0       # assumed: at the flip station the hand lies on its side over the ledge
PALM_MM = 20.0


def finger_length_mm(tool_z_mm: float) -> float:
    """From the palm's face to the fingertips at {G}, `tool_z_mm` beyond the wrist or flange face."""
    return tool_z_mm - PALM_MM


def jaw_width_mm(obj) -> float:
    """The part's extent across the jaws (mm): along {G} y, in the part's frame."""
    y = obj.grasp.matrix()[:3, 1]
    if obj.shape == "cylinder":
        # a cylinder across its axis is its diameter; along it, its length
        along = abs(float(y[2]))
        return float(obj.diameter_mm * np.sqrt(max(0.0, 1.0 - along * along)) + obj.length_mm * along)
    return float(np.abs(y) @ np.asarray(obj.size_mm, float))
