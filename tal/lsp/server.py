"""The TAL language server: diagnostics, completion, hover, definition, symbols and quick fixes, over stdio.

Checks run as asyncio tasks that give the event loop back every few hundred
lines, so a completion is answered while a long program is being checked; a
new edit cancels the check it supersedes (after a short debounce).
"""
from __future__ import annotations

import asyncio
import gc
import os
import re
import stat
import sys
import time
from dataclasses import dataclass, field

from lsprotocol import types as T
from pygls.lsp.server import LanguageServer
from pygls.uris import from_fs_path, to_fs_path

from runtime.cellmodel import CellModel, CellModelError
from tal.completion import complete_instruction
from tal.diagnostics import Diagnostic, Span, sort_key
from tal.lsp import cellsource
from tal.lsp.analysis import Analysis, LineParser, ParsedLine, header_diagnostics
from tal.lsp.hover import describe
from tal.lsp.positions import from_lsp, normal_encoding, split_lines, to_lsp
from tal.vocabulary import CONSTRAINTS, MODIFIERS, RELATIONS, STRATEGIES, VERBS

DEBOUNCE_S = 0.15
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass
class ProgramDoc:
    uri: str
    parsed: list[ParsedLine] = field(default_factory=list)
    analysis: Analysis | None = None            # the last finished check's
    pending: Analysis | None = None             # a check against a new cell model, not finished yet
    cell_path: str | None = None
    check: asyncio.Task | None = None
    last_check_s: float = 0.0       # from the start of the check to its publication (the benchmark reads it)


class TalLanguageServer(LanguageServer):
    def __init__(self):
        super().__init__("tal-lsp", "0.1.0")
        self.debounce_s = DEBOUNCE_S
        self.parser = LineParser()
        self.programs: dict[str, ProgramDoc] = {}
        self._cells: dict[str, tuple[object, CellModel | CellModelError]] = {}
        self._lines: dict[str, tuple[int | None, list[str]]] = {}

    # ---------------------------------------------------------------- documents
    def lines(self, uri: str) -> list[str]:
        """The document's lines, split once per version (a 10,000-line program takes milliseconds to split)."""
        doc = self.workspace.get_text_document(uri)
        hit = self._lines.get(uri)
        if hit is None or hit[0] != doc.version or doc.version is None:
            hit = self._lines[uri] = (doc.version, split_lines(doc.source))
        return hit[1]

    def encoding(self) -> str:
        return normal_encoding(self.workspace.position_encoding)

    def lsp_range(self, lines: list[str], span: Span) -> T.Range:
        enc = self.encoding()
        sl, sc = to_lsp(lines, span.line, span.column, enc)
        el, ec = to_lsp(lines, span.end_line, span.end_column, enc)
        return T.Range(T.Position(sl, sc), T.Position(el, max(ec, sc) if el == sl else ec))

    def _open_buffer(self, path: str) -> str | None:
        uri = from_fs_path(os.path.abspath(path))
        doc = self.workspace.text_documents.get(uri)
        return doc.source if doc is not None else None

    def cell(self, path: str) -> CellModel | CellModelError:
        """The cell model at path, from its open buffer if the editor has one; loaded again only when it changed."""
        buffer = self._open_buffer(path)
        sig: tuple
        try:
            sig = ("buffer", buffer) if buffer is not None else ("disk", os.stat(path).st_mtime_ns, os.stat(path).st_size)
        except OSError:
            sig = ("missing",)
        hit = self._cells.get(path)
        if hit is None or hit[0] != sig:
            try:
                value: CellModel | CellModelError = cellsource.load(path, buffer)
            except CellModelError as exc:
                value = exc
            hit = self._cells[path] = (sig, value)
        return hit[1]

    # ---------------------------------------------------------------- checking
    def schedule(self, uri: str, delay: float | None = None):
        doc = self.programs.setdefault(uri, ProgramDoc(uri))
        old = doc.check if doc.check is not None and not doc.check.done() else None
        if old is not None:
            old.cancel()                # superseded
        doc.check = asyncio.get_running_loop().create_task(
            self._check(doc, self.debounce_s if delay is None else delay, old))

    async def _check(self, doc: ProgramDoc, delay: float, superseded: asyncio.Task | None):
        if superseded is not None:
            await asyncio.gather(superseded, return_exceptions=True)    # its analysis is ours once it has stopped
        if delay > 0:
            await asyncio.sleep(delay)
        t0 = time.perf_counter()
        text_doc = self.workspace.get_text_document(doc.uri)
        version = text_doc.version
        lines = self.lines(doc.uri)
        file = to_fs_path(doc.uri) or doc.uri
        parsed: list[ParsedLine] = []
        tick = _Tick()
        for _ in self.parser.parse_into(parsed, lines, doc.parsed, chunk=20):
            await tick()
        cell_path, before = header_diagnostics(parsed, file)
        before = [d for p in parsed for d in p.syntax] + before
        cell = self.cell(cell_path) if cell_path else None
        if cell_path and isinstance(cell, CellModelError):         # (a cell only when there is a path)
            before.append(self._cell_error_diagnostic(cell, parsed))
            self.publish_cell_model(cell_path, cell)
            doc.analysis, cell = None, None
        elif cell_path and isinstance(cell, CellModel):
            self.publish_cell_model(cell_path, None)
            # a new cell model is checked from scratch (doc.pending); completions go on from the last analysis
            analysis = next((a for a in (doc.analysis, doc.pending) if a is not None and a.cell is cell), None)
            if analysis is None:
                analysis = doc.pending = Analysis(cell)
            run = analysis.run(parsed, chunk=1)
            try:
                for _ in run:
                    await tick()                # let a completion or a newer edit in
            finally:
                run.close()                     # superseded: the analysis keeps what it had checked
            doc.analysis, doc.pending = analysis, None
        else:
            doc.analysis = None
        doc.parsed, doc.cell_path = parsed, cell_path
        diags = doc.analysis.diagnostics(before) if doc.analysis is not None else sorted(before, key=sort_key)
        self.text_document_publish_diagnostics(T.PublishDiagnosticsParams(
            doc.uri, [self.lsp_diagnostic(lines, d) for d in diags], version))
        doc.last_check_s = time.perf_counter() - t0
        # What a check keeps (the parse and the states of 10,000 lines) lives as long as the document: out of
        # the cyclic collector's way, whose full passes over it otherwise stall the server for ~100 ms at a time.
        # (The keeps hold no cycles; refcounting still frees what a later check drops.)
        gc.freeze()

    def _cell_error_diagnostic(self, exc: CellModelError, parsed: list[ParsedLine]) -> Diagnostic:
        header = next((p.header for p in parsed if p.header is not None), None)
        span = header.span if header is not None else Span.point(1, 1)
        if not exc.key and exc.line is None:
            return Diagnostic(f"cell model {exc.path}: {exc.message}", span, "CELL paths are relative to the program's folder")
        return Diagnostic(f"the cell model has an error: {exc}", span)

    def publish_cell_model(self, path: str, exc: CellModelError | None) -> None:
        """Diagnostics on the cell model's own file (an open TOML shows them where the error is)."""
        uri = from_fs_path(os.path.abspath(path))
        if uri not in self.workspace.text_documents and exc is None:
            return
        diags = []
        if exc is not None and (exc.key or exc.line is not None or exc.syntax):
            line = max(1, exc.line or 1)
            lines = split_lines(self._open_buffer(path) or "")
            text = lines[line - 1] if line <= len(lines) else ""
            key = f"[{exc.key}] " if exc.key else ""
            diags.append(T.Diagnostic(self.lsp_range(lines, Span(line, 1, line, len(text) + 1)), f"cell model {key}{exc.message}",
                                      severity=T.DiagnosticSeverity.Error, source="tal"))
        self.text_document_publish_diagnostics(T.PublishDiagnosticsParams(uri, diags))

    def lsp_diagnostic(self, lines: list[str], d: Diagnostic) -> T.Diagnostic:
        sev = {"error": T.DiagnosticSeverity.Error, "warning": T.DiagnosticSeverity.Warning}.get(
            d.severity, T.DiagnosticSeverity.Information)
        message = d.message + (f"\nhint: {d.hint}" if d.hint else "")
        word = getattr(d.hint, "word", None)            # a DidYouMean hint: the quick fix's text
        return T.Diagnostic(self.lsp_range(lines, d.span), message, severity=sev, source="tal",
                            data={"replace": word} if word else None)

    def programs_of_cell(self, path: str) -> list[str]:
        return [uri for uri, doc in self.programs.items()
                if doc.cell_path and os.path.abspath(doc.cell_path) == os.path.abspath(path)]

    # ---------------------------------------------------------------- the cursor
    def state_at(self, uri: str, line: int, lines: list[str]):
        doc = self.programs.get(uri)
        if doc is None or doc.analysis is None:
            return None, None
        return doc.analysis.cell, doc.analysis.state_before(line, lines, self.parser)

    def word_at(self, lines: list[str], pos: T.Position) -> tuple[str, int, int] | None:
        line, col = from_lsp(lines, pos.line, pos.character, self.encoding())
        text = lines[line - 1] if line <= len(lines) else ""
        for m in _WORD.finditer(text.split("#", 1)[0]):
            if m.start() <= col - 1 <= m.end():
                return m.group(0), m.start() + 1, m.end() + 1
        return None

    def cell_of(self, uri: str) -> CellModel | None:
        doc = self.programs.get(uri)
        return doc.analysis.cell if doc is not None and doc.analysis is not None else None


class _Tick:
    """Gives the event loop a turn every 2 ms of work.

    pygls reads each message in three or four round trips through a reader thread, and each waits for
    the loop's next turn: a turn every 2 ms answers a completion within about 20 ms while a check runs."""

    def __init__(self, every_s: float = 0.002):
        self.every_s, self.last = every_s, time.perf_counter()

    async def __call__(self):
        if time.perf_counter() - self.last >= self.every_s:
            await asyncio.sleep(0)
            self.last = time.perf_counter()


server = TalLanguageServer()


def _is_program(uri: str) -> bool:
    return not uri.lower().endswith(".toml")


@server.feature(T.INITIALIZE)
def initialize(ls: TalLanguageServer, params: T.InitializeParams):
    opts = params.initialization_options or {}
    if isinstance(opts, dict) and "debounce_ms" in opts:
        ls.debounce_s = max(0.0, float(opts["debounce_ms"]) / 1000)


@server.feature(T.TEXT_DOCUMENT_DID_OPEN)
async def did_open(ls: TalLanguageServer, params: T.DidOpenTextDocumentParams):
    uri = params.text_document.uri
    if _is_program(uri):
        ls.schedule(uri, delay=0)
    else:
        _cell_model_changed(ls, uri, delay=0)


@server.feature(T.TEXT_DOCUMENT_DID_CHANGE)
async def did_change(ls: TalLanguageServer, params: T.DidChangeTextDocumentParams):
    uri = params.text_document.uri
    if _is_program(uri):
        ls.schedule(uri)
    else:
        _cell_model_changed(ls, uri)


@server.feature(T.TEXT_DOCUMENT_DID_SAVE)
async def did_save(ls: TalLanguageServer, params: T.DidSaveTextDocumentParams):
    if not _is_program(params.text_document.uri):
        _cell_model_changed(ls, params.text_document.uri)


@server.feature(T.TEXT_DOCUMENT_DID_CLOSE)
async def did_close(ls: TalLanguageServer, params: T.DidCloseTextDocumentParams):
    uri = params.text_document.uri
    doc = ls.programs.pop(uri, None)
    ls._lines.pop(uri, None)
    if doc is not None and doc.check is not None:
        doc.check.cancel()
    ls.text_document_publish_diagnostics(T.PublishDiagnosticsParams(uri, []))
    if not _is_program(uri):
        _cell_model_changed(ls, uri)      # back to the file on disk


@server.feature(T.WORKSPACE_DID_CHANGE_WATCHED_FILES)
async def did_change_watched(ls: TalLanguageServer, params: T.DidChangeWatchedFilesParams):
    for change in params.changes:
        if not _is_program(change.uri):
            _cell_model_changed(ls, change.uri)


def _cell_model_changed(ls: TalLanguageServer, uri: str, delay: float | None = None):
    path = to_fs_path(uri)
    users = ls.programs_of_cell(path) if path else []
    for program in users:
        ls.schedule(program, delay)
    if path and not users and uri in ls.workspace.text_documents:
        cell = ls.cell(path)
        ls.publish_cell_model(path, cell if isinstance(cell, CellModelError) else None)


# -------------------------------------------------------------------- completion

def _kind(word: str, cell: CellModel) -> T.CompletionItemKind:
    w = word.strip().split(".")[0]
    if w in VERBS:
        return T.CompletionItemKind.Keyword
    if w in RELATIONS or w in MODIFIERS:
        return T.CompletionItemKind.Operator
    if w in CONSTRAINTS:
        return T.CompletionItemKind.Property
    if w in STRATEGIES:
        return T.CompletionItemKind.EnumMember
    if w in cell.objects:
        return T.CompletionItemKind.Class
    return T.CompletionItemKind.Field


@server.feature(T.TEXT_DOCUMENT_COMPLETION, T.CompletionOptions(trigger_characters=[" ", "."]))
def completion(ls: TalLanguageServer, params: T.CompletionParams):
    lines = ls.lines(params.text_document.uri)
    line, col = from_lsp(lines, params.position.line, params.position.character, ls.encoding())
    cell, state = ls.state_at(params.text_document.uri, line, lines)
    if cell is None:
        return T.CompletionList(is_incomplete=False, items=[])
    text = lines[line - 1] if line <= len(lines) else ""
    before = text[: col - 1]
    items = []
    for i, (word, start, meta) in enumerate(complete_instruction(cell, state, before)):
        r = ls.lsp_range(lines, Span(line, col + start, line, col))
        items.append(T.CompletionItem(label=word.rstrip(), kind=_kind(word, cell), detail=meta, sort_text=f"{i:04d}",
                                      text_edit=T.TextEdit(r, word)))
    return T.CompletionList(is_incomplete=False, items=items)


# -------------------------------------------------------------------- hover, definition

@server.feature(T.TEXT_DOCUMENT_HOVER)
def hover(ls: TalLanguageServer, params: T.HoverParams):
    lines = ls.lines(params.text_document.uri)
    found = ls.word_at(lines, params.position)
    if found is None:
        return None
    word, start, end = found
    text = describe(word, ls.cell_of(params.text_document.uri))
    if text is None:
        return None
    line = params.position.line + 1
    return T.Hover(T.MarkupContent(T.MarkupKind.Markdown, text), ls.lsp_range(lines, Span(line, start, line, end)))


@server.feature(T.TEXT_DOCUMENT_DEFINITION)
def definition(ls: TalLanguageServer, params: T.DefinitionParams):
    uri = params.text_document.uri
    lines = ls.lines(uri)
    found = ls.word_at(lines, params.position)
    doc = ls.programs.get(uri)
    cell = ls.cell_of(uri)
    if found is None or cell is None or doc is None or not doc.cell_path:
        return None
    path = doc.cell_path
    text = ls._open_buffer(path)
    if text is None:
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError:
            return None
    line = cellsource.definition_line(text, cell, found[0].upper())
    if line is None:
        return None
    toml_lines = split_lines(text)
    end = len(toml_lines[line - 1]) + 1 if line <= len(toml_lines) else 1
    return T.Location(from_fs_path(os.path.abspath(path)), ls.lsp_range(toml_lines, Span(line, 1, line, end)))


# -------------------------------------------------------------------- symbols, code actions

@server.feature(T.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
def document_symbols(ls: TalLanguageServer, params: T.DocumentSymbolParams):
    uri = params.text_document.uri
    lines = ls.lines(uri)
    out = []
    for i, text in enumerate(lines):
        p = ls.parser.parse_line(i + 1, text)
        if p.header is not None:
            r = ls.lsp_range(lines, p.header.span)
            out.append(T.DocumentSymbol(f'CELL "{p.header.path}"', T.SymbolKind.File, r, r, detail="the cell model"))
        elif p.instruction is not None:
            ins = p.instruction
            source = " ".join(text.split("#", 1)[0].split())
            out.append(T.DocumentSymbol(f"{ins.verb.text} {ins.obj.text}", T.SymbolKind.Event,
                                        ls.lsp_range(lines, ins.span), ls.lsp_range(lines, ins.verb.span),
                                        detail=source))
    return out


@server.feature(T.TEXT_DOCUMENT_CODE_ACTION, T.CodeActionOptions(code_action_kinds=[T.CodeActionKind.QuickFix]))
def code_actions(ls: TalLanguageServer, params: T.CodeActionParams):
    out = []
    for d in params.context.diagnostics:
        if isinstance(d.data, dict) and isinstance(d.data.get("replace"), str):
            new = d.data["replace"]
            edit = T.WorkspaceEdit(changes={params.text_document.uri: [T.TextEdit(d.range, new)]})
            out.append(T.CodeAction(f"Change to {new}", kind=T.CodeActionKind.QuickFix, diagnostics=[d], edit=edit,
                                    is_preferred=True))
    return out


async def _serve_stdio(ls: TalLanguageServer):
    """pygls' message loop, reading stdin in the event loop (a pipe) instead of through a reader thread.

    pygls' own reader hands each header line and body to a thread and back, and every hand-back waits for
    the loop's next turn and for the GIL: 50-80 ms per message while a check runs. Read here, a message
    that has arrived is taken whole at the loop's next turn."""
    import threading

    from pygls.io_ import StdoutWriter, run_async

    loop = asyncio.get_running_loop()
    reader = asyncio.StreamReader(limit=2 ** 20)
    await loop.connect_read_pipe(lambda: asyncio.StreamReaderProtocol(reader), sys.stdin.buffer)
    ls._stop_event = threading.Event()
    ls.protocol.set_writer(StdoutWriter(sys.stdout.buffer))
    await run_async(stop_event=ls._stop_event, reader=reader, protocol=ls.protocol,
                    error_handler=ls.report_server_error)


def main() -> int:
    sys.setswitchinterval(0.0005)     # a thread that pygls starts gets the GIL sooner while a check runs
    if not stat.S_ISFIFO(os.fstat(sys.stdin.fileno()).st_mode):
        server.start_io()             # not a pipe (a socket pair, a file): pygls' own reader
        return 0
    try:
        asyncio.run(_serve_stdio(server))
    except (BrokenPipeError, KeyboardInterrupt):
        pass
    finally:
        server.shutdown()
    return 0
