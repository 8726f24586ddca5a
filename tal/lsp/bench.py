"""Latency of `tal lsp` as an editor meets it: a real server process driven over a pipe.

    python -m tal.lsp.bench [--instructions 10000] [--repeat 15]

Debounce off (initializationOptions {"debounce_ms": 0}), so each figure is from
sending didChange to receiving its publishDiagnostics: on programs/demo.tal and
on a generated valid program of N instructions (tal.bench_compile's), for an
edit on line 1 (the CELL header on the big one, a comment on the demo), an
edit of an instruction in place, and a line inserted at the top (every line
below moves). Completion is timed idle and while a check of the whole program
runs (the CELL header changed to another path of the same model, so the cell
is loaded and everything is checked again), and that check's time while ten
keys are typed 0.2 s apart (each supersedes the check before). Medians and
maxima, in ms.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from lsprotocol import types as T
from pygls.lsp.client import LanguageClient

from tal.bench_compile import program

ROOT = Path(__file__).resolve().parents[2]


class Bench:
    def __init__(self):
        self.client = LanguageClient("tal-bench", "0")
        self.arrived: dict[str, asyncio.Event] = {}
        self.last: dict[str, Sequence[T.Diagnostic]] = {}

        @self.client.feature(T.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
        def _published(params: T.PublishDiagnosticsParams):
            self.last[params.uri] = params.diagnostics
            ev = self.arrived.get(params.uri)
            if ev is not None:
                ev.set()

    async def start(self):
        await self.client.start_io(sys.executable, "-m", "tal.cli", "lsp")
        await self.client.initialize_async(T.InitializeParams(
            capabilities=T.ClientCapabilities(), initialization_options={"debounce_ms": 0}))
        self.client.initialized(T.InitializedParams())

    async def stop(self):
        await self.client.shutdown_async(None)
        self.client.exit(None)
        await self.client.stop()

    async def publish_after(self, uri: str, send) -> float:
        ev = self.arrived[uri] = asyncio.Event()
        t0 = time.perf_counter()
        send()
        await asyncio.wait_for(ev.wait(), 120)
        return (time.perf_counter() - t0) * 1000

    async def open(self, path: Path) -> float:
        uri, text = path.as_uri(), path.read_text()
        return await self.publish_after(uri, lambda: self.client.text_document_did_open(
            T.DidOpenTextDocumentParams(T.TextDocumentItem(uri, "tal", 1, text))))

    async def change(self, uri: str, version: int, rng: tuple[int, int, int, int], new: str) -> float:
        r = T.Range(T.Position(rng[0], rng[1]), T.Position(rng[2], rng[3]))
        return await self.publish_after(uri, lambda: self.client.text_document_did_change(T.DidChangeTextDocumentParams(
            T.VersionedTextDocumentIdentifier(version, uri), [T.TextDocumentContentChangePartial(r, new)])))

    async def complete(self, uri: str, line: int, character: int) -> tuple[float, int]:
        t0 = time.perf_counter()
        res = await self.client.text_document_completion_async(
            T.CompletionParams(T.TextDocumentIdentifier(uri), T.Position(line, character)))
        return (time.perf_counter() - t0) * 1000, len(res.items if isinstance(res, T.CompletionList) else res or [])


def _stats(xs: list[float]) -> dict:
    return {"median_ms": round(statistics.median(xs), 1), "max_ms": round(max(xs), 1)}


async def _edits(b: Bench, uri: str, line: int, col: int, repeat: int, version: int) -> tuple[list[float], int]:
    """Type a character at (line, col) and take it away again, `repeat` times each."""
    times = []
    for _ in range(repeat):
        version += 1
        times.append(await b.change(uri, version, (line, col, line, col), " "))
        version += 1
        times.append(await b.change(uri, version, (line, col, line, col + 1), ""))
    return times, version


async def run(n: int, repeat: int) -> dict:
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        (tmp / "cells").mkdir()
        shutil.copy(ROOT / "programs" / "cells" / "thesis.toml", tmp / "cells" / "thesis.toml")
        demo = tmp / "demo.tal"
        shutil.copy(ROOT / "programs" / "demo.tal", demo)
        big = tmp / "big.tal"
        big.write_text(program(n))
        b = Bench()
        await b.start()
        try:
            out["demo_open_ms"] = round(await b.open(demo), 1)
            v = 1
            t, v = await _edits(b, demo.as_uri(), 0, 0, repeat, v)
            out["demo_edit_line1"] = _stats(t)
            t, v = await _edits(b, demo.as_uri(), 5, len("RMV_LOC_PIN LOCPIN1 LOCPIN1_SIDE1 FIT BLOCKS_SIDE9"), repeat, v)
            out["demo_edit_instruction"] = _stats(t)
            assert not b.last[demo.as_uri()], b.last[demo.as_uri()]

            uri = big.as_uri()
            out[f"big_{n}_open_ms"] = round(await b.open(big), 1)
            assert not b.last[uri], b.last[uri][:3]
            v = 1
            t, v = await _edits(b, uri, 0, len('CELL "cells/thesis.toml"'), repeat, v)
            out[f"big_{n}_edit_line1_header"] = _stats(t)
            t, v = await _edits(b, uri, 1, len("SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED"), repeat, v)
            out[f"big_{n}_edit_line2_instruction"] = _stats(t)
            t, v = await _edits(b, uri, n // 2, 0, max(1, repeat // 3), v)
            out[f"big_{n}_edit_middle_line"] = _stats(t)
            idle = [(await b.complete(uri, n // 2, 0))[0] for _ in range(repeat)]
            out[f"big_{n}_completion_idle"] = _stats(idle)
            inserts = []
            for _ in range(max(1, repeat // 3)):
                v += 1
                inserts.append(await b.change(uri, v, (0, 0, 0, 0), "# a new line\n"))
                v += 1
                await b.change(uri, v, (0, 0, 1, 0), "")
            out[f"big_{n}_insert_line_at_top"] = _stats(inserts)
            # a long check: the CELL header names the model by another path, so all of it is checked again
            during = []
            for k in range(2):
                v += 1
                ev = b.arrived[uri] = asyncio.Event()
                t0 = time.perf_counter()
                header = 'CELL "cells/../cells/thesis.toml"' if k % 2 == 0 else 'CELL "cells/thesis.toml"'
                b.client.text_document_did_change(T.DidChangeTextDocumentParams(
                    T.VersionedTextDocumentIdentifier(v, uri),
                    [T.TextDocumentContentChangePartial(T.Range(T.Position(0, 0), T.Position(1, 0)), header + "\n")]))
                await asyncio.sleep(0.3)            # the check is under way
                for line in (n // 2, n - 5, 3):
                    ms, items = await b.complete(uri, line, 0)
                    assert items > 0 and not ev.is_set(), "the completion came after the check, not during it"
                    during.append(ms)
                await asyncio.wait_for(ev.wait(), 300)
                out.setdefault(f"big_{n}_new_cell_model_full_check_ms", []).append(round((time.perf_counter() - t0) * 1000))
            out[f"big_{n}_completion_during_full_check"] = _stats(during)
            # typing through that check: each key supersedes it, and the next one goes on from where it stopped
            v += 1
            ev = b.arrived[uri] = asyncio.Event()
            t0 = time.perf_counter()
            b.client.text_document_did_change(T.DidChangeTextDocumentParams(
                T.VersionedTextDocumentIdentifier(v, uri),
                [T.TextDocumentContentChangePartial(T.Range(T.Position(0, 0), T.Position(1, 0)),
                                                    'CELL "cells/../cells/thesis.toml"\n')]))
            last = n - 1
            for k in range(10):
                await asyncio.sleep(0.2)
                v += 1
                b.client.text_document_did_change(T.DidChangeTextDocumentParams(
                    T.VersionedTextDocumentIdentifier(v, uri),
                    [T.TextDocumentContentChangePartial(T.Range(T.Position(last, 0), T.Position(last, 0)), "#")]))
            ev.clear()
            await asyncio.wait_for(ev.wait(), 300)
            out[f"big_{n}_full_check_with_10_keys_typed_ms"] = round((time.perf_counter() - t0) * 1000)
        finally:
            await b.stop()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instructions", type=int, default=10000)
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    res = asyncio.run(run(a.instructions, a.repeat))
    if a.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:40s} {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
