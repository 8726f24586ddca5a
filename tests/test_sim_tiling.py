"""Cutting square openings out of a block top."""
import numpy as np
import pytest

from runtime.sim.tiling import TilingError, tile_rectangle


def covered(boxes, x, y):
    return sum(abs(x - cx) <= hx and abs(y - cy) <= hy for cx, cy, hx, hy in boxes)


def test_tiles_cover_the_rectangle_outside_the_openings_once():
    squares = [(-20.0, 0.0, 15.0), (25.0, 0.0, 15.0), (-55.0, -30.0, 7.0)]
    boxes = tile_rectangle(80.0, 50.0, squares)
    rng = np.random.default_rng(4)
    for x, y in rng.uniform([-80, -50], [80, 50], size=(2000, 2)):
        inside = any(abs(x - cx) < s and abs(y - cy) < s for cx, cy, s in squares)
        assert covered(boxes, x, y) == (0 if inside else 1)
    area = sum(4 * hx * hy for _, _, hx, hy in boxes)
    assert area == pytest.approx(160 * 100 - sum(4 * s * s for _, _, s in squares))


def test_no_openings_is_one_box():
    assert tile_rectangle(10.0, 5.0, []) == [(0.0, 0.0, 10.0, 5.0)]


def test_openings_that_leave_the_block_or_overlap_are_refused():
    with pytest.raises(TilingError):
        tile_rectangle(20.0, 20.0, [(15.0, 0.0, 10.0)])
    with pytest.raises(TilingError):
        tile_rectangle(50.0, 50.0, [(0.0, 0.0, 10.0), (15.0, 0.0, 10.0)])
