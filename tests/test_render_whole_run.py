"""tal run --render over the whole run: frames during free motion too, labelled with what the arm does."""
from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def sim(thesis_cell):
    from runtime.sim.cell import SimCell
    return SimCell.from_cell(thesis_cell, seed=0)


class _Trace:
    def __init__(self):
        self.records = []

    def write(self, **rec):
        self.records.append(rec)


def test_free_motion_is_recorded_and_labelled(sim):
    from runtime.sim.render import RenderUnavailable
    from runtime.sim.whole_run import WholeRunRecorder
    trace = _Trace()
    try:
        rec = WholeRunRecorder(sim, trace, width=160, height=120, fps=10.0)
    except RenderUnavailable as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    try:
        trace.write(t=sim.time, line=4, event="task", source="X")
        trace.write(t=sim.time, line=4, event="move", why="approach")
        assert trace.records[-1]["why"] == "approach"          # the trace still gets every record
        for _ in range(10):
            sim.advance(0.05)                                  # the backend stepping the cell: no cycles
        assert len(rec.frames) == 5                            # a frame every 0.1 s of cell time
        assert rec.label == {"line": 4, "phase": "move approach"}
        assert all(f.shape == (120, 160, 3) and f.std() > 10 for f in rec.frames)
        cycle = {"line": 4, "phase": "contact", "wrench": [0, 0, -1.0, 0, 0, 0]}
        rec(cycle)                                             # a control cycle labels its own frame
        assert rec.label["phase"] == "contact"
    finally:
        rec.close()
    assert "advance" not in vars(sim)                          # the cell is as it was
    n = len(rec.frames)
    sim.advance(0.5)
    assert len(rec.frames) == n
    assert np.isfinite(sim.time)
