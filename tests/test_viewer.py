"""tal run --view: MuJoCo's passive viewer on a virtual display (Xvfb), as a person would see it.

The window (UI panels off, no overlay) is grabbed from the X server and compared with
an offscreen render of the same cell state from the same camera: a blank window, a
window of UI panels or a camera looking elsewhere cannot pass. The process exits
with its own status after the viewer is closed. Without a display the run goes on
with one line saying so.

Needs Debian's xvfb (`make system-deps`), the glfw package (a MuJoCo dependency) and
offscreen GL (OSMesa) for the reference picture; skipped with the reason otherwise.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import types

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CHILD = r"""
import json, sys, time
from PIL import ImageGrab
from runtime.cellmodel import load_cell
from runtime.sim.cell import SimCell
from runtime.sim.viewer import LiveView
sim = SimCell.from_cell(load_cell("programs/cells/thesis.toml"), seed=0)
view = LiveView(sim, overlay=False, distance_m=0.8, elevation_deg=-30.0)
sim.advance(0.2)
for _ in range(3):                      # a few frames, so the window shows this state
    view.show(); time.sleep(0.7)
if len(sys.argv) > 1:
    ImageGrab.grab().save(sys.argv[1])
    c, vp = view.handle.cam, view.handle.viewport
    json.dump({"lookat": list(c.lookat), "distance": c.distance, "azimuth": c.azimuth, "elevation": c.elevation,
               "size": [vp.width, vp.height], "qpos": list(sim.data.qpos), "syncs": view.syncs},
              open(sys.argv[2], "w"))
view.close()
sys.exit(5)
"""


def _why_not() -> str | None:
    if not shutil.which("Xvfb"):
        return "no Xvfb (Debian: apt-get install xvfb; `make system-deps`)"
    try:
        import glfw  # noqa: F401
    except Exception as exc:            # glfw raises ImportError when it finds no library
        return f"no GLFW: {exc}"
    return None


pytestmark = pytest.mark.skipif(_why_not() is not None, reason=_why_not() or "")


@pytest.fixture(scope="module")
def display():
    """A private X server; its DISPLAY."""
    r, w = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                            pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    with os.fdopen(r) as f:
        number = f.readline().strip()
    if not number:
        proc.kill()
        pytest.skip("Xvfb did not start")
    yield f":{number}"
    proc.terminate()
    proc.wait(10)


def _child(display, *argv, timeout=180):
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    env["DISPLAY"] = display
    return subprocess.run([sys.executable, "-c", CHILD, *argv], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout)


def _grey(img, size=(160, 128)) -> np.ndarray:
    from PIL import Image
    return np.asarray(Image.fromarray(img).convert("L").resize(size, Image.BILINEAR), float)


def _offscreen(state, azimuth_shift=0.0) -> np.ndarray:
    """The same cell state rendered offscreen (OSMesa) from the viewer's camera, at the window's aspect."""
    import mujoco
    from runtime.cellmodel import load_cell
    from runtime.sim.cell import SimCell
    sim = SimCell.from_cell(load_cell(os.path.join(ROOT, "programs", "cells", "thesis.toml")), seed=0)
    sim.data.qpos[:] = state["qpos"]
    mujoco.mj_forward(sim.model, sim.data)
    w, h = state["size"]
    k = min(sim.model.vis.global_.offwidth / w, sim.model.vis.global_.offheight / h, 1.0)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = state["lookat"]
    cam.distance, cam.elevation = state["distance"], state["elevation"]
    cam.azimuth = state["azimuth"] + azimuth_shift
    with mujoco.Renderer(sim.model, int(h * k), int(w * k)) as r:
        r.update_scene(sim.data, camera=cam)
        return r.render()


def test_the_window_shows_what_the_camera_sees(display, tmp_path):
    pytest.importorskip("PIL.ImageGrab")
    shot, meta = tmp_path / "window.png", tmp_path / "window.json"
    r = _child(display, str(shot), str(meta))
    assert r.returncode == 5, r.stderr[-2000:]              # the process's own status, after the viewer closed
    state = json.loads(meta.read_text())
    assert state["syncs"] >= 3
    from PIL import Image
    w, h = state["size"]
    window = np.asarray(Image.open(shot).convert("RGB"))[:h, :w]   # no window manager: the window is at 0, 0
    try:
        same = _offscreen(state)
        other = _offscreen(state, azimuth_shift=120.0)
    except Exception as exc:                                 # no offscreen GL here
        pytest.skip(f"no offscreen rendering for the reference picture: {exc}")
    win, ref, off = _grey(window), _grey(same), _grey(other)
    assert win.std() > 10                                   # not a blank window
    near, far = np.abs(win - ref).mean(), np.abs(win - off).mean()
    print(f"\nwindow vs same camera {near:.1f}, vs another camera {far:.1f} (grey levels)")
    assert near < 12 and near < 0.5 * far


def test_the_process_exits_with_its_own_status_after_the_viewer(display):
    # the passive viewer's thread is joined before exit: no segfault (139) or hang at interpreter exit
    codes = [_child(display).returncode for _ in range(2)]
    assert codes == [5, 5]


def test_without_a_display_the_run_goes_on(monkeypatch, capsys):
    from runtime.sim import viewer
    from tal import viewing
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert viewer.display_problem() == "no display (DISPLAY is not set)"
    ex = types.SimpleNamespace(on_cycle=None)
    args = types.SimpleNamespace(view=True, speed=1.0, backend="sim")
    assert viewing.open_view(args, types.SimpleNamespace(sim=None), ex) is None
    err = capsys.readouterr().err
    assert err == "tal run: no viewer: no display (DISPLAY is not set); the run goes on without it\n"
    assert ex.on_cycle is None                               # nothing hooked


def test_a_display_that_cannot_open_a_window_is_said(monkeypatch):
    from runtime.sim import viewer
    monkeypatch.setenv("DISPLAY", ":9999")                   # no such X server
    why = viewer.display_problem()
    assert why is not None and why.startswith("cannot open a window on display :9999")


@pytest.mark.parametrize("argv, why", [
    (["--view", "--speed", "2", "--backend", "serial", "--arm", "loop://", "--sensor", "loop://"],
     "a serial cell runs in real time"),
    (["--view", "--speed", "0"], "--speed must be > 0"),
    (["--speed", "2"], "--speed is for --view"),
])
def test_view_usage_errors(capsys, argv, why):
    from tests.cli_util import run_cli
    code, _, err = run_cli(["run", os.path.join(ROOT, "programs", "peg_in_hole.tal"), *argv], capsys)
    assert code == 2 and why in err


def test_the_overlay_says_line_phase_wrench_and_depth():
    from runtime.sim.viewer import LiveView
    view = types.SimpleNamespace(line=7, source="SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4",
                                 sim=types.SimpleNamespace(time=21.5),
                                 cycle={"phase": "lateral_correction", "wrench": [1.5, -0.25, -8.0, 0.01, -0.02, 0.0],
                                        "depth_mm": 0.8})
    (grid, labels, values), (grid2, source, _) = LiveView.texts(view)
    assert grid == "topleft" and labels.split("\n") == ["line", "t", "phase", "Fx Fy Fz", "Mx My Mz", "depth"]
    assert values.split("\n") == ["7", "21.50 s", "lateral_correction", "  1.50  -0.25  -8.00 N",
                                  " 0.010 -0.020  0.000 Nm", "0.80 mm"]
    assert grid2 == "bottomleft" and source.startswith("SIMP_PEG_IN_HOLE")
    assert (labels + values + source).isascii()             # the viewer's font draws ASCII only


def _tal(display, argv, stdin="", timeout=400):
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    env["DISPLAY"] = display
    return subprocess.run([sys.executable, "-m", "tal.cli", *argv], cwd=ROOT, env=env, input=stdin,
                          capture_output=True, text=True, timeout=timeout)


def test_repl_view_opens_a_window_and_exits_cleanly(display):
    r = _tal(display, ["repl", "--view"], stdin=":where\n:reset\n:quit\n")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "no viewer" not in r.stderr and "Traceback" not in r.stderr


def test_repl_without_a_display_says_so_once(monkeypatch, capsys):
    from tal import viewing
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    resets = []
    session = types.SimpleNamespace(backend=None, executor=types.SimpleNamespace(on_cycle=None),
                                    reset=lambda: resets.append(1))
    view = viewing.follow_session(types.SimpleNamespace(view=True, speed=1.0), session)
    session.reset()
    session.reset()
    view.close()
    assert resets == [1, 1] and capsys.readouterr().err.count("no viewer") == 1


@pytest.mark.slow
def test_run_view_with_render_follows_a_whole_program_and_keeps_its_exit_status(display, tmp_path):
    r = _tal(display, ["run", "programs/peg_in_hole.tal", "--view", "--speed", "50", "--trace", str(tmp_path / "t.jsonl"),
                       "--render", str(tmp_path / "t.gif")])
    assert r.returncode == 0, r.stderr[-2000:]
    assert "1/1 tasks ASMFREE" in r.stdout and "no viewer" not in r.stderr
    assert (tmp_path / "t.gif").stat().st_size > 10_000 and '"event":"render"' in (tmp_path / "t.jsonl").read_text()


def test_the_view_unhooks_itself_and_leaves_an_earlier_hook(monkeypatch):
    from runtime.sim import viewer
    from tal import viewing

    class FakeView:
        running, seen, closed = False, [], False

        def __init__(self, sim, speed):
            pass

        def on_cycle(self, rec):
            self.seen.append(("cycle", rec))

        def on_record(self, rec):
            self.seen.append(("record", rec["event"]))

        def close(self):
            FakeView.closed = True
    monkeypatch.setattr(viewer, "display_problem", lambda: None)
    monkeypatch.setattr(viewer, "LiveView", FakeView)
    got = []
    trace = types.SimpleNamespace()
    trace.write = lambda **rec: got.append(rec["event"])      # e.g. --render's own hook on the trace
    earlier = trace.write
    recorded = []
    ex = types.SimpleNamespace(on_cycle=recorded.append, trace=trace)
    view = viewing.open_view(types.SimpleNamespace(view=True, speed=2.0), types.SimpleNamespace(sim=None), ex)
    ex.trace.write(event="task", line=1)
    ex.on_cycle({"phase": "contact"})
    assert got == ["task"] and recorded == [{"phase": "contact"}]          # both hooks still called
    assert view.seen == [("record", "task"), ("cycle", {"phase": "contact"})]
    viewing.close_view(view, hold=False)
    assert FakeView.closed and trace.write is earlier


MIRROR_CHILD = r"""
import json, sys, time
import numpy as np
from PIL import ImageGrab
from runtime.cellmodel import load_cell
from runtime.sim.cell import SimCell
from runtime.sim.viewer import MirrorView
cell = load_cell("programs/cells/thesis.toml")
sim = SimCell.from_cell(cell, seed=0)
q = [0.0, 0.0, 0.0, 0.0, 0.0]
home = list(sim.arm_joints_deg())
q[:] = home
view = MirrorView(sim, lambda: q, lambda: 12.5, overlay=False, distance_m=0.9, elevation_deg=-20.0)
view.on_record({"event": "grasp", "obj": "PEG3"})
q[:] = [home[0] + 40.0, home[1] - 25.0, home[2] + 30.0, home[3], home[4]]   # what the encoders say now
time.sleep(1.5)                          # the mirror's thread follows without any record
ImageGrab.grab().save(sys.argv[1])
c, vp = view.handle.cam, view.handle.viewport
with view.handle.lock():
    state = {"lookat": list(c.lookat), "distance": c.distance, "azimuth": c.azimuth, "elevation": c.elevation,
             "size": [vp.width, vp.height], "qpos": list(sim.data.qpos), "arm": list(sim.arm_joints_deg()),
             "home": home, "peg_in_hand": float(np.linalg.norm(sim.object_pose("PEG3")[:3, 3] - sim.hand_pose()[:3, 3])),
             "time": view.texts()[0][2].split("\n")[1]}
json.dump(state, open(sys.argv[2], "w"))
view.close()
sys.exit(5)
"""


def test_a_serial_run_is_mirrored_on_the_cell_model(display, tmp_path):
    """--view --backend serial: the window draws the arm where the encoders say it is, the held
    part in the fingers, the serial cell's time in the overlay."""
    pytest.importorskip("PIL.ImageGrab")
    shot, meta = tmp_path / "mirror.png", tmp_path / "mirror.json"
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    env["DISPLAY"] = display
    r = subprocess.run([sys.executable, "-c", MIRROR_CHILD, str(shot), str(meta)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=180)
    assert r.returncode == 5, r.stderr[-2000:]
    state = json.loads(meta.read_text())
    assert np.allclose(state["arm"], np.array(state["home"]) + [40.0, -25.0, 30.0, 0.0, 0.0], atol=1e-6)
    assert state["peg_in_hand"] < 150.0                     # drawn in the fingers, not left on the table
    assert state["time"] == "12.50 s"
    from PIL import Image
    w, h = state["size"]
    window = np.asarray(Image.open(shot).convert("RGB"))[:h, :w]
    try:
        same = _offscreen(state)
        at_home = dict(state, qpos=_home_qpos(state))
        other = _offscreen(at_home)
    except Exception as exc:
        pytest.skip(f"no offscreen rendering for the reference picture: {exc}")
    win, ref, off = _grey(window), _grey(same), _grey(other)
    near, far = np.abs(win - ref).mean(), np.abs(win - off).mean()
    print(f"\nmirror vs the encoders' pose {near:.1f}, vs the arm at home {far:.1f} (grey levels)")
    assert win.std() > 10 and near < 12 and near < 0.7 * far


def _home_qpos(state):
    from runtime.cellmodel import load_cell
    from runtime.sim.cell import SimCell
    sim = SimCell.from_cell(load_cell(os.path.join(ROOT, "programs", "cells", "thesis.toml")), seed=0)
    qpos = np.array(state["qpos"])
    qpos[sim.arm_qpos_slots()] = np.radians(state["home"])
    return list(qpos)


def test_view_of_a_serial_cell_is_its_mirror(monkeypatch):
    from runtime.sim import viewer
    from tal import viewing
    made = {}

    class Fake(viewer.MirrorView):
        def __init__(self, sim, joints_deg, time_s, **kw):
            made.update(sim=sim, joints=joints_deg(), time=time_s())
    monkeypatch.setattr(viewer, "MirrorView", Fake)
    from runtime.cellmodel import load_cell
    backend = types.SimpleNamespace(model=load_cell(os.path.join(ROOT, "programs", "cells", "thesis.toml")),
                                    joints_deg=lambda: [1, 2, 3, 4, 5], time_s=lambda: 3.0)
    assert isinstance(viewing.view_of(backend, 1.0), Fake)
    assert made["joints"] == [1, 2, 3, 4, 5] and made["time"] == 3.0
    assert made["sim"].cell is backend.model


@pytest.mark.slow
def test_run_view_over_serial_follows_the_emulated_arm_and_keeps_its_exit_status(display, tmp_path):
    """tal run --view --backend serial against `tal emulate` (kinematic world: no parts, so the
    grasp is OBJFAIL and the run's status is 1): the window opens, the run ends with its own status."""
    from tests.test_serial_e2e import Emulator
    emu = Emulator(tmp_path)
    try:
        env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
        env["DISPLAY"] = display
        r = subprocess.run([sys.executable, "-m", "tal.cli", "run", os.path.join("programs", "peg_in_hole.tal"),
                            "--backend", "serial", "--arm", emu.arm, "--sensor", emu.sensor, "--view",
                            ],
                           cwd=ROOT, env=env, capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
    finally:
        emu.stop()
    assert r.returncode == 1 and "OBJFAIL" in r.stdout, r.stdout + r.stderr
    assert "no viewer" not in r.stderr and "Traceback" not in r.stderr
