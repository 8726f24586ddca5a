"""Offscreen rendering of the simulated cell (runtime.sim.render).

The pictures need OpenGL (Debian's libosmesa6 here): without it those tests skip,
saying why; the tests of what happens without OpenGL always run.
"""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")
from PIL import Image  # noqa: E402

from runtime.sim import SimCell, scenes  # noqa: E402
from runtime.sim import render  # noqa: E402
from runtime.sim.render import Recorder, RenderUnavailable  # noqa: E402


@pytest.fixture(scope="module")
def sim(thesis_cell):
    sim = SimCell.from_cell(thesis_cell, seed=1, objects=["PEG3"], holes=["BLOCKS_SIDE4"])
    scenes.peg_over_hole(sim, "PEG3_SIDE1", "BLOCKS_SIDE4", height_mm=3.0)
    return sim


@pytest.fixture
def recorder(sim):
    try:
        rec = Recorder(sim, fps=10.0)
    except RenderUnavailable as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    yield rec
    rec.close()


def _yellow(img: np.ndarray) -> np.ndarray:
    """The peg's pixels (its rgba is 0.8 0.8 0.2)."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (r > 120) & (g > 120) & (b < 0.6 * r)


def test_a_frame_shows_the_peg_over_the_hole(recorder):
    img = recorder.render()
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    assert img.std() > 15                                       # not black, not uniform
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 200
    peg = _yellow(img)
    assert peg.sum() > 400, "the peg is not in the picture"
    ys, xs = np.nonzero(peg)
    # the camera is aimed at the hole under the peg: the peg is in the middle third across
    assert 320 / 3 < xs.mean() < 2 * 320 / 3
    # the block (grey-blue, below the peg) fills the lower part of the frame
    lower = img[160:, :, :].astype(int)
    bluish = (lower[..., 2] > lower[..., 0] + 10) & (lower[..., 2] > 100)
    assert bluish.mean() > 0.2


def test_frames_follow_cell_time_at_the_asked_rate(sim, recorder):
    cycle = 0.004
    t0 = sim.time
    while sim.time - t0 < 1.0 - 1e-9:
        sim.advance(cycle)
        assert recorder.capture({"line": 7, "phase": "guarded_descent", "wrench": [0, 0, -1.5, 0, 0, 0],
                                 "depth_mm": 0.5})
    assert len(recorder.frames) in (10, 11)
    gaps = np.diff(recorder.times)
    assert gaps.min() >= 0.1 - cycle / 2 and gaps.max() <= 0.1 + cycle + 1e-9


def test_memory_is_bounded_by_thinning_frames(sim, thesis_cell):
    try:
        rec = Recorder(sim, fps=100.0, max_frames=8, labels=False)
    except RenderUnavailable as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    with rec:
        for _ in range(30):
            sim.advance(0.01)
            rec.capture()
        assert 4 <= len(rec.frames) <= 8
        assert rec.interval_s > 0.01                       # thinned: twice the interval, or more
        assert np.all(np.diff(rec.times) > 0)


def test_saved_png_sheet_and_gif(sim, recorder, tmp_path):
    for _ in range(8):
        sim.advance(0.1)
        recorder.capture({"line": 7, "phase": "guarded_descent"})
    n = len(recorder.frames)
    assert n >= 8
    sheet = Image.open(recorder.save(tmp_path / "run.png", sheet=6))
    assert sheet.size == (3 * 320 + 2 * 4, 2 * 240 + 4)
    last = np.asarray(sheet.convert("RGB"))[244:, 2 * 324:]
    assert np.array_equal(last, recorder.frames[-1])           # the last frame is last
    gif = Image.open(recorder.save(tmp_path / "run.gif"))
    assert gif.n_frames == n and gif.size == (320, 240)
    assert gif.info["duration"] == 100                          # 10 fps of cell time
    one = Image.open(recorder.save(tmp_path / "one.png", sheet=1))
    assert one.size == (320, 240)
    with pytest.raises(RenderUnavailable, match="use .png"):
        recorder.save(tmp_path / "run.mp4")


def test_a_failing_frame_stops_recording_not_the_run(sim, recorder):
    def broken(record=None):
        raise RuntimeError("GL context lost")
    recorder.render = broken
    assert recorder.capture() is False
    assert "GL context lost" in recorder.problem
    assert recorder.capture() is False                          # and stays quiet
    recorder.close()
    recorder.close()                                            # closing twice is fine


def test_picture_writes_one_frame(sim, tmp_path):
    try:
        path = render.picture(sim, tmp_path / "cell.png")
    except RenderUnavailable as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    img = np.asarray(Image.open(path).convert("RGB"))
    assert img.shape == (240, 320, 3) and _yellow(img).sum() > 400


# ------------------------------------------------------------------ without OpenGL
def test_disabled_gl_is_a_typed_error(sim, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "disable")
    with pytest.raises(RenderUnavailable, match="disabled"):
        Recorder(sim)


def test_no_osmesa_and_no_display_says_what_to_install(sim, monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setattr(render.ctypes.util, "find_library", lambda name: None)
    with pytest.raises(RenderUnavailable, match="libosmesa6"):
        Recorder(sim)


def test_a_context_that_cannot_open_is_a_typed_error(sim, monkeypatch):
    class NoGL:
        def __init__(self, w, h):
            raise RuntimeError("Failed to create OSMesa GL context.")
    monkeypatch.setattr(render, "_context_class", lambda: NoGL)
    with pytest.raises(RenderUnavailable, match="cannot open an offscreen OpenGL context"):
        Recorder(sim)


def test_blank_frames_are_refused(sim, recorder, monkeypatch):
    # (EGL drew black frames on these machines: such a back end must not record)
    monkeypatch.setattr(Recorder, "render", lambda self, record=None: np.zeros((240, 320, 3), np.uint8))
    with pytest.raises(RenderUnavailable, match="blank"):
        Recorder(sim)


def test_a_frame_larger_than_the_buffer_is_refused(sim):
    with pytest.raises(RenderUnavailable, match="offscreen buffer"):
        Recorder(sim, width=4000, height=3000)
