"""A live MuJoCo window on a SimCell while a program runs (`tal run --view`).

    problem = display_problem()          # None, or why no window can be opened here
    view = LiveView(sim, speed=1.0)      # mujoco.viewer.launch_passive, its UI panels off
    ...                                  # every sim.advance() shows the cell, paced to real time / speed
    view.close()                         # ALWAYS: see below

* Pace: after each step of the cell the caller waits until the wall clock has
  caught up with cell time / speed, and the window is synced at most 60 times a
  wall second (fewer when a sync is slow: it waits for the frame being drawn). When the window is closed by hand the run goes on at full speed.
* Overlay: the instruction's line, the phase, the wrench and the depth of the last
  control cycle (`on_cycle`, the executor's hook) and the instruction being run
  (`on_record`, every trace record).
* Contacts: the contact points and forces are drawn while a part is being mated
  (the cycles of an INSERT, PRESS or PULL), not during free motion.
* Camera: it follows the part in the gripper (the wrist when the gripper is empty).

Why close() matters: the passive viewer renders in a daemon thread and registers
glfw.terminate() and its own exit with atexit. A process that simply ends while
that thread is still inside its render loop gets GLFW terminated under it: under
Xvfb such an exit segfaulted (139) or hung in 6 of 8 tries here. close() asks the
viewer to exit and joins its thread, so the window, its GL context and GLFW are
gone before the interpreter finalises: 8 of 8 clean exits.

GLFW cannot be initialised safely in-process to find out whether there is a
display (it may abort the process), so display_problem() asks a child process.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import threading
import time

import numpy as np

SYNC_HZ = 60.0
MATING_PRIMS = ("INSERT", "PRESS", "PULL")
_PROBE = ("import sys, glfw\n"
          "ok = glfw.init()\n"
          "if ok: glfw.terminate()\n"
          "sys.exit(0 if ok else 3)\n")


class ViewerUnavailable(RuntimeError):
    """No window can be opened (no display, no GLFW): say so, and run without one."""


def display_problem(timeout_s: float = 20.0) -> str | None:
    """None when a GLFW window can be opened here, else why not (one line)."""
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    if not display:
        return "no display (DISPLAY is not set)"
    try:
        r = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return f"the display {display} did not answer in {timeout_s:g} s"
    except OSError as exc:
        return f"cannot probe the display: {exc}"
    if r.returncode != 0:
        lines = [x for x in (r.stderr or "").strip().splitlines() if x.strip()]
        why = lines[-1].strip() if lines else f"exit status {r.returncode}"
        return f"cannot open a window on display {display}: {why}"
    return None


class LiveView:
    def __init__(self, sim, speed: float = 1.0, ui: bool = False, distance_m: float = 0.45,
                 elevation_deg: float = -25.0, azimuth_deg: float = 80.0, overlay: bool = True):
        import mujoco
        import mujoco.viewer
        if not speed > 0:
            raise ValueError("the viewer's speed must be > 0")
        self._mj = mujoco
        self.sim, self.speed, self.overlay = sim, float(speed), overlay
        self.azimuth_deg = azimuth_deg
        before = set(threading.enumerate())
        try:
            self.handle = mujoco.viewer.launch_passive(sim.model, sim.data, show_left_ui=ui, show_right_ui=ui)
        except Exception as exc:                       # mujoco.FatalError('could not initialize GLFW'), ...
            raise ViewerUnavailable(f"cannot open the viewer: {exc}") from None
        new = [t for t in threading.enumerate() if t not in before]
        self._thread = new[0] if new else None
        cam = self.handle.cam
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.distance, cam.elevation = distance_m, elevation_deg
        self._flags = (mujoco.mjtVisFlag.mjVIS_CONTACTPOINT, mujoco.mjtVisFlag.mjVIS_CONTACTFORCE)
        self.line, self.source = 0, ""
        self.cycle: dict | None = None
        self.mating = False
        self._wall0, self._sim0 = time.perf_counter(), sim.time
        self._last_sync = -math.inf
        self._gap_s = 1.0 / SYNC_HZ     # wall time between syncs: more when a sync is slow (software GL)
        self.syncs = 0
        self._own_advance = "advance" in vars(sim)
        self._advance = sim.advance
        sim.advance = self._advance_and_show            # every step of the cell, free motion included
        self.show()

    # ------------------------------------------------------------ hooks
    def on_cycle(self, rec: dict) -> None:
        """The executor's on_cycle hook: the control cycle's line, phase, wrench, depth."""
        self.cycle = rec
        self.mating = rec.get("prim") in MATING_PRIMS

    def on_record(self, rec: dict) -> None:
        """Every trace record: the instruction being run; free motion ends a mating's contact view."""
        if rec.get("event") == "task":
            self.line, self.source, self.cycle = rec.get("line", 0), rec.get("source", ""), None
        if rec.get("event") in ("move", "release", "result"):
            self.mating = False

    @property
    def running(self) -> bool:
        return self.handle is not None and self.handle.is_running()

    # ------------------------------------------------------------ showing
    def _advance_and_show(self, seconds: float) -> None:
        self._advance(seconds)
        if not self.running:
            return
        lag = self._wall0 + (self.sim.time - self._sim0) / self.speed - time.perf_counter()
        if lag > 0:
            time.sleep(lag)
        elif lag < -1.0:                # the simulation fell behind (a slow machine): do not race to catch up
            self._wall0 -= lag
        if time.perf_counter() - self._last_sync >= self._gap_s:
            self.show()

    def camera_target(self) -> np.ndarray:
        """Where the camera looks (m, in the model's frame): the held part, else below the wrist."""
        held = self.sim.held()
        if held:
            p = self.sim.object_pose(held)[:3, 3]
        else:
            p = self.sim.hand_pose()[:3, 3] - np.array([0.0, 0.0, 60.0])
        return p / 1000.0

    def texts(self) -> list[tuple[str, str, str]]:
        """The overlay: (grid position, labels, values) boxes, MuJoCo's two-column style. ASCII only:
        the viewer's font has no '·'."""
        labels, values = ["line", "t"], [str(self.line) if self.line else "-", f"{self.sim.time:.2f} s"]
        rec = self.cycle
        if rec:
            labels.append("phase")
            values.append(str(rec.get("phase", "")))
            w = rec.get("wrench") or []
            if len(w) >= 6:
                labels += ["Fx Fy Fz", "Mx My Mz"]
                values += [f"{w[0]:6.2f} {w[1]:6.2f} {w[2]:6.2f} N", f"{w[3]:6.3f} {w[4]:6.3f} {w[5]:6.3f} Nm"]
            if rec.get("depth_mm") is not None:
                labels.append("depth")
                values.append(f"{rec['depth_mm']:.2f} mm")
        boxes = [("topleft", "\n".join(labels), "\n".join(values))]
        if self.source:
            boxes.append(("bottomleft", self.source, ""))
        return boxes

    def show(self) -> None:
        """Sync the window with the cell now."""
        if not self.running:
            return
        mj, h = self._mj, self.handle
        p = self.camera_target()
        with h.lock():
            h.cam.lookat[:] = p
            h.cam.azimuth = math.degrees(math.atan2(p[1], p[0])) + self.azimuth_deg
            for f in self._flags:
                h.opt.flags[f] = int(self.mating)
        if self.overlay:
            grid = {"topleft": mj.mjtGridPos.mjGRID_TOPLEFT, "bottomleft": mj.mjtGridPos.mjGRID_BOTTOMLEFT}
            h.set_texts([(mj.mjtFontScale.mjFONTSCALE_150, grid[g], a, b) for g, a, b in self.texts()])
        t0 = time.perf_counter()
        h.sync()                        # waits for the render thread's lock: a frame on software GL
        self._last_sync = time.perf_counter()
        # keep the waiting under a quarter of the wall time, so the pace holds on a slow machine
        self._gap_s = max(1.0 / SYNC_HZ, 0.5 * self._gap_s + 0.5 * 3.0 * (self._last_sync - t0))
        self.syncs += 1

    def wait_closed(self, poll_s: float = 0.1) -> None:
        """Block until the person closes the window."""
        while self.running:
            time.sleep(poll_s)

    def close(self, timeout_s: float = 10.0) -> None:
        """Close the window and wait for the viewer's thread to finish (see the module's doc)."""
        if self._own_advance:
            self.sim.advance = self._advance
        else:
            vars(self.sim).pop("advance", None)
        h, self.handle = self.handle, None
        if h is not None:
            h.close()
        if self._thread is not None:
            self._thread.join(timeout_s)
            self._thread = None


class MirrorView(LiveView):
    """`tal run --view --backend serial`: the window draws the cell model with the arm where the
    SIR-1's encoders say it is. Nothing is simulated: a thread reads `joints_deg()` (the backend's
    last commanded motor steps, a local read that sends nothing on the serial line) SYNC_HZ times a
    second and sets the model's joints kinematically, so the arm moves between the executor's
    records too (a free motion is many MOVEs). The part in the gripper is drawn where the cell
    model's grasp frame puts it (the serial cell cannot see it); a released part stays where it
    was last drawn. The overlay is the live one: line, phase, wrench, depth."""

    def __init__(self, sim, joints_deg, time_s, **kw):
        self._joints_deg, self._time_s = joints_deg, time_s
        self.held_obj: str | None = None
        super().__init__(sim, **kw)
        self._stop = threading.Event()
        self._poll = threading.Thread(target=self._follow, name="tal-mirror", daemon=True)
        self._poll.start()

    def on_record(self, rec: dict) -> None:
        super().on_record(rec)
        if rec.get("event") == "grasp":
            self.held_obj = rec.get("obj")
        elif rec.get("event") == "release":
            self.held_obj = None

    def mirror(self) -> None:
        """Set the model to the arm's joints (and the held part to the fingers), then forward."""
        from runtime.sim.cell import _to_m
        sim, mj = self.sim, self._mj
        sim.data.qpos[sim._jnt_qpos] = np.radians(np.asarray(self._joints_deg(), float))
        mj.mj_kinematics(sim.model, sim.data)
        if self.held_obj and self.held_obj in sim._objects:
            so = sim._objects[self.held_obj]
            T_obj = sim.hand_pose() @ sim.cell.tool.matrix() @ np.linalg.inv(so.obj.grasp.matrix())
            sim._place(so, _to_m(T_obj))
        mj.mj_forward(sim.model, sim.data)

    def camera_target(self) -> np.ndarray:
        if self.held_obj and self.held_obj in self.sim._objects:
            return self.sim.object_pose(self.held_obj)[:3, 3] / 1000.0
        return (self.sim.hand_pose()[:3, 3] - np.array([0.0, 0.0, 60.0])) / 1000.0

    def _follow(self) -> None:
        while not self._stop.wait(1.0 / SYNC_HZ):
            if not self.running:
                return
            with self.handle.lock():
                self.mirror()
            self.show()

    def texts(self):
        """The live overlay, its time the serial cell's (the model is not stepped)."""
        (grid, labels, values), *rest = super().texts()
        values = values.split("\n")
        values[1] = f"{self._time_s():.2f} s"
        return [(grid, labels, "\n".join(values)), *rest]

    def close(self, timeout_s: float = 10.0) -> None:
        self._stop.set()
        if self._poll.is_alive() and self._poll is not threading.current_thread():
            self._poll.join(timeout_s)
        super().close(timeout_s)
