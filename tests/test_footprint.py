"""Clearance between parts, against cases worked by hand."""
from types import SimpleNamespace as NS

import numpy as np
import pytest

from runtime import geometry as G
from runtime.footprint import overlap_mm

PEG = NS(shape="cylinder", diameter_mm=20.0, length_mm=40.0, size_mm=(20, 20, 40))
BOX = NS(shape="box", diameter_mm=0.0, length_mm=10.0, size_mm=(60.0, 40.0, 10.0))


def at(x, y, z, yaw=0.0):
    return G.transform((x, y, z), G.rot_z(yaw))


def test_two_cylinders():
    assert overlap_mm(PEG, at(0, 0, 0), PEG, at(15, 0, 0)) == pytest.approx(5.0)     # 10 + 10 - 15
    assert overlap_mm(PEG, at(0, 0, 0), PEG, at(25, 0, 0)) == pytest.approx(-5.0)


def test_cylinder_and_box_corner():
    # the box's corner at (30, 20); a peg of radius 10 centred at (36, 26) is 8.49 from it: 1.51 deep
    assert overlap_mm(PEG, at(36, 26, 0), BOX, at(0, 0, 0)) == pytest.approx(10 - np.hypot(6, 6))
    assert overlap_mm(PEG, at(40, 30, 0), BOX, at(0, 0, 0)) < 0         # 14.1 from the corner


def test_turned_boxes_separating_axes():
    # two 60 x 40 boxes side by side along x, 61 apart: apart; turn one by 90°: its half-width along x is 20
    assert overlap_mm(BOX, at(0, 0, 0), BOX, at(61, 0, 0)) == pytest.approx(-1.0)
    assert overlap_mm(BOX, at(0, 0, 0), BOX, at(49, 0, 0, yaw=90)) == pytest.approx(1.0)   # 30 + 20 - 49


def test_touching_in_height_is_not_overlap():
    # a sheet resting on a box top: the intervals meet at z = 5
    sheet = NS(shape="box", diameter_mm=0.0, length_mm=1.0, size_mm=(60.0, 40.0, 1.0))
    assert overlap_mm(sheet, at(0, 0, 5.5), BOX, at(0, 0, 0)) == pytest.approx(0.0, abs=1e-9)
