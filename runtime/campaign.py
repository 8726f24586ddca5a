"""Bench campaigns: a grid of trials from a TOML file, streamed to a JSONL
results file as each trial finishes, resumable.

    [campaign]
    program = "../programs/peg_in_hole.tal"   # relative to this file
    line = 5                                  # the insertion (default: the first)
    trials = 50                               # per strategy, per grid cell and seed
    reduced = true                            # the reduced scene (only the bench's hole cut)
    ideal_sensor = false
    rcc = true                                # the cell model's RCC mounted (false: off; absent: as its `fitted` says)
    [grid]
    strategies = ["thesis", "admittance"]
    lateral_mm = [0.5, 1.0]                   # ± range of the drawn lateral error
    tilt_deg = [0.5, 1.0]
    clearance_mm = [0.033, 0.1]               # D - d; "cell" = the cell model's parts
    friction = ["cell", 0.2]
    rate_hz = ["cell", 40]                    # the control loop; "cell" = what its serial lines allow
    seeds = [1, 2]

A trial's key is its grid cell (every swept variable), strategy, seed and
index; its result depends on nothing else (runtime.bench), so a rerun skips
the keys already in the results file and the order trials finish in does not
matter. The file's first line is a header: the campaign's hash (the campaign,
the program's and the cell model's texts), the git commit and the MuJoCo
version; a resume refuses a file whose header differs. A torn last line (a
killed run) is dropped; every other line is one trial, valid JSON (no NaN).
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import subprocess
import tomllib
from dataclasses import asdict, dataclass, field, replace
from typing import Callable, Iterator, Optional, TextIO

from runtime.bench import SimTrialFactory, TrialOutcome, draw_trials, run_one

SWEPT = ("lateral_mm", "tilt_deg", "clearance_mm", "friction", "rate_hz")
CELL = "cell"                            # a grid value: the cell model's own
FORMAT = "tal-bench-campaign/1"


class CampaignError(Exception):
    """A campaign file or a results file that cannot be used; the message says where and why."""


@dataclass(frozen=True)
class Campaign:
    path: str
    program: str                         # the program's path (as the campaign file gives it, resolved)
    line: Optional[int]
    trials: int
    strategies: tuple
    grid: dict                           # swept variable -> tuple of values (CELL or a number)
    seeds: tuple
    reduced: bool = False
    ideal_sensor: bool = False
    results: str = ""                    # the results file
    strategy_params: dict = field(default_factory=dict)   # strategy -> {param: value} (tal tune)
    rcc: Optional[bool] = None           # the cell model's RCC: None as its `fitted` says, True on, False off

    def cells(self) -> list[dict]:
        """Every grid cell: a value of each swept variable."""
        return [dict(zip(SWEPT, vals)) for vals in itertools.product(*(self.grid[k] for k in SWEPT))]

    def size(self) -> int:
        return len(self.cells()) * len(self.seeds) * len(self.strategies) * self.trials

    def as_dict(self) -> dict:
        """What the hash covers (not where the files are)."""
        return {"line": self.line, "trials": self.trials, "strategies": list(self.strategies),
                "grid": {k: list(v) for k, v in self.grid.items()}, "seeds": list(self.seeds),
                "reduced": self.reduced, "ideal_sensor": self.ideal_sensor,
                "strategy_params": self.strategy_params,
                # only when set, so the campaigns from before the key keep their hash
                **({} if self.rcc is None else {"rcc": self.rcc})}


def load_campaign(path: str) -> Campaign:
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError:
        raise CampaignError(f"{path}: file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise CampaignError(f"{path}: TOML syntax error: {exc}") from None
    except OSError as exc:
        raise CampaignError(f"{path}: cannot read the file: {exc.strerror}") from None
    return parse_campaign(data, path)


def parse_campaign(data: dict, path: str) -> Campaign:
    def bad(key, why):
        return CampaignError(f"{path}: {key}: {why}")
    unknown = set(data) - {"campaign", "grid"}
    if unknown:
        raise bad(sorted(unknown)[0], "unknown table (a campaign has [campaign] and [grid])")
    c, g = data.get("campaign", {}), data.get("grid", {})
    known_c = {"program", "line", "trials", "reduced", "ideal_sensor", "rcc", "results"}
    for k in c:
        if k not in known_c:
            raise bad(f"campaign.{k}", f"unknown key; known: {', '.join(sorted(known_c))}")
    for k in g:
        if k not in (*SWEPT, "strategies", "seeds"):
            raise bad(f"grid.{k}", f"unknown key; known: strategies, seeds, {', '.join(SWEPT)}")
    if not isinstance(c.get("program"), str):
        raise bad("campaign.program", "give the program's path (relative to the campaign file)")
    here = os.path.dirname(os.path.abspath(path))
    program = os.path.normpath(os.path.join(here, c["program"]))
    line = c.get("line")
    if line is not None and (not isinstance(line, int) or isinstance(line, bool) or line < 1):
        raise bad("campaign.line", "a line number, at least 1")
    trials = c.get("trials", 20)
    if not isinstance(trials, int) or isinstance(trials, bool) or trials < 1:
        raise bad("campaign.trials", "a whole number of trials, at least 1")
    for k in ("reduced", "ideal_sensor", "rcc"):
        if not isinstance(c.get(k, False), bool):
            raise bad(f"campaign.{k}", "true or false")
    strategies = g.get("strategies", ["thesis", "admittance"])
    if not (isinstance(strategies, list) and strategies and all(isinstance(s, str) for s in strategies)):
        raise bad("grid.strategies", "a list of strategy names")
    from runtime.control import STRATEGIES
    for s in strategies:
        if s not in STRATEGIES:
            raise bad("grid.strategies", f"unknown strategy {s!r}; known: {', '.join(sorted(STRATEGIES))}")
    if len(set(strategies)) != len(strategies):
        raise bad("grid.strategies", "a strategy given twice")
    seeds = g.get("seeds", [1])
    if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                                      for s in seeds)) or len(set(seeds)) != len(seeds):
        raise bad("grid.seeds", "a list of distinct whole numbers >= 0")
    defaults = {"lateral_mm": [1.0], "tilt_deg": [1.0], "clearance_mm": [CELL], "friction": [CELL], "rate_hz": [CELL]}
    grid = {}
    for k in SWEPT:
        vals = g.get(k, defaults[k])
        if not isinstance(vals, list):
            vals = [vals]
        if not vals:
            raise bad(f"grid.{k}", "an empty list sweeps nothing: leave the key out for the default")
        out: list[str | float] = []
        for v in vals:
            if v == CELL and k not in ("lateral_mm", "tilt_deg"):
                out.append(CELL)
            elif isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0:
                out.append(float(v))
            else:
                allowed = "a number >= 0" + ("" if k in ("lateral_mm", "tilt_deg") else f' or "{CELL}"')
                raise bad(f"grid.{k}", f"{v!r} is not {allowed}")
        if len(set(map(str, out))) != len(out):
            raise bad(f"grid.{k}", "a value given twice")
        grid[k] = tuple(out)
    results = c.get("results") or os.path.splitext(os.path.basename(path))[0] + ".results.jsonl"
    if not isinstance(results, str):
        raise bad("campaign.results", "a file name")
    return Campaign(path, program, line, trials, tuple(strategies), grid, tuple(seeds),
                    c.get("reduced", False), c.get("ideal_sensor", False), os.path.join(here, results),
                    rcc=c.get("rcc"))


# -- the trials ---------------------------------------------------------------
def factory_for(base: SimTrialFactory, cell: dict) -> SimTrialFactory:
    """The trial factory of one grid cell."""
    num = lambda v: None if v == CELL else v          # noqa: E731
    return replace(base, clearance_mm=num(cell["clearance_mm"]), friction=num(cell["friction"]),
                   rate_hz=0.0 if cell["rate_hz"] == CELL else cell["rate_hz"])


def trial_key(cell: dict, strategy: str, seed: int, index: int) -> str:
    """The trial's key, one canonical string (the results file's `key`)."""
    return json.dumps({**cell, "strategy": strategy, "seed": seed, "index": index}, sort_keys=True)


def tasks(campaign: Campaign, base: SimTrialFactory, params, strategy_objects: dict) -> Iterator[tuple]:
    """Every trial of the campaign, grid cell by grid cell (so a worker's cell cache is reused):
    (key, factory, params, strategy, spec). The grasp and fixture errors are the cell model's."""
    for cell in campaign.cells():
        f = factory_for(base, cell)
        cond = f.conditions()
        for seed in campaign.seeds:
            specs = draw_trials(campaign.trials, seed, cell["lateral_mm"], cell["tilt_deg"],
                                cond["grasp_axial_mm"], cond["fixture_mm"], cond["fixture_deg"])
            for s in campaign.strategies:
                for spec in specs:
                    yield trial_key(cell, s, seed, spec.index), f, params, strategy_objects.get(s, s), spec


def run_task(task) -> tuple[str, TrialOutcome]:
    key, f, params, strategy, spec = task
    return key, run_one(f, params, strategy, spec)


def check_cells(campaign: Campaign, base: SimTrialFactory) -> None:
    """Every grid cell's conditions, before the first trial: a ValueError names the first bad one."""
    for cell in campaign.cells():
        try:
            factory_for(base, cell).conditions()
        except ValueError as exc:
            shown = ", ".join(f"{k} {v}" for k, v in cell.items())
            raise CampaignError(f"{campaign.path}: grid cell ({shown}): {exc}") from None


# -- the results file ---------------------------------------------------------
def campaign_hash(campaign: Campaign, program_text: str, cell_text: str) -> str:
    h = hashlib.sha256()
    h.update(json.dumps({"format": FORMAT, "campaign": campaign.as_dict()}, sort_keys=True).encode())
    for text in (program_text, cell_text):
        h.update(b"\0" + text.encode())
    return h.hexdigest()[:16]


def git_commit() -> Optional[str]:
    """The commit of the checkout the code runs from ('+dirty' with local changes); None outside git."""
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        head = subprocess.run(["git", "-C", here, "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "-C", here, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        return None
    return head.stdout.strip() + ("+dirty" if dirty else "")


def header(campaign: Campaign, program_text: str, cell_text: str, conditions: dict) -> dict:
    try:
        import mujoco
        mj = mujoco.__version__
    except ImportError:
        mj = None
    return {"format": FORMAT, "campaign_hash": campaign_hash(campaign, program_text, cell_text),
            "git_commit": git_commit(), "mujoco": mj, "campaign": campaign.as_dict(),
            "program": os.path.basename(campaign.program), "conditions": conditions}


# what must agree for a resume
MATCHED = ("format", "campaign_hash", "git_commit", "mujoco")


def clean(x):
    """JSON without NaN or infinities: None for them, also inside lists and dicts."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    return x


def outcome_record(key: str, o: TrialOutcome) -> dict:
    return clean({"key": json.loads(key), **asdict(o)})


def read_results(path: str, repair: bool = False) -> tuple[Optional[dict], list[dict]]:
    """The header and the trial records of a results file. A torn last line (no
    newline, or not JSON) is left out, and cut off the file when `repair`; a bad
    line before the last is an error."""
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        return None, []
    except OSError as exc:
        raise CampaignError(f"{path}: cannot read the file: {exc.strerror}") from None
    lines = raw.split(b"\n")
    good_end = 0
    head, rows = None, []
    for n, line in enumerate(lines):
        last = n == len(lines) - 1
        if not line.strip():
            if not last:
                good_end += len(line) + 1
            continue
        try:
            rec = json.loads(line)
            if last:                     # complete JSON but no newline: written, not flushed whole
                raise ValueError("no newline")
        except ValueError:
            if last:
                break
            raise CampaignError(f"{path}:{n + 1}: not a JSON line (a results file is one JSON object a line)") from None
        if head is None:                 # the first line that is not blank is the header
            if not (isinstance(rec, dict) and rec.get("format") == FORMAT):
                raise CampaignError(f"{path}:{n + 1}: not a bench campaign's results file (no {FORMAT} header)")
            head = rec
        elif isinstance(rec, dict) and isinstance(rec.get("key"), dict):
            rows.append(rec)
        else:
            raise CampaignError(f"{path}:{n + 1}: not a trial record (an object with a \"key\")")
        good_end += len(line) + 1
    if repair and good_end < len(raw):
        with open(path, "r+b") as f:
            f.truncate(good_end)
    return head, rows


def done_keys(path: str, head: dict, repair: bool = False) -> set:
    """The keys of the trials already in the results file (none for a new file); CampaignError
    when its header is another campaign's or code's (MATCHED)."""
    old, rows = read_results(path, repair=repair)
    if old is not None:
        diff = [k for k in MATCHED if old.get(k) != head.get(k)]
        if diff:
            says = "; ".join(f"{k} {old.get(k)!r} in the file, {head.get(k)!r} now" for k in diff)
            raise CampaignError(f"{path}: the results of another campaign or code ({says}); "
                                f"give another results file or remove this one")
    return {json.dumps(r["key"], sort_keys=True) for r in rows}


def open_results(path: str, head: dict) -> tuple[set, TextIO]:
    """The keys already done and the file open for appending. A new file gets the
    header; an old one must have the same header (MATCHED), else CampaignError."""
    done = done_keys(path, head, repair=True)
    if os.path.exists(path) and os.path.getsize(path) > 0:
        f = open(path, "a", encoding="utf-8")
    else:                                # new, or only a torn header (cut off above)
        f = open(path, "w", encoding="utf-8")
        f.write(json.dumps(clean(head), allow_nan=False) + "\n")
        f.flush()
    return done, f


def run_campaign(campaign: Campaign, base: SimTrialFactory, params, engine, head: dict,
                 strategy_objects: Optional[dict] = None,
                 progress: Optional[Callable[[TrialOutcome], None]] = None) -> tuple[int, int]:
    """Run the trials not yet in the results file, appending each as it finishes.
    Returns (trials run now, trials skipped as done)."""
    done, f = open_results(campaign.results, head)
    base = base.with_contents()          # the text the hash covers, whatever happens to the file meanwhile
    todo = [t for t in tasks(campaign, base, params, strategy_objects or {}) if t[0] not in done]
    ran = 0
    try:
        for key, outcome in engine.imap_unordered(run_task, todo):
            f.write(json.dumps(outcome_record(key, outcome), allow_nan=False) + "\n")
            f.flush()
            ran += 1
            if progress:
                progress(outcome)
    finally:
        f.close()
    return ran, len(done)
