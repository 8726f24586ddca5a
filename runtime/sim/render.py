"""Offscreen pictures of a SimCell: one frame, a contact sheet, or an animated GIF.

    rec = Recorder(sim, width=320, height=240, fps=10)   # RenderUnavailable without OpenGL
    ex = Executor(model, backend, trace, on_cycle=rec)   # a frame every 1/fps s of cell time
    ...
    rec.save("run.gif")    # or run.png: a contact sheet of a few frames, the last one last
    rec.close()

The camera follows the part in the gripper (or the wrist when the gripper is
empty) from the side, a little above, so the peg and the hole it is going
into are both in view. Each frame is labelled with the
line, phase, cell time, Fz and depth of the control cycle it was taken at.

OpenGL: MuJoCo chooses its GL back end when it is imported (MUJOCO_GL). Left
unset it chooses GLFW, which needs a display; then this module uses OSMesa
(Debian's libosmesa6, software rendering, ~30-80 ms a 320x240 frame here)
when the library is there. EGL gave black frames on these machines, so a
blank first frame is reported as RenderUnavailable rather than recorded.
Rendering never stops a run: capture() returns False and keeps the reason
in `problem` once something goes wrong.
"""
from __future__ import annotations

import atexit
import ctypes.util
import math
import os
import weakref
from pathlib import Path

import mujoco
import numpy as np


class RenderUnavailable(RuntimeError):
    """No usable offscreen OpenGL (or no writer for the asked format): say so, carry on."""


_DISABLED = ("disable", "disabled", "off", "false", "0")


def _context_class():
    """The GL context class to render with, or RenderUnavailable saying why there is none."""
    chosen = os.environ.get("MUJOCO_GL", "").lower().strip()
    if chosen in _DISABLED:
        raise RenderUnavailable(f"rendering is disabled (MUJOCO_GL={chosen})")
    if chosen in ("osmesa", "egl", "glx", "glfw"):
        # the user's choice; `import mujoco` already loaded it
        from mujoco.rendering.classic import gl_context
        cls = getattr(gl_context, "GLContext", None)
        if cls is None:
            raise RenderUnavailable(f"MuJoCo has no GL context for MUJOCO_GL={chosen}")
        return cls
    # unset: MuJoCo took GLFW, which needs a display. Offscreen, OSMesa is what works here.
    if ctypes.util.find_library("OSMesa"):
        try:
            from mujoco.osmesa import GLContext
            return GLContext
        except ImportError as exc:          # e.g. PYOPENGL_PLATFORM set to something else
            why = str(exc)
    else:
        why = "no OSMesa library (Debian: apt-get install libosmesa6)"
    if os.environ.get("DISPLAY"):
        from mujoco.glfw import GLContext
        return GLContext
    raise RenderUnavailable(f"no offscreen OpenGL: {why}")


def _hole_entrances(sim) -> np.ndarray:
    """Entrance points (mm, in {B}) of every hole of the fixed objects, patterns included."""
    pts = []
    for s in sim.cell.sides.values():
        if s.kind != "hole" or sim.cell.objects[s.obj].location.kind != "fixed":
            continue
        T = sim.side_pose(s.name)
        for px, py in (s.pattern_mm or ((0.0, 0.0),)):
            pts.append((T @ np.array([px, py, 0.0, 1.0]))[:3])
    return np.array(pts, float).reshape(-1, 3)


class Recorder:
    """Frames of a SimCell, taken every 1/fps s of cell time when capture() is called."""

    def __init__(self, sim, width: int = 320, height: int = 240, fps: float = 10.0, max_frames: int = 240,
                 distance_m: float = 0.24, elevation_deg: float = -20.0, azimuth_deg: float = 80.0,
                 labels: bool = True):
        self.sim = sim
        self.width, self.height = int(width), int(height)
        self.interval_s = 1.0 / fps if fps > 0 else 0.0
        self.max_frames = max(2, int(max_frames))
        self.labels = labels
        self.frames: list[np.ndarray] = []
        self.times: list[float] = []
        self.problem: str | None = None
        self._next_t = -math.inf
        self._ctx = self._mjr = None
        m = sim.model
        if self.width > m.vis.global_.offwidth or self.height > m.vis.global_.offheight:
            raise RenderUnavailable(f"{self.width}x{self.height} is larger than the model's offscreen buffer "
                                    f"({m.vis.global_.offwidth}x{m.vis.global_.offheight})")
        cls = _context_class()
        try:
            self._ctx = cls(self.width, self.height)
            self._ctx.make_current()
            self._mjr = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_100.value)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._mjr)
        except Exception as exc:            # no GL driver, no context: one line, no traceback
            self.close()
            raise RenderUnavailable(f"cannot open an offscreen OpenGL context: {exc}") from None
        self._scene = mujoco.MjvScene(m, maxgeom=max(1000, 2 * m.ngeom))
        self._option = mujoco.MjvOption()
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._camera.distance = distance_m
        self._camera.elevation = elevation_deg
        self.azimuth_deg = azimuth_deg
        self._holes = _hole_entrances(sim)
        self.near_hole_mm = 40.0
        # a closed context at exit, whatever the caller does: the GL finaliser raises at teardown
        atexit.register(_close_ref, weakref.ref(self))
        try:
            first = self.render()
        except Exception as exc:
            self.close()
            raise RenderUnavailable(f"the first offscreen frame failed: {exc}") from None
        if float(first.std()) < 1.0:
            self.close()
            raise RenderUnavailable("the OpenGL back end draws blank frames (EGL does here: use MUJOCO_GL=osmesa)")

    # ------------------------------------------------------------ camera
    def _aim(self) -> None:
        """A camera standing still at the hole being mated: aimed just above the entrance of
        the hole under the part in the gripper, so the peg is seen going in. Away from the
        holes it follows the part (the wrist when the gripper is empty). It looks from the
        side of the line base→part, so the arm is not in front of the hole."""
        sim, cam = self.sim, self._camera
        held = sim.held()
        if held:
            p = sim.object_pose(held)[:3, 3]
        else:
            p = sim.hand_pose()[:3, 3] - np.array([0.0, 0.0, 60.0])  # below the wrist, where a part would be
        if len(self._holes):
            gap = np.hypot(*(self._holes[:, :2] - p[:2]).T)
            k = int(np.argmin(gap))
            if gap[k] < self.near_hole_mm and -10.0 < p[2] - self._holes[k, 2] < 150.0:
                p = self._holes[k] + np.array([0.0, 0.0, 12.0])
        cam.lookat[:] = p / 1000.0
        # azimuth_deg from the bearing of the part seen from the base: 80° looks across that
        # line, at the gripper fingers' gap, with the block's top face (its holes) in view
        cam.azimuth = math.degrees(math.atan2(p[1], p[0])) + self.azimuth_deg

    # ------------------------------------------------------------ frames
    def render(self, record: dict | None = None) -> np.ndarray:
        """The picture now (height × width × 3, uint8), labelled from a cycle record."""
        if self._mjr is None or self._ctx is None:
            raise RenderUnavailable(self.problem or "the recorder is closed")
        self._ctx.make_current()
        self._aim()
        mujoco.mjv_updateScene(self.sim.model, self.sim.data, self._option, None, self._camera,
                               mujoco.mjtCatBit.mjCAT_ALL.value, self._scene)
        self._lighten()
        mujoco.mjr_render(self._rect, self._scene, self._mjr)
        if self.labels:
            self._label(record)
        rgb = np.empty((self.height, self.width, 3), np.uint8)
        mujoco.mjr_readPixels(rgb, None, self._rect, self._mjr)
        return np.flipud(rgb).copy()            # GL rows run bottom-up

    def _lighten(self) -> None:
        scn = self._scene
        if scn.nlight:
            head = scn.lights[0]
            head.ambient[:] = (0.35, 0.35, 0.35)
            head.diffuse[:] = (0.75, 0.75, 0.75)

    def _label(self, rec: dict | None) -> None:
        t = self.sim.time
        left = f"t {t:.2f} s"
        right = ""
        if rec:
            left = f"line {rec.get('line', '?')}  {rec.get('phase', '')}\n" + left
            w = rec.get("wrench")
            if w:
                right = f"Fz {w[2]:.1f} N"
            if rec.get("depth_mm") is not None:
                right += f"\ndepth {rec['depth_mm']:.2f} mm"
        mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_TOPLEFT, self._rect,
                           left, "", self._mjr)
        if right:
            mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_TOPRIGHT, self._rect,
                               right, "", self._mjr)

    def capture(self, record: dict | None = None) -> bool:
        """Take a frame if one is due (every 1/fps s of cell time). False once rendering has failed;
        the run goes on. The executor's on_cycle hook can be the recorder itself."""
        if self.problem is not None or self._mjr is None:
            return False
        t = self.sim.time
        if t < self._next_t - 1e-6:            # (the tolerance: cell time is a sum of float steps)
            return True
        try:
            frame = self.render(record)
        except Exception as exc:                # a GL error mid-run: stop recording, not the run
            self.problem = f"rendering stopped at t = {t:.2f} s: {exc}"
            self.close()
            return False
        self.frames.append(frame)
        self.times.append(t)
        self._next_t = t + self.interval_s
        if len(self.frames) > self.max_frames:
            # keep memory bounded: every other frame, at twice the interval
            self.frames, self.times = self.frames[::2], self.times[::2]
            self.interval_s *= 2
            self._next_t = self.times[-1] + self.interval_s
        return True

    __call__ = capture

    # ------------------------------------------------------------ output
    def contact_sheet(self, n: int = 6, columns: int = 3) -> np.ndarray:
        """Up to n frames evenly spread over the recording (the last one last), in a grid."""
        if not self.frames:
            raise RenderUnavailable(self.problem or "no frames were captured")
        k = min(n, len(self.frames))
        pick = sorted({round(i * (len(self.frames) - 1) / max(k - 1, 1)) for i in range(k)})
        tiles = [self.frames[i] for i in pick]
        cols = min(columns, len(tiles))
        rows = math.ceil(len(tiles) / cols)
        gap = 4
        sheet = np.full((rows * self.height + (rows - 1) * gap, cols * self.width + (cols - 1) * gap, 3),
                        255, np.uint8)
        for i, tile in enumerate(tiles):
            r, c = divmod(i, cols)
            y, x = r * (self.height + gap), c * (self.width + gap)
            sheet[y:y + self.height, x:x + self.width] = tile
        return sheet

    def save(self, path: str | Path, sheet: int = 6) -> Path:
        """.png: the one frame, or a contact sheet of `sheet` frames; .gif: the animation at the
        recording's pace (cell time). Other formats: RenderUnavailable (MP4 would need ffmpeg)."""
        from PIL import Image                   # matplotlib's own dependency
        path = Path(path)
        if not self.frames:
            raise RenderUnavailable(self.problem or "no frames were captured")
        ext = path.suffix.lower()
        if ext == ".png":
            img = self.frames[-1] if len(self.frames) == 1 or sheet <= 1 else self.contact_sheet(sheet)
            Image.fromarray(img).save(path, format="PNG", optimize=True)
        elif ext == ".gif":
            ms = max(20, round(1000 * self.interval_s)) if self.interval_s else 100
            frames = [Image.fromarray(f).quantize(colors=128, method=Image.Quantize.MEDIANCUT) for f in self.frames]
            frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], duration=ms, loop=0,
                           optimize=False)
        else:
            raise RenderUnavailable(f"cannot write {ext or 'a file without an extension'}: "
                                    "use .png (a picture) or .gif (an animation)")
        return path

    def close(self) -> None:
        """Free the GL resources (explicitly: their finalisers raise at interpreter exit)."""
        mjr, ctx = self._mjr, self._ctx
        self._mjr = self._ctx = None
        if mjr is not None:
            try:
                mjr.free()
            except Exception:
                pass
        if ctx is not None:
            try:
                ctx.free()
            except Exception:
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _close_ref(ref) -> None:
    rec = ref()
    if rec is not None:
        rec.close()


def picture(sim, path: str | Path, width: int = 320, height: int = 240, **kw) -> Path:
    """One labelled frame of the cell as it is now, written to a PNG."""
    with Recorder(sim, width, height, **kw) as rec:
        rec.capture()
        return rec.save(path)
