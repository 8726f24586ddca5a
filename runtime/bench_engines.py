"""Where bench trials run: this machine's process pool, or a Ray cluster.

    engine = make_engine("ray", workers=2)            # or "local"; address= joins a cluster
    for outcome in engine.imap_unordered(fn, tasks):  # results as they finish, any order
        ...
    engine.close()

A trial is a pure function of its task (runtime.bench), so the engine and the
number of workers change only the order results come back in. Ray is an
optional extra (pip install -e '.[ray]'); without it make_engine("ray")
raises EngineUnavailable with one line that says so. Ray schedules; this
module only keeps a bounded number of trials in flight, so a killed campaign
loses only those.
"""
from __future__ import annotations

import multiprocessing.pool
import platform
from typing import Callable, Iterable, Iterator, Optional

ENGINES = ("local", "ray")


class EngineUnavailable(Exception):
    """The engine cannot run here (Ray not installed, the cluster not reachable)."""


def fingerprint() -> dict:
    """What a trial's numbers depend on besides its task: the same on every worker, or
    the results of a mixed cluster may differ bit for bit."""
    import numpy
    try:
        import mujoco
        mj = mujoco.__version__
    except ImportError:                      # the quasi-static cell needs no MuJoCo
        mj = None
    return {"python": platform.python_version(), "numpy": numpy.__version__, "mujoco": mj,
            "machine": platform.machine()}


class LocalEngine:
    """Today's pool: `workers` processes on this machine (1: in this process)."""
    name = "local"

    def __init__(self, workers: int = 1, mp_context: str = "spawn"):
        if workers < 1:
            raise ValueError("need at least one worker")
        self.workers = workers
        self.mp_context = mp_context
        self.mismatches: list = []            # one machine: none
        self._pool: multiprocessing.pool.Pool | None = None   # kept from one map to the next (tal tune maps many)

    def imap_unordered(self, fn: Callable, tasks: Iterable) -> Iterator:
        tasks = list(tasks)
        if self.workers == 1 or len(tasks) <= 1:
            for t in tasks:
                yield fn(t)
            return
        if self._pool is None:
            import multiprocessing as mp
            self._pool = mp.get_context(self.mp_context).Pool(self.workers)
        yield from self._pool.imap_unordered(fn, tasks, chunksize=1)

    def describe(self) -> str:
        return f"local, {self.workers} worker{'s' if self.workers > 1 else ''}"

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


def _ray():
    try:
        import ray
    except ImportError:
        raise EngineUnavailable("--engine ray needs Ray, an optional extra: pip install -e '.[ray]'") from None
    return ray


def _reachable(address: str, timeout_s: float = 5.0) -> None:
    """A HOST:PORT with nothing listening is said at once (Ray itself retries for minutes)."""
    import socket
    host, sep, port = address.rpartition(":")
    if not sep or "://" in address or not port.isdigit():
        return                                   # "auto", "ray://...": Ray's own to resolve
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except OSError as exc:
        raise EngineUnavailable(f"no Ray cluster answers at {address} ({exc.strerror or exc})") from None


def _remote_call(fn, task):
    """What a Ray worker runs: the trial, and the worker's fingerprint to compare with the driver's."""
    return fn(task), fingerprint()


class RayEngine:
    """Trials as Ray tasks (one CPU each). No address: a Ray cluster of `workers`
    CPUs on this machine, started here and stopped by close(); an address
    ("HOST:PORT" or "auto"): join that cluster and ship this checkout's
    `runtime` package to it (runtime_env py_modules), so every node runs the
    driver's code."""
    name = "ray"

    def __init__(self, workers: int = 1, address: Optional[str] = None, in_flight_per_cpu: int = 2):
        ray = _ray()
        self._ray = ray
        self.address = address
        self._started = False
        if address:
            _reachable(address)
        if not ray.is_initialized():
            import logging
            import runtime
            kw = dict(include_dashboard=False, logging_level=logging.WARNING, log_to_driver=False)
            try:
                if address:
                    ray.init(address=address, runtime_env={"py_modules": [runtime]}, **kw)
                else:
                    # "local": a new cluster even where one runs (ray.init() alone would join it)
                    ray.init(address="local", num_cpus=workers, object_store_memory=200 * 1024 * 1024, **kw)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise EngineUnavailable(f"cannot start or join the Ray cluster"
                                        f"{' at ' + address if address else ''}: {exc}".splitlines()[0]) from None
            self._started = True
        self.workers = int(ray.cluster_resources().get("CPU", workers))
        self.in_flight = max(1, in_flight_per_cpu * self.workers)
        self.mine = fingerprint()
        self.mismatches: list = []            # (task index, the worker's fingerprint) where it differs

    def imap_unordered(self, fn: Callable, tasks: Iterable) -> Iterator:
        ray = self._ray
        call = ray.remote(num_cpus=1)(_remote_call)
        fn_ref = ray.put(fn)
        todo = list(enumerate(tasks))
        todo.reverse()
        pending: dict = {}
        while todo or pending:
            while todo and len(pending) < self.in_flight:
                i, t = todo.pop()
                pending[call.remote(fn_ref, t)] = i
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                i = pending.pop(ref)
                try:
                    out, fp = ray.get(ref)
                except ray.exceptions.RayError as exc:       # a worker died (Ray has retried it): stop here
                    raise EngineUnavailable(f"a Ray task failed: {type(exc).__name__}: "
                                            f"{str(exc).splitlines()[0] if str(exc) else ''}") from None
                if fp != self.mine:
                    self.mismatches.append((i, fp))
                yield out

    def describe(self) -> str:
        where = f"cluster at {self.address}" if self.address else "a local Ray cluster"
        return f"ray, {where}, {self.workers} CPUs"

    def close(self) -> None:
        if self._started:
            self._ray.shutdown()
            self._started = False


def make_engine(name: str, workers: int = 1, address: Optional[str] = None):
    if name == "local":
        if address:
            raise ValueError("--address is for --engine ray")
        return LocalEngine(workers)
    if name == "ray":
        return RayEngine(workers, address)
    raise ValueError(f"unknown engine {name!r}; known: {', '.join(ENGINES)}")
