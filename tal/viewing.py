"""`tal run --view`: the live MuJoCo window (runtime/sim/viewer.py) wired to a run: the
simulated cell itself, or with --backend serial a mirror of the real arm on the cell model.

cmd_run adds the options with add_arguments() and runs the plan through run():
without --view that is just the run; with it, a window follows the run and
is closed (its thread joined) before the process exits, whatever happens.
"""
from __future__ import annotations

import sys

from tal.cli import UsageError


def add_arguments(parser):
    parser.add_argument("--view", action="store_true",
                        help="watch the run in MuJoCo's viewer (needs a display; without one the run goes on)")
    parser.add_argument("--speed", type=float, default=1.0, metavar="X",
                        help="--view: cell seconds per wall second (default 1: real time)")


def check(args) -> None:
    """Usage errors of the options, before anything is built."""
    if getattr(args, "view", False):
        if args.backend != "sim" and getattr(args, "speed", 1.0) != 1.0:
            raise UsageError("--speed is for the simulated cell: a serial cell runs in real time")
        if not args.speed > 0:
            raise UsageError("--speed must be > 0")
    elif getattr(args, "speed", 1.0) != 1.0:
        raise UsageError("--speed is for --view")


def open_view(args, backend, executor, prog: str = "tal run"):
    """A LiveView hooked to the executor (its on_cycle and its trace), or None: no --view, or no display
    (said in one line; the run goes on)."""
    if not getattr(args, "view", False):
        return None
    from runtime.sim.viewer import ViewerUnavailable, display_problem
    problem = display_problem()
    if problem is None:
        try:
            view = view_of(backend, args.speed)
        except ViewerUnavailable as exc:
            problem = str(exc)
    if problem is not None:
        print(f"{prog}: no viewer: {problem}; the run goes on without it", file=sys.stderr)
        return None
    before = executor.on_cycle

    def on_cycle(rec):
        if before is not None:
            before(rec)
        view.on_cycle(rec)
    executor.on_cycle = on_cycle
    # every record the executor writes (task, move, ...) tells the view what is being done
    trace = executor.trace
    own, write = "write" in vars(trace), trace.write     # (--render may have wrapped it already)

    def traced(**rec):
        write(**rec)
        view.on_record(rec)
    trace.write = traced

    def unhook():
        if own:
            trace.write = write
        else:
            vars(trace).pop("write", None)
    view.unhook = unhook
    return view


def view_of(backend, speed: float):
    """The simulated cell's own window, or for a serial cell its mirror: the cell model with the
    arm where the SIR-1's encoders say it is (runtime/sim/viewer.py, MirrorView)."""
    from runtime.sim.viewer import LiveView, MirrorView
    if hasattr(backend, "sim"):
        return LiveView(backend.sim, speed=speed)
    from runtime.sim.cell import SimCell
    return MirrorView(SimCell.from_cell(backend.model, seed=0), backend.joints_deg, backend.time_s)


def close_view(view, hold: bool | None = None) -> None:
    """Keep the window until the person closes it (at a terminal), then close it and join its thread."""
    if view is None:
        return
    if hold is None:
        hold = sys.stdin.isatty() and sys.stdout.isatty()
    try:
        if hold and view.running:
            print("viewer: the run is over; close the window to finish", file=sys.stderr, flush=True)
            view.wait_closed()
    finally:
        view.close()
        getattr(view, "unhook", lambda: None)()


def run(args, backend, executor, body):
    """body() (the run of the plan), followed in the viewer when --view asks for it."""
    view = open_view(args, backend, executor)
    try:
        res = body()
    except BaseException:               # Ctrl-C, a crash: close at once, do not wait for the person
        close_view(view, hold=False)
        raise
    close_view(view)
    return res


class SessionView:
    """`tal repl --view`: a window on the session's cell. A `:reset` builds a new cell (a new
    backend and executor), so the window is closed and opened again on the new one."""

    def __init__(self, args, session):
        self.args, self.session, self.view, self.off = args, session, None, False
        self._open()
        reset = session.reset

        def reset_and_view():
            self.close()
            reset()
            self._open()
        session.reset = reset_and_view

    def _open(self):
        if self.off:                  # said once already: no display
            return
        self.view = open_view(self.args, self.session.backend, self.session.executor, prog="tal repl")
        self.off = self.view is None

    def close(self):
        close_view(self.view, hold=False)
        self.view = None


def follow_session(args, session):
    """A SessionView when --view asks for one (None otherwise)."""
    return SessionView(args, session) if getattr(args, "view", False) else None
