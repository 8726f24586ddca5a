"""The loop of `tal repl`: read a line, run it on the session, print what happened.

At a terminal the line is read with prompt_toolkit (line editing, a history
file, completion from the cell model); otherwise lines are read from stdin one
by one and prompt_toolkit is never imported. Either way an instruction gives
one result line (or its diagnostics with their carets), and a line starting
with ':' is a meta-command (`:help`).
"""
from __future__ import annotations

import glob
import os
import sys

from runtime.cell import CellError
from runtime.interrupts import Terminated
from tal.cmd_run import result_line
from tal.completion import complete_instruction
from tal.diagnostics import did_you_mean
from tal.session import Outcome, Session, SessionError

META = {
    ":help": ("", "this help"),
    ":plan": ("INSTRUCTION", "show the plan of an instruction without running it (nothing is kept)"),
    ":where": ("", "hand pose x y z roll pitch, joint angles, motor steps, the current wrench"),
    ":home": ("", "move the arm to the SIR-1's soft home, joints (0, -90, 90, 90, 0) deg"),
    ":reset": ("", "a fresh cell: a new backend, and the assembly as the cell model describes it"),
    ":objects": ("", "the objects and their sides, with their state in the assembly"),
    ":load": ("FILE", "run a program file's instructions in order, stopping at the first failure"),
    ":save": ("FILE", "write the session's accepted instructions as a program (tal run reproduces it)"),
    ":trace": ("FILE|off", "write the trace of what runs from now on to FILE (JSON lines), or stop"),
    ":quit": ("", "leave (Ctrl-D does too)"),
}
ALIASES = {":q": ":quit", ":exit": ":quit", ":h": ":help", ":?": ":help"}

HELP_TEXT = """\
Type an instruction; it is checked, planned and executed at once:
    RMV_LOC_PIN LOCPIN1 LOCPIN1_SIDE1 FIT BLOCKS_SIDE9 GUARDED
    SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0
The assembly moves on only when a task ends ASMFREE; after a failure the
session's state is put back to before it, and the cell too: force relieved,
the part returned or let go in its place, the arm backed off.
Tab completes verbs, objects, sides, relations, modifiers and constraints.
Ctrl-C stops a motion (the arm holds) or clears the line; Ctrl-D quits.

{commands}"""


def help_text() -> str:
    width = max(len(f"{k} {a}".strip()) for k, (a, _) in META.items())
    cmds = "\n".join(f"    {f'{k} {a}'.strip():<{width}}  {d}" for k, (a, d) in META.items())
    return HELP_TEXT.format(commands=cmds)


class Repl:
    def __init__(self, session: Session, out=None, describe_backend: str = ""):
        self.session = session
        self.out = out or sys.stdout
        self.failures = 0          # instructions (and meta-commands) that did not end well
        self.interrupted = False   # the last instruction was stopped by Ctrl-C
        self.describe_backend = describe_backend

    # ------------------------------------------------------------ output
    def say(self, text: str = ""):
        print(text, file=self.out, flush=True)

    def fail(self, text: str):
        self.failures += 1
        self.say(text)

    # ------------------------------------------------------------ one line
    def handle(self, text: str) -> bool:
        """Run one line; False when the session should end."""
        stripped = text.strip()
        if not stripped or stripped.startswith("#"):
            return True
        if stripped.startswith(":"):
            return self.meta(stripped)
        if stripped.upper().startswith("CELL") and self.session.headers(stripped):
            self.say(f"note: CELL ignored: the session's cell is {self.session.cell.path} "
                     "(choose another with tal repl --cell PATH)")
            return True
        self.show(self.session.submit(text.rstrip("\n")))
        return True

    def show(self, o: Outcome):
        self.interrupted = o.interrupted
        if o.diagnostics:
            self.fail(o.render_diagnostics(self.session.lines))
            return
        if o.result is None:
            return
        if o.interrupted:
            self.say()      # past the ^C the terminal echoed
            self.fail(result_line(o.result))
            self.say("interrupted: the arm holds where it stopped")
        elif o.ok:
            self.say(result_line(o.result))
        else:
            self.fail(result_line(o.result))
        if o.recovery is not None and o.recovery.did_something:
            self.say(("recovered: " if o.recovery.ok else "recovery stopped short: ") + o.recovery.summary())
        if o.restored:
            if o.interrupted or o.recovery is None:
                cell_now = "the cell stays where it stopped; :reset for a fresh one"
            elif o.recovery.ok:
                cell_now = "the cell is safe again"
            else:
                cell_now = "the cell is NOT in a safe state: look at :where, then :home or :reset"
            self.say(f"line {o.line} failed: the assembly is back as it was before it ({cell_now})")

    # ------------------------------------------------------------ meta-commands
    def meta(self, text: str) -> bool:
        word, _, rest = text.partition(" ")
        rest = rest.strip()
        cmd = ALIASES.get(word.lower(), word.lower())
        if cmd not in META:
            hint = did_you_mean(cmd, META)
            self.fail(f"unknown command {word}" + (f": {hint}" if hint else "") + " (:help lists them)")
            return True
        args, _ = META[cmd]
        if args and args != "FILE|off" and not rest:
            self.fail(f"{cmd} needs {args}: {cmd} {args}")
            return True
        if not args and rest:
            self.fail(f"{cmd} takes nothing after it")
            return True
        try:
            return getattr(self, "cmd_" + cmd[1:])(rest)
        except SessionError as exc:
            self.fail(f"{cmd}: {exc}")
        except CellError as exc:
            self.fail(f"{cmd}: the cell stopped: {exc}")
        return True

    def cmd_help(self, _):
        self.say(help_text())
        return True

    def cmd_quit(self, _):
        return False

    def cmd_plan(self, rest):
        from runtime.plan import primitive_text
        o = self.session.plan(rest)
        if o.diagnostics:
            self.fail(o.render_diagnostics(self.session.lines + [rest]))
        elif o.step is None:
            self.fail(":plan needs an instruction")
        else:
            self.say(f"# line {o.line}: {o.step.source}   (not run; nothing is kept)")
            for p in o.step.primitives:
                self.say(primitive_text(p))
        return True

    def cmd_where(self, _):
        w = self.session.where()
        x, y, z, roll, pitch, yaw = w["flange"]
        self.say(f"flange  x {x:8.2f}  y {y:8.2f}  z {z:8.2f} mm   "
                 f"roll {roll:7.2f}°  pitch {pitch:7.2f}°  yaw {yaw:7.2f}°")
        self.say("joints  " + "  ".join(f"θ{i + 1} {q:8.3f}" for i, q in enumerate(w["joints_deg"])) + "  deg")
        if w["steps"] is not None:
            self.say("steps   " + "  ".join(f"{m} {s:6d}" for m, s in zip("BSEPR", w["steps"])))
        if w["wrench"] is not None:
            f = w["wrench"]
            self.say(f"wrench  Fx {f[0]:7.2f}  Fy {f[1]:7.2f}  Fz {f[2]:7.2f} N   "
                     f"Mx {f[3]:7.3f}  My {f[4]:7.3f}  Mz {f[5]:7.3f} N·m")
        else:
            self.say(f"wrench  not available: {w['wrench_error']}")
        if w["held"]:
            self.say(f"holding {w['held']}")
        return True

    def cmd_home(self, _):
        x, y, z, roll, pitch, yaw = self.session.home()
        self.say(f"at home: flange ({x:.1f}, {y:.1f}, {z:.1f}) mm, rpy ({roll:.1f}, {pitch:.1f}, {yaw:.1f})°")
        return True

    def cmd_reset(self, _):
        self.session.reset()
        self.say(f"a fresh cell: {self.session.cell.name} on the {self.session.backend.name} backend, "
                 "the assembly as the cell model describes it")
        return True

    def cmd_objects(self, _):
        for row in self.session.objects():
            self.say(f"{row['name']:<10} {row['shape']:<8} {row['state']}")
            for s in row["sides"]:
                self.say(f"    {s['name']:<14} {s['kind']:<4} {s['state']}")
        return True

    def cmd_load(self, rest):
        rep = self.session.load(rest, on_outcome=self.show)
        if rep.syntax:
            self.fail("\n".join(rep.syntax))
            self.say(f"{rest}: nothing was run")
            return True
        if rep.note:
            self.say(f"note: {rep.note}")
        done = sum(o.ok for o in rep.outcomes)
        total = sum(1 for _ in rep.outcomes)
        if rep.ok:
            self.say(f"{rest}: {done} instruction{'s' if done != 1 else ''} ASMFREE")
        else:
            self.say(f"{rest}: stopped at its line {rep.outcomes[-1].label[2]} after {done} ASMFREE"
                     if total else f"{rest}: no instructions")
        return True

    def cmd_save(self, rest):
        n = self.session.save(rest)
        self.say(f"saved {n} instruction{'s' if n != 1 else ''} to {rest}")
        return True

    def cmd_trace(self, rest):
        if not rest:
            now = self.session.trace.path
            self.say(f"tracing to {now}" if now else "not tracing (:trace FILE to start)")
        elif rest.lower() == "off":
            was = self.session.trace.path
            self.session.set_trace(None)
            self.say(f"trace {was} closed" if was else "not tracing")
        else:
            try:
                self.session.set_trace(rest)
            except OSError as exc:
                raise SessionError(f"cannot write the trace {rest}: {exc.strerror or exc}") from None
            self.say(f"tracing to {rest}")
        return True

    # ------------------------------------------------------------ loops
    def run_lines(self, stream) -> int:
        """No terminal: one line after the other; exit 0 when every instruction ended ASMFREE."""
        for raw in stream:
            if not self.handle(raw):
                break
            if self.interrupted:    # Ctrl-C stops a script, not only its motion (exit 130)
                raise KeyboardInterrupt
        return 0 if self.failures == 0 else 1

    def run_interactive(self, history_file: str | None) -> int:
        from prompt_toolkit import PromptSession
        from prompt_toolkit.history import FileHistory, InMemoryHistory
        from prompt_toolkit.lexers import PygmentsLexer

        from tal.lexer import TalLexer

        history = FileHistory(history_file) if history_file else InMemoryHistory()
        prompt: PromptSession[str] = PromptSession(history=history, completer=_toolkit_completer(self.session),
                               complete_while_typing=True, lexer=PygmentsLexer(TalLexer))
        s = self.session
        self.say(f"tal repl: cell {s.cell.name} ({s.cell.path}) on the {s.backend.name} backend"
                 f"{self.describe_backend}. :help for help, Ctrl-D to quit.")
        while True:
            try:
                text = prompt.prompt("tal> ")
            except KeyboardInterrupt:       # Ctrl-C at the prompt: a fresh line
                continue
            except EOFError:                # Ctrl-D
                break
            try:
                if not self.handle(text):
                    break
            except Terminated:
                raise
            except KeyboardInterrupt:       # a motion outside an instruction (:home): already held
                self.fail("interrupted: the arm holds where it stopped")
        return 0 if self.failures == 0 else 1


# ---------------------------------------------------------------- completion

def complete(session: Session, before: str) -> list[tuple[str, int, str]]:
    """Completions of the word before the cursor: (text, start relative to the cursor, meta).

    Meta-commands here; an instruction's words come from tal.completion, shared
    with the language server, for the session's assembly state.
    """
    lead = before.lstrip()
    if lead.startswith(":"):
        if " " not in lead:
            return [(k + " ", -len(lead), d) for k, (a, d) in META.items() if k.startswith(lead.lower())]
        cmd, _, rest = lead.partition(" ")
        cmd = ALIASES.get(cmd.lower(), cmd.lower())
        if cmd == ":plan":
            return complete(session, rest)
        if cmd in (":load", ":save", ":trace"):
            extra = ["off"] if cmd == ":trace" else []
            return _paths(rest.lstrip(), extra)
        return []
    return complete_instruction(session.cell, session.checker.state, before)


def _paths(prefix: str, extra: list[str]) -> list[tuple[str, int, str]]:
    """File names that start with prefix (folders end in '/'), as typed: '~' stays '~'."""
    out = [(e, -len(prefix), "") for e in extra if e.startswith(prefix.lower())]
    head = prefix[: len(prefix) - len(os.path.basename(prefix))]
    for p in sorted(glob.glob(glob.escape(os.path.expanduser(prefix)) + "*"))[:200]:
        folder = os.path.isdir(p)
        out.append((head + os.path.basename(p) + ("/" if folder else ""), -len(prefix), "folder" if folder else ""))
    return out


def _toolkit_completer(session: Session):
    from prompt_toolkit.completion import Completer, Completion

    class TalCompleter(Completer):
        def get_completions(self, document, complete_event):
            for text, start, meta in complete(session, document.text_before_cursor):
                yield Completion(text, start_position=start, display=text.rstrip(), display_meta=meta)

    return TalCompleter()
