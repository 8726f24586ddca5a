"""Between two products (`tal run --repeat N`): the finished product is unloaded from the fixture
and a fresh base part (BLOCKS with its locating pin) is set up, as a timed cell operation.

What is physical and what is not: no cell here has an unloading robot or a set-up device, so
the operation is the backend's scene reset (the simulator puts every part and the arm back where
they start) and its duration is the cell model's *assumed* `[defaults] unload_time + setup_time`:
the cell's clock moves on by that much, and the trace says so in a `changeover` record
(`assumed: true`). A cell with no such reset (the serial devices) cannot repeat: --repeat > 1 is
refused there before anything moves.
"""
from __future__ import annotations

from runtime.cell import CellError
from runtime.scheduler.wrap import CellWrapper


def scene_reset(cell):
    """The backend's way back to its initial scene, or None: a backend's own reset_scene() (a test's
    fake backend may have one), else the simulator's SimCell.reset()."""
    fn = getattr(cell, "reset_scene", None)
    if fn is not None:
        return fn
    sim = getattr(cell, "sim", None)
    return getattr(sim, "reset", None)


class ChangeoverCell(CellWrapper):
    """The cell with a clock that goes on across changeovers (a scene reset rewinds the backend's)."""

    def __init__(self, inner, unload_s: float, setup_s: float, trace=None):
        super().__init__(inner)
        self._reset = scene_reset(inner)
        if self._reset is None:
            raise CellError(f"the {inner.name} cell has no unload and set-up operation: it cannot assemble "
                            f"a product after another (--repeat)")
        self.unload_s, self.setup_s = float(unload_s), float(setup_s)
        self.trace = trace
        self.offset_s = 0.0

    def time_s(self) -> float:
        return self.inner.time_s() + self.offset_s

    def changeover(self, product: int) -> dict:
        """Unload the product before `product` and set up the base part for it."""
        start = self.time_s()
        self._reset()
        self.offset_s = start + self.unload_s + self.setup_s - self.inner.time_s()
        rec = {"product": product, "start_s": round(start, 4), "unload_s": self.unload_s, "setup_s": self.setup_s,
               "assumed": True, "how": f"the {self.inner.name} backend resets its scene (parts and arm as at the start); "
                                       "the duration is the cell model's assumed unload_time + setup_time"}
        if self.trace is not None:
            self.trace.write(t=self.time_s(), line=0, prim="", event="changeover", **rec)
        return rec
