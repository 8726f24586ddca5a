"""End to end: a real insertion in the simulator, recorded by the executor's per-cycle hook,
its trace plotted. Slow (several seconds of simulation): `pytest -m slow tests/test_render_run.py`."""
from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.slow

PROGRAM = 'CELL "cells/thesis.toml"\nSIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0\n'


@pytest.fixture(scope="module")
def run(root, tmp_path_factory):
    from runtime.executor import Executor
    from runtime.sim.backend import SimBackend
    from runtime.sim.render import Recorder, RenderUnavailable
    from runtime.trace import Trace
    from tal.compiler import compile_text
    comp = compile_text(PROGRAM, str(root / "programs" / "one.tal"))
    assert comp.ok, comp.report()
    backend = SimBackend(comp.cell, seed=3)
    try:
        rec = Recorder(backend.sim, fps=10.0)
    except RenderUnavailable as exc:
        rec = None
        reason = str(exc)
    out = tmp_path_factory.mktemp("run")
    with Trace(out / "run.jsonl") as trace:
        res = Executor(comp.cell, backend, trace, strategy="thesis", on_cycle=rec).run(comp.plan)
    yield res, rec, out, (None if rec else reason)
    if rec:
        rec.close()


def test_the_trace_of_a_real_insertion_plots(run):
    from tal import plots
    res, _, out, _ = run
    assert res.ok
    (path,) = plots.plot_trace(out / "run.jsonl", out / "run.png")
    (m,) = plots.matings(plots.load_trace(out / "run.jsonl"))
    assert m.line == 2 and m.strategy == "thesis"
    assert np.nanmax(m.depth) == pytest.approx(20.0, abs=0.1)
    fig = plots.mating_figure(m)
    (fz,) = [ln for a in fig.axes if a.get_gid() == "forces" for ln in a.get_lines() if ln.get_label() == "Fz"]
    assert len(fz.get_ydata()) == len(m.t) > 500
    assert path.stat().st_size > 20_000


def test_the_recorder_followed_the_run(run):
    res, rec, out, reason = run
    if rec is None:
        pytest.skip(f"no offscreen OpenGL here: {reason}")
    assert rec.problem is None
    # ten frames a second of the cycles' cell time (the contact and the insertion)
    from tal import plots
    (m,) = plots.matings(plots.load_trace(out / "run.jsonl"))
    assert abs(len(rec.frames) - 10 * m.t[-1]) <= 2
    assert rec.times[0] == pytest.approx(m.t0)
    assert all(f.std() > 15 for f in rec.frames)
    # the peg goes down the hole: fewer of its (yellow) pixels show at the end than at the start
    def yellow(img):
        r, g, b = (img[..., k].astype(int) for k in range(3))
        return int(((r > 120) & (g > 120) & (b < 0.6 * r)).sum())
    assert yellow(rec.frames[-1]) < 0.8 * yellow(rec.frames[0])
    rec.save(out / "run.gif")
    assert (out / "run.gif").stat().st_size > 10_000
