"""`tal run --render` over the whole run: free motion too, from far enough to see the arm.

The Recorder (runtime/sim/render.py) takes a frame when it is handed a control
cycle; free motion has none (the backend steps the cell itself). Here the cell's
advance() is followed too, so a frame is due every 1/fps s of cell time whatever
the arm is doing, labelled with the instruction and what it is doing (from the
trace records: `move approach`, `grasp`, ...; a control cycle's phase, wrench and
depth while one runs).

    rec = whole_run_recorder(sim, trace)     # RenderUnavailable without OpenGL
    Executor(..., trace=trace, on_cycle=rec)
"""
from __future__ import annotations

from runtime.sim.render import Recorder

WIDTH, HEIGHT = 480, 360          # within the model's 640x480 offscreen buffer
DISTANCE_M = 0.55                 # the arm's forearm, the gripper and the part in view


class WholeRunRecorder(Recorder):
    def __init__(self, sim, trace=None, **kw):
        kw.setdefault("width", WIDTH)
        kw.setdefault("height", HEIGHT)
        kw.setdefault("distance_m", DISTANCE_M)
        kw.setdefault("elevation_deg", -25.0)
        super().__init__(sim, **kw)
        self._label_rec: dict | None = None
        self._own_advance = "advance" in vars(sim)
        self._advance = sim.advance
        sim.advance = self._advance_and_capture
        if trace is not None:
            write = trace.write

            def traced(**rec):
                write(**rec)
                self._note(rec)
            trace.write = traced

    @property
    def label(self) -> dict | None:
        """What the next frame's label says: the task's line and the arm's phase (None before a task)."""
        return None if self._label_rec is None else dict(self._label_rec)

    def _note(self, rec: dict) -> None:
        """What the arm is doing, from a trace record (a cycle's own record labels its frame)."""
        ev = rec.get("event")
        if ev == "task":
            self._label_rec = {"line": rec.get("line"), "phase": ""}
        elif ev in ("move", "grasp", "release", "dwell", "grant") and self._label_rec is not None:
            self._label_rec = {"line": rec.get("line"), "phase": f"{ev} {rec.get('why') or rec.get('obj') or ''}".strip()}

    def capture(self, record: dict | None = None) -> bool:
        if record is not None:
            self._label_rec = {**record}
        return super().capture(record)

    __call__ = capture

    def _advance_and_capture(self, seconds: float) -> None:
        self._advance(seconds)
        super().capture(self._label_rec)

    def close(self) -> None:
        if getattr(self, "_advance", None) is not None:
            if self._own_advance:
                self.sim.advance = self._advance
            else:
                vars(self.sim).pop("advance", None)
            self._advance = None
        super().close()
