"""Fuzz TAL's inputs: programs (`tal check`, `tal compile`), cell models, and traces (`tal plot`).

    python tests/fuzz/run_fuzz.py                        # the full form: 100,000 / 10,000 / 1,000 cases
    python tests/fuzz/run_fuzz.py --programs 300 --cells 100 --traces 40      # a short form
    python tests/fuzz/run_fuzz.py --only traces --traces 1000 --seed 7
    python tests/fuzz/run_fuzz.py --replay fuzz-failures/traces/hang-7-123.jsonl

Each case is a mutation of a real file of the repository (the shipped programs, the
thesis cell model, the committed demo trace), made by a seeded `random.Random`:
case i of target T with seed S is always the same input. It runs in-process in a
worker process through `tal.cli.main`, as a user's command would, under a watchdog:
a case that has not finished in --timeout seconds (default 5) is a hang (the worker
is killed and restarted). Any exception out of `tal.cli.main` (other than its own
exits 0, 1, 2), or "Traceback" in what it prints, is a traceback; a worker that dies
(e.g. out of memory; its address space is capped at 2 GB) is a crash. Every failing
input is saved under --out (default fuzz-failures/TARGET/) with the traceback beside
it, for --replay. Exit 1 when anything failed.

Why not Hypothesis or atheris: the inputs are mutations of real files with a
grammar of mutations written for them (numbers such as nan and 1e400, unicode line
separators, BOM, truncation, deep nesting, damaged gzip...), each case needs a hard
time limit and a file to replay, and the counts of a 100,000-case run are the
result. Hypothesis shrinks small generated values inside one test and stops at the
first failure; atheris (libFuzzer) stops at the first crash and its timeout ends the
whole run. A seeded mutator with a watchdogged worker does what is asked with no
new dependency.
"""
from __future__ import annotations

import argparse
import contextlib
import functools
import gzip
import io
import json
import multiprocessing as mp
import os
import random
import re
import shutil
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CELL_FILE = ROOT / "programs" / "cells" / "thesis.toml"
TRACE_FILE = ROOT / "tests" / "data" / "trace_demo_thesis_seed3.jsonl.gz"
FULL = {"programs": 100_000, "cells": 10_000, "traces": 1_000}
EXT = {"programs": ".tal", "cells": ".toml", "traces": ".jsonl", "selftest": ".in"}

# ------------------------------------------------------------------ mutations
NUMBERS = ["nan", "NaN", "inf", "-inf", "Infinity", "1e400", "-1e400", "-0", "0", "-0.0", "1e-300", "1e308",
           "99999999999999999999999999", "-1", "1e9", "0.0000001", "5.", ".5", "1e", "1_000", "0x10", "+5", "١٢",
           "1" * 5000, "3.14.15"]
CONTROL = ["\x00", "\x07", "\x0b", "\x0c", "\x1c", "\x1d", "\x1e", "\x85", "\u2028", "\u2029", "\r", "\t", "\x7f",
           "\ufeff", "\u200b", "\U0001F600", "\\", '"', "'", "#", "\n"]
EXTRA_TOKENS = [".EQ.", "FORCETHR.EQ.", "TORQTHR.EQ.", "DEPTH.EQ.", "SPEED.EQ.", "DWELL.EQ.", "TIMEOUT.EQ.",
                "MAXREP.EQ.", "STRATEGY.EQ.", "N", "Nm", "N·m", "mm", "mm/s", "s", "deg", "in", "CELL", '"x.toml"',
                '"/dev/zero"', '""', "FIT", "AGAINST", "COPLANAR", "GUARDED", "FREE_MOVE", "AUTO", "THESIS", "@", "=",
                "(", ")", ",", ";"]
_NUM = re.compile(r"(?<![A-Za-z_])[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


def _seed_programs() -> list[str]:
    files = sorted((ROOT / "programs").glob("*.tal")) + sorted((ROOT / "programs" / "examples").glob("*.tal"))
    return [p.read_text(encoding="utf-8") for p in files]


def _sub_number(r: random.Random, text: str, values=NUMBERS) -> str:
    spans = [m.span() for m in _NUM.finditer(text)]
    if not spans:
        return text
    a, b = r.choice(spans)
    return text[:a] + r.choice(values) + text[b:]


def _text_mutation(r: random.Random, text: str, tokens: list[str]) -> str:
    """One mutation of a text, by kind; a case applies one to four."""
    kind = r.randrange(12)
    pos = r.randrange(len(text) + 1)
    lines = text.split("\n")
    if kind <= 2:
        return _sub_number(r, text)
    if kind == 3:
        return text[:pos] + r.choice(CONTROL) + text[pos:]
    if kind == 4:
        return text[:pos]                                            # truncation
    if kind == 5:
        return "\ufeff" + text                                       # BOM
    if kind == 6:                                                    # a random token, inserted or replacing one
        words = text.split(" ")
        k = r.randrange(len(words))
        words[k] = r.choice(tokens) if r.random() < 0.5 else words[k] + " " + r.choice(tokens)
        return " ".join(words)
    if kind == 7:                                                    # a long line
        line = r.choice(lines) or "SIMP_PEG_IN_HOLE"
        return text + "\n" + " ".join([line] * r.choice([50, 500, 3000]))
    if kind == 8:                                                    # lines duplicated, dropped, swapped
        i, j = r.randrange(len(lines)), r.randrange(len(lines))
        op = r.randrange(3)
        if op == 0:
            lines.insert(i, lines[j])
        elif op == 1:
            del lines[i]
        else:
            lines[i], lines[j] = lines[j], lines[i]
        return "\n".join(lines)
    if kind == 9:
        return text[:pos] + " ".join(r.choice(tokens) for _ in range(r.randrange(1, 12))) + text[pos:]
    if kind == 10:
        return text.replace("\n", r.choice(["\r\n", "\r", "\u2028", "\x0c\n", "\n\n\n"]))
    return "\n".join(["# " + "x" * 10] * r.choice([10, 1000, 20000]) + [text])   # many comment lines


def mutate_program(r: random.Random, seeds: list[str], tokens: list[str]) -> bytes:
    text = r.choice(seeds)
    for _ in range(r.randint(1, 4)):
        text = _text_mutation(r, text, tokens)
    data = text.encode("utf-8", "surrogatepass")
    if r.random() < 0.03:                                            # not UTF-8
        k = r.randrange(len(data) + 1)
        data = data[:k] + bytes([r.choice([0xff, 0xc3, 0x80, 0xfe])]) + data[k:]
    return data


_TOML_VALUE = re.compile(r"^(\s*[A-Za-z_][\w.-]*\s*=\s*)(.+?)(\s*(#.*)?)$")
TOML_BAD = ["nan", "inf", "-inf", "+nan", '"nan"', "1e400", "-1", "0", "1e308", "1e-300", "true", '"text"', '"1 in"',
            '"5 parsecs"', "[]", "[1, 2]", "[nan, 0, 60]", "[1e308, 1e308, 1e308]", "{}", "{ xyz = [0, 0] }",
            "{ xyz = [0, 0, 1], rpy = [nan, 0, 0] }", '"../../etc/passwd"', "1979-05-27", "9" * 400]


def mutate_cell(r: random.Random, text: str) -> bytes:
    lines = text.split("\n")
    values = [i for i, ln in enumerate(lines) if _TOML_VALUE.match(ln) and not ln.lstrip().startswith("#")]
    for _ in range(r.randint(1, 4)):
        kind = r.randrange(8)
        i = r.choice(values)
        m = _TOML_VALUE.match(lines[i])
        if m is None:
            continue
        if kind <= 2:                                                 # a bad value
            lines[i] = m.group(1) + r.choice(TOML_BAD)
        elif kind == 3:                                               # a number inside the value
            lines[i] = m.group(1) + _sub_number(r, m.group(2), ["nan", "inf", "1e400", "-0", "-1e9", "1e-300"])
        elif kind == 4:                                               # a key missing
            lines[i] = "# " + lines[i]
        elif kind == 5:                                               # a huge array
            lines[i] = m.group(1) + "[" + ", ".join(["1.0"] * r.choice([100, 10_000, 200_000])) + "]"
        elif kind == 6:                                               # a key twice
            lines.insert(i, lines[i])
        else:                                                         # text-level damage
            lines[i] = _text_mutation(r, lines[i], ["=", "[", "]", "{", "}", '"', ",", "."])
    return "\n".join(lines).encode("utf-8", "surrogatepass")


TRACE_BAD = [None, "7", "text", float("nan"), float("inf"), 1e308, -1e308, -1, 5.5, 0, True, [], {}, [1, 2],
             ["a"] * 6, [float("nan")] * 6, {"a": None}, 10**30]


def _trace_seed() -> list[dict]:
    """A small real trace: the first 30 cycles of each instruction with cycles, and its events."""
    recs = [json.loads(ln) for ln in gzip.open(TRACE_FILE, "rt", encoding="utf-8")]
    kept, seen = [], {}
    for rec in recs:
        if rec["event"] == "cycle":
            seen[rec["line"]] = seen.get(rec["line"], 0) + 1
            if seen[rec["line"]] > 30:
                continue
        kept.append(rec)
    return kept


def mutate_trace(r: random.Random, seed: list[dict]) -> bytes:
    recs = json.loads(json.dumps(seed))
    for _ in range(r.randint(1, 6)):
        kind = r.randrange(9)
        rec = r.choice(recs)
        if kind <= 3 and rec:                                         # a field gets a bad value, or goes
            key = r.choice(sorted(rec) + ["wrench", "depth_mm", "thresholds", "seconds"])
            if r.random() < 0.15:
                rec.pop(key, None)
            elif key == "wrench" and isinstance(rec.get(key), list) and r.random() < 0.5:
                rec[key][r.randrange(len(rec[key]))] = r.choice(TRACE_BAD)
            elif key == "thresholds" and isinstance(rec.get(key), dict) and rec[key]:
                rec[key][r.choice(sorted(rec[key]))] = r.choice(TRACE_BAD)
            else:
                rec[key] = r.choice(TRACE_BAD)
        elif kind == 4:
            recs.insert(r.randrange(len(recs) + 1), r.choice(recs))
        elif kind == 5:
            del recs[r.randrange(len(recs))]
        elif kind == 6:
            recs = recs * r.choice([2, 3, 12])                        # concatenated runs (rows capped)
        elif kind == 7:
            r.shuffle(recs)
        else:
            rec["phase"] = r.choice(["x" * 1000, "$\\frac{$", "_hidden", "\u2028", str(r.random())])
    text = "".join(json.dumps(rec) + "\n" for rec in recs)
    kind = r.randrange(10)
    if kind == 0:
        k = r.randrange(len(text))
        text = text[:k] + r.choice(["[" * 100_000, "\x00" * 10, "\udcff", "{", "\n\n", "NaN"]) + text[k:]
    data = text.encode("utf-8", "surrogatepass")
    if kind == 1:
        data = data[: r.randrange(len(data) + 1)]
    if kind in (2, 3):
        data = gzip.compress(data, compresslevel=1)
        if kind == 3:
            k = r.randrange(10, len(data))
            data = data[:k] + bytes(r.randrange(256) for _ in range(r.randint(1, 40))) + data[k + 40:]
    if kind == 4:                                                     # a gzip bomb (64 MB of zeros)
        data = _bomb()
    return data


@functools.lru_cache(maxsize=1)
def _bomb() -> bytes:
    return gzip.compress(b"\x00" * (64 << 20), compresslevel=9)


def cases(target: str, n: int, seed: int):
    """(index, input bytes) of the first n cases of a target."""
    if target == "programs":
        seeds = _seed_programs()
        tokens = sorted({w for s in seeds for w in s.split() if not w.startswith("#")} | set(EXTRA_TOKENS))
        gen = lambda r: mutate_program(r, seeds, tokens)              # noqa: E731
    elif target == "cells":
        text = CELL_FILE.read_text(encoding="utf-8")
        gen = lambda r: mutate_cell(r, text)                          # noqa: E731
    elif target == "traces":
        seed_recs = _trace_seed()
        gen = lambda r: mutate_trace(r, seed_recs)                    # noqa: E731
    else:
        gen = lambda r: r.choice([b"ok", b"raise", b"hang"])          # noqa: E731
    for i in range(n):
        yield i, gen(random.Random(f"{target}:{seed}:{i}"))


# ------------------------------------------------------------------ running one case
_CELL_PROGRAM = 'CELL "cell.toml"\nSIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0\n'


def prepare(work: Path) -> None:
    """A folder where the programs' CELL paths ("cells/…", "../cells/…") all resolve."""
    for d in ("cells", "p/cells"):
        (work / d).mkdir(parents=True, exist_ok=True)
        shutil.copyfile(CELL_FILE, work / d / "thesis.toml")
    (work / "p" / "cell-case.tal").write_text(_CELL_PROGRAM, encoding="utf-8")


def _argvs(target: str, work: Path, data: bytes, stdin: bool) -> list[list[str]]:
    p = work / "p"
    if target == "programs":
        (p / "case.tal").write_bytes(data)
        out = str(p / "case.plan")
        src = "-" if stdin else str(p / "case.tal")
        return [["check", src], ["compile", str(p / "case.tal"), "-o", out]]
    if target == "cells":
        (p / "cell.toml").write_bytes(data)
        return [["check", str(p / "cell-case.tal")]]
    if target == "traces":
        name = "case.jsonl.gz" if data[:2] == b"\x1f\x8b" else "case.jsonl"
        (p / name).write_bytes(data)
        return [["plot", str(p / name), "-o", str(p / "case.png"), "--dpi", "10"]]
    raise ValueError(target)


def run_case(target: str, data: bytes, work: Path, stdin: bool = False) -> tuple[str, str]:
    """('ok', exit codes) or ('traceback', text), running the commands in this process."""
    if target == "selftest":                                          # lets the tests see the harness fail
        if data == b"raise":
            return "traceback", "".join(traceback.format_exception(RuntimeError("selftest")))
        if data == b"hang":
            time.sleep(3600)
        return "ok", "0"
    from tal.cli import main
    codes = []
    for argv in _argvs(target, work, data, stdin):
        buf = io.StringIO()
        old_stdin = sys.stdin
        sys.stdin = io.TextIOWrapper(io.BytesIO(data), encoding="utf-8")
        try:
            with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
                try:
                    code = main(argv)
                except SystemExit as exc:                             # argparse's own exit
                    code = exc.code
        except BaseException as exc:                                   # noqa: BLE001 - what we count
            return "traceback", f"$ tal {' '.join(argv)}\n" + "".join(traceback.format_exception(exc))
        finally:
            sys.stdin = old_stdin
        text = buf.getvalue()
        if code not in (0, 1, 2) or "Traceback (most recent call last)" in text:
            return "traceback", f"$ tal {' '.join(argv)}\nexit {code}\n{text[-4000:]}"
        codes.append(str(code))
    return "ok", ",".join(codes)


def _worker(conn, work: str) -> None:
    try:
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))
    except (ImportError, ValueError, OSError):
        pass
    os.environ.setdefault("MPLBACKEND", "Agg")
    os.chdir(Path(work) / "p")                                       # `tal check -` resolves CELL here
    while True:
        msg = conn.recv()
        if msg is None:
            return
        conn.send(run_case(*msg[:2], Path(work), msg[2]))


def _cpu_s(pid: int) -> float | None:
    """User + system CPU seconds of a process (Linux /proc), None where it cannot be read."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


class Runner:
    """A worker process that runs cases one at a time, killed and restarted on a hang."""

    def __init__(self, timeout: float):
        self.timeout = timeout
        self.ctx = mp.get_context("spawn")
        self.work = tempfile.mkdtemp(prefix="tal-fuzz-")
        prepare(Path(self.work))
        self.proc = None

    def _start(self):
        self.conn, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_worker, args=(child, self.work), daemon=True)
        self.proc.start()
        self.conn.send(("selftest", b"ok", False))                     # wait until it is ready
        self.conn.recv()

    def run(self, target: str, data: bytes, stdin: bool = False) -> tuple[str, str, float]:
        if self.proc is None or not self.proc.is_alive():
            self._start()
        t0 = time.perf_counter()
        self.conn.send((target, data, stdin))
        if self._wait(t0):
            try:
                kind, text = self.conn.recv()
            except EOFError:
                kind, text = "crash", f"the worker died (exit {self.proc.exitcode})"
                self.proc = None
        else:
            kind, text = "hang", f"no answer within {self.timeout:g} s of CPU time (or {10 * self.timeout:g} s of wall time)"
            self.close()
        return kind, text, time.perf_counter() - t0

    def _wait(self, t0: float) -> bool:
        """Until the answer comes (True) or the case has used `timeout` s of the worker's CPU
        (a shared, loaded machine slows the wall clock, not the CPU time), or 10 x timeout
        of wall time (a case blocked on something uses no CPU)."""
        cpu0 = _cpu_s(self.proc.pid)
        while not self.conn.poll(0.05):
            cpu = _cpu_s(self.proc.pid)
            if cpu is None or cpu0 is None:
                if time.perf_counter() - t0 > self.timeout:
                    return False
            elif cpu - cpu0 > self.timeout or time.perf_counter() - t0 > 10 * self.timeout:
                return False
        return True

    def close(self):
        if self.proc is not None and self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.proc = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        shutil.rmtree(self.work, ignore_errors=True)


@dataclass
class Counts:
    target: str
    cases: int = 0
    exits: dict = field(default_factory=dict)      # "0,1" -> n
    traceback: int = 0
    hang: int = 0
    crash: int = 0
    slowest_s: float = 0.0
    wall_s: float = 0.0
    saved: list = field(default_factory=list)

    @property
    def failures(self) -> int:
        return self.traceback + self.hang + self.crash


def fuzz(target: str, n: int, seed: int = 1, timeout: float = 5.0, out: Path | None = None,
         progress=None) -> Counts:
    """Run the first n cases of a target; save each failing input under out/TARGET/."""
    c = Counts(target)
    t0 = time.perf_counter()
    with Runner(timeout) as runner:
        for i, data in cases(target, n, seed):
            stdin = target == "programs" and i % 10 == 9               # one in ten through `tal check -`
            kind, text, dt = runner.run(target, data, stdin)
            c.cases += 1
            c.slowest_s = max(c.slowest_s, dt)
            if kind == "ok":
                c.exits[text] = c.exits.get(text, 0) + 1
            else:
                setattr(c, kind, getattr(c, kind) + 1)
                if out is not None:
                    folder = Path(out) / target
                    folder.mkdir(parents=True, exist_ok=True)
                    stem = f"{kind}-{seed}-{i}"
                    ext = ".jsonl.gz" if data[:2] == b"\x1f\x8b" else EXT[target]
                    (folder / (stem + ext)).write_bytes(data)
                    (folder / (stem + ".txt")).write_text(f"{kind} (stdin={stdin})\n{text}\n", encoding="utf-8")
                    c.saved.append(str(folder / (stem + ext)))
            if progress and (c.cases % 10 == 0 or c.cases == n):
                progress(c)
    c.wall_s = time.perf_counter() - t0
    return c


def replay(path: Path, timeout: float) -> int:
    target = {".tal": "programs", ".toml": "cells", ".jsonl": "traces", ".gz": "traces"}.get(path.suffix)
    if target is None:
        print(f"cannot tell the target of {path} from its name", file=sys.stderr)
        return 2
    with Runner(timeout) as runner:
        kind, text, dt = runner.run(target, path.read_bytes())
    print(f"{path}: {kind} in {dt:.2f} s\n{text}")
    return 0 if kind == "ok" else 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="fuzz tal check/compile, cell models and tal plot")
    for t, n in FULL.items():
        ap.add_argument(f"--{t}", type=int, default=n, help=f"cases (default {n:,})")
    ap.add_argument("--only", choices=sorted(FULL), action="append", help="fuzz only this target (repeatable)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=5.0, help="seconds per case (default 5)")
    ap.add_argument("--out", default="fuzz-failures", help="where failing inputs are saved")
    ap.add_argument("--replay", metavar="FILE", help="run one saved input and print what happened")
    ap.add_argument("--json", action="store_true", help="print the counts as JSON")
    args = ap.parse_args(argv)
    if args.replay:
        return replay(Path(args.replay), args.timeout)
    results = []
    for target in args.only or list(FULL):
        n = getattr(args, target)
        t0 = time.perf_counter()

        def progress(c):
            print(f"{c.target}: {c.cases}/{n}, {c.traceback} tracebacks, {c.hang} hangs, {c.crash} crashes, "
                  f"{time.perf_counter() - t0:.0f} s", end="\r" if sys.stderr.isatty() else "\n", file=sys.stderr, flush=True)
        c = fuzz(target, n, args.seed, args.timeout, Path(args.out), progress)
        print(file=sys.stderr)
        results.append(c)
    for c in results:
        print(f"{c.target}: {c.cases} cases in {c.wall_s:.0f} s, {c.traceback} tracebacks, {c.hang} hangs "
              f"(> {args.timeout:g} s), {c.crash} crashes; slowest {c.slowest_s:.2f} s; exit codes "
              + ", ".join(f"{k}: {v}" for k, v in sorted(c.exits.items())))
        for p in c.saved[:5]:
            print(f"  saved {p}")
    if args.json:
        print(json.dumps([{k: v for k, v in vars(c).items() if k != "saved"} for c in results]))
    return 1 if any(c.failures for c in results) else 0


if __name__ == "__main__":
    sys.exit(main())
