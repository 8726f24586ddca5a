"""The task scheduler of chapter 6: it hands the assembling processor one task at a time and
reschedules a task that ends OBJFAIL or MATFAIL.

§6: "ASMFREE, which indicates that the assembling processor is free to accept a task from the
task scheduler"; "OBJFAIL ... Being aware of this situation the task scheduler will reschedul
the task"; "MATFAIL ... failed to mate the object within a given amount of time, TOUT."

The scheduler only decides what comes next. Putting the cell in a safe state after a failed try
(force relieved, the part put back where it was presented or let go in its place, the arm backed
off) is the executor's `recover()`; a part put back on the conveyor is presented again by the
next try's REQ.

Policy, per task:
* tries: the step's MAXTRY, else the cell's `[defaults] max_tries`;
* a try that fails for a reason another try cannot change (the plan: `invalid`, `unsupported`;
  the cell: `device`), or whose recovery did not leave the cell safe, or that left its part
  somewhere the presenter cannot present it from, is the last one;
* after the last failed try: `stop` (nothing more runs), or `skip`: every later task that
  depends on the failed one (`Step.depends_on`, from the assembly the checker tracks, followed
  transitively) is skipped, the independent ones run. A failure that leaves the cell unsafe (its
  recovery stopped short) or faulty (a device failure) stops the run under either policy.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import StrEnum

from runtime import plan as P
from runtime.bounds import MAX_TRIES
from runtime.executor import ASMFREE, Executor, StepResult
from runtime.recovery import RecoveryReport

# failures another try cannot change: the plan's own numbers or primitives, a device fault
NOT_RESCHEDULED = ("invalid", "unsupported", "device")


class Policy(StrEnum):
    STOP = "stop"
    SKIP = "skip"


class Status(StrEnum):
    DONE = "done"           # ended ASMFREE (on some try)
    FAILED = "failed"       # its last try failed
    SKIPPED = "skipped"     # a task it depends on failed
    NOT_RUN = "not_run"     # the run stopped before it


@dataclass
class Try:
    product: int
    number: int             # 1, 2, ...
    of: int                 # the tries this task has
    result: StepResult
    recovery: RecoveryReport | None = None
    rescheduled: bool = False         # failed, and the task is tried again
    last_why: str = ""                # failed, and why this was the task's last try

    def to_dict(self) -> dict:
        return {"product": self.product, "try": self.number, "of": self.of, **self.result.to_dict(),
                "recovery": None if self.recovery is None else self.recovery.to_dict(),
                "rescheduled": self.rescheduled, "last_why": self.last_why}


@dataclass
class TaskOutcome:
    product: int
    line: int
    source: str
    status: Status = Status.NOT_RUN
    tries: list[Try] = field(default_factory=list)
    because: tuple[int, ...] = ()     # SKIPPED: the failed lines it depends on
    last_why: str = ""                # FAILED: why no further try was made
    halts: bool = False               # FAILED leaving the cell unsafe or faulty: nothing more runs, whatever the policy

    @property
    def result(self) -> StepResult | None:
        return self.tries[-1].result if self.tries else None

    def to_dict(self) -> dict:
        return {"product": self.product, "line": self.line, "source": self.source, "status": str(self.status),
                "tries": len(self.tries), "because": list(self.because), "last_why": self.last_why,
                "halts": self.halts}


@dataclass
class ProductResult:
    number: int
    outcomes: list[TaskOutcome]
    time_s: float
    stopped: bool = False             # policy stop ended the run in this product

    @property
    def complete(self) -> bool:
        return all(o.status is Status.DONE for o in self.outcomes)


@dataclass
class ScheduleResult:
    products: list[ProductResult]
    changeovers: list[dict]
    time_s: float
    wall_s: float
    policy: Policy
    asked: int = 1                    # products asked for (--repeat)
    injected: list = field(default_factory=list)    # faults injected on purpose (runtime/scheduler/inject)

    @property
    def outcomes(self) -> list[TaskOutcome]:
        return [o for p in self.products for o in p.outcomes]

    @property
    def tries(self) -> list[Try]:
        return [t for o in self.outcomes for t in o.tries]

    @property
    def steps(self) -> list[StepResult]:
        """The final result of each task that ran (the executor's RunResult.steps)."""
        return [o.tries[-1].result for o in self.outcomes if o.tries]

    @property
    def reschedules(self) -> int:
        return sum(len(o.tries) - 1 for o in self.outcomes if o.tries)

    def count(self, status: Status) -> int:
        return sum(o.status is status for o in self.outcomes)

    @property
    def ok(self) -> bool:
        return len(self.products) == self.asked and all(p.complete for p in self.products)

    @property
    def last_recovery(self) -> RecoveryReport | None:
        return next((t.recovery for t in reversed(self.tries) if t.recovery is not None), None)

    def counts(self) -> dict:
        return {"tasks": len(self.outcomes), "tries": len(self.tries), "reschedules": self.reschedules,
                **{str(s): self.count(s) for s in Status},
                "products_asked": self.asked, "products_run": len(self.products),
                "products_complete": sum(p.complete for p in self.products)}


class Scheduler:
    """Dispatches a plan's steps on an executor, one at a time, rescheduling failed ones.

    `before_try(product, line, number)` is called as each try is dispatched (a fault injector
    arms itself there); `on_try(Try)` after each try; `on_skip(TaskOutcome)` for a skipped task."""

    def __init__(self, executor: Executor, policy: str | None = None, max_tries: int | None = None,
                 before_try=None, on_try=None, on_skip=None):
        d = executor.model.defaults
        self.ex = executor
        self.policy = Policy(policy or d.on_failure)
        self.default_tries = max_tries or d.max_tries
        if not (isinstance(self.default_tries, int) and 1 <= self.default_tries <= MAX_TRIES):
            raise ValueError(f"max_tries is {self.default_tries!r}, not a whole number from 1 to {MAX_TRIES}")
        self.before_try, self.on_try, self.on_skip = before_try, on_try, on_skip

    def tries_of(self, step: P.Step) -> int:
        return step.max_tries or self.default_tries

    def run(self, plan: P.Plan, products: int = 1, changeover=None) -> ScheduleResult:
        """Assemble `products` products in a row; between two, `changeover(number)` unloads the
        finished one and sets up the next base part, and returns its record (runtime/scheduler/
        changeover.py). Policy stop ends the whole run at the first task that fails for good."""
        if products > 1 and changeover is None:
            raise ValueError("more than one product needs a changeover between them")
        self.ex.refuse_unexecutable(plan)         # PlanRefused: nothing moves
        cell = self.ex.cell
        t0, w0 = cell.time_s(), time.perf_counter()
        done, changes = [], []
        for k in range(1, products + 1):
            if k > 1:
                changes.append(changeover(k))
            p = self.run_product(plan, k)
            done.append(p)
            if p.stopped:
                break
        return ScheduleResult(done, changes, cell.time_s() - t0, time.perf_counter() - w0, self.policy, products)

    def run_product(self, plan: P.Plan, product: int = 1) -> ProductResult:
        t0 = self.ex.cell.time_s()
        outcomes: list[TaskOutcome] = []
        lost: set[int] = set()            # lines failed or skipped: what depends on them cannot be done
        stopped = False
        for step in plan.steps:
            o = TaskOutcome(product, step.line, step.source)
            outcomes.append(o)
            if stopped:
                continue
            because = tuple(n for n in step.depends_on if n in lost)
            if because:
                o.status, o.because = Status.SKIPPED, because
                lost.add(step.line)
                self._event(step.line, "skip", product=product, because=list(because), source=step.source)
                if self.on_skip:
                    self.on_skip(o)
                continue
            self._dispatch(step, o)
            if o.status is Status.FAILED:
                lost.add(step.line)
                stopped = self.policy is Policy.STOP or o.halts
        return ProductResult(product, outcomes, self.ex.cell.time_s() - t0, stopped)

    def _dispatch(self, step: P.Step, o: TaskOutcome) -> None:
        n_tries = self.tries_of(step)
        for number in range(1, n_tries + 1):
            # dispatched on ASMFREE: the previous task ended, or its failed try was recovered
            self._event(step.line, "try", product=o.product, of=n_tries, source=step.source, **{"try": number})
            if self.before_try:
                self.before_try(o.product, step.line, number)
            r = self.ex.run_step(step)         # an operator's stop (KeyboardInterrupt) propagates
            t = Try(o.product, number, n_tries, r)
            o.tries.append(t)
            if r.robstate == ASMFREE:
                o.status = Status.DONE
                self._notify(t)
                return
            t.recovery = self.ex.recover(r)
            why = self._final(r, t.recovery)
            if why is None and number == n_tries:
                why = f"its {n_tries} {'try' if n_tries == 1 else 'tries'} are used up"
            if why is not None:
                o.status, o.last_why, t.last_why = Status.FAILED, why, why
                # the cell is not ASMFREE: no task may be dispatched on it, dependent or not
                o.halts = r.failure == "device" or not t.recovery.ok
                self._event(step.line, "failed", product=o.product, robstate=r.robstate, failure=r.failure,
                            tries=number, why=why, policy=str(self.policy), halts=o.halts)
                self._notify(t)
                return
            t.rescheduled = True
            self._event(step.line, "reschedule", product=o.product, robstate=r.robstate, failure=r.failure,
                        next_try=number + 1, of=n_tries)
            self._notify(t)

    @staticmethod
    def _final(r: StepResult, rep: RecoveryReport) -> str | None:
        """Why this failed try must be the task's last, or None when another try may succeed."""
        if r.failure in NOT_RESCHEDULED:
            return f"a {r.failure} failure is not changed by another try"
        if not rep.ok:
            return f"the recovery did not leave the cell safe ({rep.problem})"
        if rep.left:
            obj, where = next(iter(rep.left.items()))
            return f"{obj} was not put back where the presenter can present it again ({where})"
        return None

    def _notify(self, t: Try) -> None:
        if self.on_try:
            self.on_try(t)

    def _event(self, line: int, event: str, **kw) -> None:
        self.ex.trace.write(t=self.ex.cell.time_s(), line=line, prim="", event=event, **kw)
