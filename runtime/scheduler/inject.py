"""Faults injected on purpose, to see the task scheduler reschedule (`tal run --inject`).

A fault is named for a task's line, a kind and the tries it hits (default: the first):
* objfail: the gripper is not closed on the part, and the cell reports that it closed on
  nothing (as a grasp that missed the part at the end of the belt, §6 OBJFAIL);
* matfail: `cycles` control cycles after the grasp (default: one second of the cell's control
  loop, 19 cycles at the thesis cell's paced 18.6 Hz, in the contact or the mating), the motion is stopped as by a safety stop of kind
  `injected`: MATFAIL with the part wherever the mating had brought it, which the executor's
  recovery must then undo.
Every injection is written to the trace (`inject` records), and the failure it causes says
`injected`, so a result is never mistaken for the cell's own.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from runtime.cell import SafetyStop
from runtime.scheduler.wrap import CellWrapper

KINDS = ("objfail", "matfail")
DEFAULT_S = 1.0           # a matfail without @CYCLES: this long into the contact (the loop's rate varies)


@dataclass(frozen=True)
class Fault:
    line: int
    kind: str
    tries: tuple[int, ...] = (1,)
    cycles: int | None = None           # None: DEFAULT_S of the cell's loop

    def text(self) -> str:
        at = f"@{self.cycles}" if self.kind == "matfail" and self.cycles is not None else ""
        return f"{self.line}:{self.kind}{at}:{','.join(map(str, self.tries))}"


_SPEC = re.compile(r"(\d+):(objfail|matfail)(?:@(\d+))?(?::(\d+(?:,\d+)*))?", re.IGNORECASE)


def parse_fault(spec: str) -> Fault:
    """LINE:KIND[@CYCLES][:TRY,TRY...], e.g. 7:matfail, 7:objfail:1,2, 8:matfail@500:1."""
    m = _SPEC.fullmatch(spec.strip())
    if not m:
        raise ValueError(f"{spec!r} is not LINE:objfail|matfail[@CYCLES][:TRY,...] (e.g. 7:matfail or 7:objfail:1,2)")
    tries = tuple(int(x) for x in m.group(4).split(",")) if m.group(4) else (1,)
    cycles = int(m.group(3)) if m.group(3) else None
    if not all(t >= 1 for t in tries) or (cycles is not None and cycles < 1):
        raise ValueError(f"{spec!r}: tries and cycles count from 1")
    return Fault(int(m.group(1)), m.group(2).lower(), tries, cycles)


class FaultyCell(CellWrapper):
    """The cell, failing where the faults say. `arm()` is the scheduler's before_try hook."""

    def __init__(self, inner, faults: list[Fault], trace=None):
        super().__init__(inner)
        self.faults = list(faults)
        self.trace = trace
        self.injected: list[dict] = []
        self.armed: list[dict] = []
        self._armed: Fault | None = None
        self._where = (0, 0, 0)
        self._cycles: int | None = None    # control cycles since the grasp (None: not grasped yet)

    def arm(self, product: int, line: int, number: int) -> None:
        self._where = (product, line, number)
        self._armed = next((f for f in self.faults if f.line == line and number in f.tries), None)
        self._cycles = None
        if self._armed is not None:
            self.armed.append({"product": product, "line": line, "try": number, "kind": self._armed.kind})

    def missed(self) -> list[dict]:
        """Faults armed for a try that never came to the point of injecting them (a matfail on a task
        with fewer control cycles after its grasp, an objfail on a task that grasps nothing)."""
        done = [(i["product"], i["line"], i["try"]) for i in self.injected]
        return [a for a in self.armed if (a["product"], a["line"], a["try"]) not in done]

    def _inject(self, kind: str, detail: str) -> None:
        product, line, number = self._where
        rec = {"product": product, "line": line, "try": number, "kind": kind, "detail": detail}
        self.injected.append(rec)
        if self.trace is not None:
            self.trace.write(t=self.time_s(), prim="", event="inject", **rec)
        self._armed = None                 # once per try: the recovery runs undisturbed

    def grasp(self, obj: str) -> bool:
        if self._armed is not None and self._armed.kind == "objfail":
            self._inject("objfail", f"the gripper was not closed on {obj}")
            return False
        ok = self.inner.grasp(obj)
        if ok and self._cycles is None:
            self._cycles = 0
        return ok

    def _tick(self) -> None:
        f = self._armed
        if f is None or f.kind != "matfail" or self._cycles is None:
            return
        self._cycles += 1
        limit = f.cycles or max(1, round(DEFAULT_S / self.inner.cycle_s))
        if self._cycles >= limit:
            detail = f"motion stopped {limit} control cycles after the grasp"
            self._inject("matfail", detail)
            raise SafetyStop("injected", f"a MATFAIL made on purpose: {detail}")

    def servo_flange(self, pose) -> None:
        self.inner.servo_flange(pose)
        self._tick()

    def mating_io(self, peg_side: str, hole_side: str):
        return _FaultyIO(self.inner.mating_io(peg_side, hole_side), self._tick)


class _FaultyIO:
    def __init__(self, io, tick):
        self._io, self._tick = io, tick

    def move(self, *args, **kw):
        out = self._io.move(*args, **kw)
        self._tick()
        return out

    def __getattr__(self, name):
        return getattr(self._io, name)
