"""The interactive session on a fake cell: state that persists, is restored on failure, :plan, :save/:load, completion."""
import io
import re
from pathlib import Path

import pytest

from runtime.fake_backend import FakeBackend
from runtime.executor import ASMFREE, MATFAIL, OBJFAIL
from tal.repl import Repl, complete
from tal.session import Session, SessionError

ROOT = Path(__file__).resolve().parent.parent
PIN = "RMV_LOC_PIN LOCPIN1 LOCPIN1_SIDE1 FIT BLOCKS_SIDE9 GUARDED"
PEG3 = "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0"


def session(thesis_cell, **fake):
    cells = []

    def make(model):
        cells.append(FakeBackend(model, **fake))
        return cells[-1]

    s = Session(thesis_cell, make)
    s.fakes = cells
    return s


def states(s):
    return {r["name"]: r["state"] for r in s.objects()}


def test_the_world_persists_between_instructions(thesis_cell):
    s = session(thesis_cell)
    o = s.submit(PIN)
    assert o.ok and o.result.robstate == ASMFREE and o.line == 1
    assert s.fakes[0].carried == ["LOCPIN1"]
    assert states(s)["LOCPIN1"] == "removed at line 1"
    again = s.submit(PIN)      # the pin is gone now: the checker knows it from the state
    assert not again.ok and again.result is None
    assert "LOCPIN1 is not in the assembly (removed on line 1)" in again.diagnostics[0].message
    assert [a.source for a in s.accepted] == [PIN]


def test_a_failed_task_restores_the_state_and_says_so(thesis_cell):
    s = session(thesis_cell, grasp_ok=False)
    o = s.submit(PIN)
    assert o.result.robstate == OBJFAIL and o.restored and not o.ok
    assert states(s)["LOCPIN1"] == "in the assembly from the start"
    assert s.accepted == []
    out = io.StringIO()
    Repl(s, out).show(o)
    assert "OBJFAIL" in out.getvalue() and "back as it was before it" in out.getvalue()
    # restored: the same removal is accepted once the gripper works
    s.fakes[0].grasp_ok = True
    assert s.submit(PIN).ok
    assert states(s)["LOCPIN1"] == "removed at line 2"


class _Interrupting(FakeBackend):
    """Ctrl-C arrives during the second free motion."""
    def move_flange(self, pose, speed, force_limit_n):
        if len(self.moves) == 1:
            raise KeyboardInterrupt
        super().move_flange(pose, speed, force_limit_n)


def test_ctrl_c_in_a_motion_holds_restores_and_returns(thesis_cell):
    cells = []
    s = Session(thesis_cell, lambda m: cells.append(_Interrupting(m)) or cells[-1])
    o = s.submit(PIN)
    assert o.interrupted and o.restored and o.result.robstate == MATFAIL and o.result.failure == "interrupted"
    assert cells[0].servos, "the executor held the arm where it was"
    assert states(s)["LOCPIN1"] == "in the assembly from the start"
    assert s.accepted == []


def test_plan_shows_without_running_or_keeping(thesis_cell):
    s = session(thesis_cell)
    o = s.plan(PIN)
    assert o.step is not None and o.result is None
    assert [p.KIND for p in o.step.primitives][:3] == ["MOVE_FREE", "MOVE_FREE", "GRASP"]
    assert any(p.KIND == "PULL" for p in o.step.primitives)
    assert s.fakes[0].moves == [] and s.lines == []
    assert states(s)["LOCPIN1"] == "in the assembly from the start"
    assert s.submit(PIN).ok and s.lines == [PIN]     # nothing was used up by :plan


def test_errors_are_rendered_with_the_caret_on_the_session_line(thesis_cell):
    s = session(thesis_cell)
    s.submit(PIN)
    o = s.submit("SIMP_PEG_IN_HOLE PEG9 PEG3_SIDE1 FIT BLOCKS_SIDE4")
    text = o.render_diagnostics(s.lines)
    assert text.splitlines()[0] == "<repl>:2:18: error: unknown object PEG9"
    assert "  2 | SIMP_PEG_IN_HOLE PEG9" in text and "\n    |                  ^^^^" in text
    assert s.fakes[0].requests == []      # nothing moved for it
    syntax = s.submit("SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT")
    assert "incomplete instruction" in syntax.diagnostics[0].message and syntax.result is None


def test_save_then_load_reproduces_the_accepted_instructions(thesis_cell, tmp_path):
    s = session(thesis_cell)
    assert s.submit(PIN).ok
    s.submit("SIMP_PEG_IN_HOLE PEG9 PEG3_SIDE1 FIT BLOCKS_SIDE4")      # not accepted, not saved
    path = tmp_path / "session.tal"
    assert s.save(str(path)) == 1
    text = path.read_text()
    assert text.splitlines()[1].startswith('CELL "') and text.strip().endswith(PIN)
    from tal.compiler import compile_file
    comp = compile_file(str(path))          # the CELL header is right from where the file is
    assert comp.ok, comp.report()
    fresh = session(thesis_cell)
    rep = fresh.load(str(path))
    assert rep.ok and [o.source for o in rep.outcomes] == [PIN] and rep.note == ""


def test_load_stops_at_the_first_failure_and_reports_the_files_line(thesis_cell, tmp_path):
    prog = tmp_path / "p.tal"
    prog.write_text(f"# two removals of the same pin\n{PIN}\n\n{PIN}\n{PEG3}\n")
    s = session(thesis_cell)
    seen = []
    rep = s.load(str(prog), on_outcome=seen.append)
    assert [o.ok for o in rep.outcomes] == [True, False] and len(seen) == 2
    text = rep.outcomes[1].render_diagnostics(s.lines)
    assert text.startswith(f"{prog}:4:") and f"  4 | {PIN}" in text
    bad = tmp_path / "bad.tal"
    bad.write_text(f"{PIN}\nSIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1\n")
    rep = session(thesis_cell).load(str(bad))
    assert rep.syntax and rep.outcomes == []          # a syntax error anywhere: nothing runs
    with pytest.raises(SessionError, match="no such program file"):
        s.load(str(tmp_path / "missing.tal"))


def test_reset_gives_a_fresh_cell(thesis_cell):
    s = session(thesis_cell)
    assert s.submit(PIN).ok
    s.reset()
    assert len(s.fakes) == 2 and s.accepted == [] and s.lines == []
    assert states(s)["LOCPIN1"] == "in the assembly from the start"
    assert s.submit(PIN).ok and s.fakes[1].carried == ["LOCPIN1"]


def test_objects_show_sides_and_where_parts_sit(thesis_cell):
    s = session(thesis_cell)
    rows = {r["name"]: r for r in s.objects()}
    assert rows["BLOCKS"]["state"] == "fixed" and rows["PEG3"]["state"] == "presented"
    sides = {x["name"]: x["state"] for x in rows["BLOCKS"]["sides"]}
    assert sides["BLOCKS_SIDE9"] == "holds LOCPIN1 from the start" and sides["BLOCKS_SIDE4"] == "free"
    assert {x["name"]: x["state"] for x in rows["LOCPIN1"]["sides"]}["LOCPIN1_SIDE1"] == "in BLOCKS_SIDE9"


def test_meta_commands_through_the_repl(thesis_cell, tmp_path):
    s = session(thesis_cell)
    out = io.StringIO()
    r = Repl(s, out)
    for line in [":help", ":where", ":home", f":plan {PIN}", ":objects", ":bogus", ":save", f":trace {tmp_path / 't.jsonl'}",
                 PIN, ":trace off"]:
        assert r.handle(line)
    assert r.handle(":quit") is False
    text = out.getvalue()
    for cmd in (":plan", ":where", ":home", ":reset", ":objects", ":load", ":save", ":trace", ":quit"):
        assert f"    {cmd}" in text, cmd              # :help lists every command
    assert "flange  x   204.00" in text and "steps   B" in text and "wrench  Fx" in text
    assert "at home" in text and s.fakes[0].moves[0] == pytest.approx((204.0, 0.0, 250.0, 0.0, 90.0, 0.0))
    assert "unknown command :bogus" in text and ":save needs FILE" in text
    assert r.failures == 2
    assert (tmp_path / "t.jsonl").read_text().count('"event":"result"') == 1


# ---------------------------------------------------------------- completion

def words(s, before):
    return [t.strip() for t, _, _ in complete(s, before)]


def test_completion_is_position_aware(thesis_cell):
    s = session(thesis_cell)
    assert "SIMP_PEG_IN_HOLE" in words(s, "") and "RMV_LOC_PIN" in words(s, "RM")
    assert words(s, "simp") == ["SIMP_PEG_IN_HOLE"] and complete(s, "simp")[0][1] == -4
    assert words(s, "RMV_LOC_PIN ") == ["LOCPIN1"]                       # only what is in the assembly
    assert "PEG3" in words(s, "SIMP_PEG_IN_HOLE ") and "LOCPIN1" not in words(s, "SIMP_PEG_IN_HOLE ")
    assert words(s, "SIMP_PEG_IN_HOLE PEG3 ") == ["PEG3_SIDE1", "PEG3_SIDE2"]
    assert words(s, "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 ") == ["FIT"]
    assert set(words(s, "FLIP_OVER TAB1 TAB1_SIDE1 ")) == {"AGAINST", "COPLANAR"}
    holes = words(s, "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT ")
    assert "BLOCKS_SIDE4" in holes and "BLOCKS_SIDE9" not in holes       # taken by the locating pin
    assert all(thesis_cell.sides[h].kind == "hole" for h in holes)
    assert words(s, "RMV_LOC_PIN LOCPIN1 LOCPIN1_SIDE1 FIT ") == ["BLOCKS_SIDE9"]
    faces = words(s, "PROV_TEMP_SUP SUPPORT1 SUPPORT1_SIDE1 AGAINST ")
    assert faces and all(thesis_cell.sides[f].kind == "face" for f in faces)
    tail = words(s, "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 ")
    assert "GUARDED" in tail and "FREE_MOVE" not in tail and "FORCETHR.EQ." in tail and "DWELL.EQ." not in tail
    more = words(s, "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8 ")
    assert "FORCETHR.EQ." not in more and "DEPTH.EQ." in more and "GUARDED" not in more
    assert words(s, "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 STRATEGY.EQ. ") == ["AUTO", "THESIS", "ADMITTANCE", "WRIST"]
    assert words(s, "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 FORCETHR.EQ. ") == []
    # the state moves the offers on
    assert s.submit(PIN).ok
    assert "BLOCKS_SIDE9" in words(s, "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT ")


def test_completion_of_meta_commands_and_files(thesis_cell, tmp_path):
    s = session(thesis_cell)
    assert words(s, ":pl") == [":plan"] and words(s, ":") [0] == ":help"
    assert words(s, ":plan RMV_L") == ["RMV_LOC_PIN"] and words(s, ":plan RMV_LOC_PIN ") == ["LOCPIN1"]
    (tmp_path / "prog.tal").write_text("")
    (tmp_path / "sub").mkdir()
    got = words(s, f":load {tmp_path}/")
    assert f"{tmp_path}/prog.tal" in got and f"{tmp_path}/sub/" in got
    assert "off" in words(s, ":trace o")


def test_ctrl_c_ends_a_script_read_from_stdin(thesis_cell):
    s = Session(thesis_cell, lambda m: _Interrupting(m))
    out = io.StringIO()
    with pytest.raises(KeyboardInterrupt):
        Repl(s, out).run_lines(io.StringIO(f"{PIN}\n:objects\n"))
    assert "interrupted: stopped by the operator" in out.getvalue() and "FIXTURE" not in out.getvalue()


class _Broken(FakeBackend):
    def request(self, obj):
        raise ValueError("no such thing")


def test_a_bug_below_keeps_the_session_alive(thesis_cell):
    s = Session(thesis_cell, lambda m: _Broken(m))
    o = s.submit("SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4")
    assert o.restored and o.result.failure == "internal" and "ValueError: no such thing" in o.result.detail
    assert states(s)["PEG3"] == "presented"


def test_load_through_the_repl_reports_progress(thesis_cell, tmp_path):
    prog = tmp_path / "p.tal"
    prog.write_text(f'CELL "elsewhere.toml"\n{PIN}\n{PIN}\n')
    out = io.StringIO()
    r = Repl(session(thesis_cell), out)
    r.handle(f":load {prog}")
    text = out.getvalue()
    assert re.search(r"^line 1\s+ASMFREE", text, re.M) and f"{prog}:3:13: error: LOCPIN1 is not in the assembly" in text
    assert f"{prog}: stopped at its line 3 after 1 ASMFREE" in text
    assert "names the cell elsewhere.toml" in text and r.failures == 1
    r.handle(":load /no/such/file.tal")
    assert "no such program file" in out.getvalue() and r.failures == 2


def test_save_and_trace_never_write_over_what_the_session_reads(thesis_cell, tmp_path):
    import shutil
    cell = tmp_path / "cell.toml"
    shutil.copyfile(thesis_cell.path, cell)
    from runtime.cellmodel import load_cell
    model = load_cell(cell)
    prog = tmp_path / "p.tal"
    prog.write_text(f'CELL "cell.toml"\n{PIN}\n', encoding="utf-8")
    before = {p: p.read_bytes() for p in (cell, prog)}
    with pytest.raises(SessionError, match="is the cell model"):
        Session(model, lambda m: FakeBackend(m), trace_path=str(cell))
    s = Session(model, lambda m: FakeBackend(m))
    assert s.load(str(prog)).ok
    link = tmp_path / "again.tal"
    link.symlink_to(prog)                                   # another name of the same file
    for path in (prog, link):
        with pytest.raises(SessionError, match="read by :load"):
            s.save(str(path))
    with pytest.raises(SessionError, match="is the cell model"):
        s.set_trace(str(cell))
    trace = tmp_path / "t.jsonl"
    s.set_trace(str(trace))
    with pytest.raises(SessionError, match="is the trace"):
        s.save(str(trace))
    assert {p: p.read_bytes() for p in (cell, prog)} == before and trace.stat().st_size >= 0
    assert s.save(str(tmp_path / "new.tal")) == 1            # a new file is written as before
