"""Cut square openings out of a rectangle: the top of a block with holes.

A block with holes is built as boxes: the rectangle minus one square per hole
(the square holds the hole's rings, see hole.py) is split on a grid through
every square's edges, and the free cells of each grid row are merged.
Pure geometry, no MuJoCo.
"""
from __future__ import annotations


class TilingError(ValueError):
    pass


def tile_rectangle(half_x: float, half_y: float,
                   squares: list[tuple[float, float, float]]) -> list[tuple[float, float, float, float]]:
    """Rectangles covering [-half_x, half_x] × [-half_y, half_y] minus the squares.

    `squares` are (cx, cy, half_side); returns (cx, cy, half_w, half_h) boxes.
    Raises TilingError when a square leaves the rectangle or two overlap."""
    for i, (cx, cy, s) in enumerate(squares):
        if abs(cx) + s > half_x + 1e-12 or abs(cy) + s > half_y + 1e-12:
            raise TilingError(f"opening {i} at ({cx:g}, {cy:g}) with half side {s:g} leaves the block")
        for j, (dx, dy, t) in enumerate(squares[:i]):
            if abs(cx - dx) < s + t - 1e-12 and abs(cy - dy) < s + t - 1e-12:
                raise TilingError(f"openings {j} and {i} overlap")
    xs = sorted({-half_x, half_x, *[c - s for c, _, s in squares], *[c + s for c, _, s in squares]})
    ys = sorted({-half_y, half_y, *[c - s for _, c, s in squares], *[c + s for _, c, s in squares]})

    def inside(x: float, y: float) -> bool:
        return any(abs(x - cx) < s and abs(y - cy) < s for cx, cy, s in squares)

    boxes = []
    for y0, y1 in zip(ys, ys[1:]):
        ym = (y0 + y1) / 2
        run = None
        for x0, x1 in zip(xs, xs[1:]):
            if inside((x0 + x1) / 2, ym):
                if run is not None:
                    boxes.append((run, x0, y0, y1))
                    run = None
            elif run is None:
                run = x0
        if run is not None:
            boxes.append((run, xs[-1], y0, y1))
    return [((a + b) / 2, (c + d) / 2, (b - a) / 2, (d - c) / 2) for a, b, c, d in boxes]
