"""`tal check` and `tal compile`: exit codes 0/1/2, output, no tracebacks, no MuJoCo."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from cli_util import run_cli
from tal.cli import main

ROOT = Path(__file__).resolve().parent.parent
DEMO = str(ROOT / "programs" / "demo.tal")
CELL = str(ROOT / "programs" / "cells" / "thesis.toml")


run = run_cli


def test_check_clean(capsys):
    code, out, err = run(["check", DEMO], capsys)
    assert code == 0 and "ok, 6 instructions" in out and err == ""


def test_check_errors_exit_1(tmp_path, capsys):
    p = tmp_path / "bad.tal"
    p.write_text(f'CELL "{CELL}"\nSIMP_PEG_IN_HOLE PEG9 PEG3_SIDE1 FIT BLOCKS_SIDE4\n')
    code, out, err = run(["check", str(p)], capsys)
    assert code == 1
    assert f"{p}:2:18: error: unknown object PEG9" in err and "did you mean PEG3?" in err and "Traceback" not in err


@pytest.mark.parametrize("argv", [["check"], ["check", "/no/such/file.tal"], ["compile", DEMO, "--format", "xml"],
                                  ["check", DEMO, "--cell", "/no/such/cell.toml"], ["check", DEMO, "--bogus"], [],
                                  ["compile", str(ROOT)]])
def test_usage_errors_exit_2(argv, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2 and "Traceback" not in err


def test_cell_override(tmp_path, capsys):
    p = tmp_path / "nocell.tal"
    p.write_text("SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4\n")
    assert run(["check", str(p)], capsys)[0] == 1
    assert run(["check", str(p), "--cell", CELL], capsys)[0] == 0


def test_bad_cell_model_is_a_program_error(tmp_path, capsys):
    cell = tmp_path / "c.toml"
    cell.write_text(Path(CELL).read_text().replace("mass = 0.18", 'mass = "x"', 1))
    code, out, err = run(["check", DEMO, "--cell", str(cell)], capsys)
    assert code == 1 and "[objects.PEG1.mass]" in err and f"{cell}:" in err


def test_compile_text_json_and_output_file(tmp_path, capsys):
    code, out, _ = run(["compile", DEMO], capsys)
    assert code == 0 and out.startswith("# TAL plan") and "L7 INSERT obj=PEG3" in out
    code, out2, _ = run(["compile", DEMO], capsys)
    assert out2 == out                                   # deterministic
    code, js, _ = run(["compile", DEMO, "--format", "json"], capsys)
    data = json.loads(js)
    assert data["cell"] == "thesis" and any(p["kind"] == "INSERT" for s in data["steps"] for p in s["primitives"])
    target = tmp_path / "demo.plan"
    assert run(["compile", DEMO, "-o", str(target)], capsys)[0] == 0
    assert target.read_text() == out


def test_stdin(monkeypatch, capsys):
    import io
    monkeypatch.setattr(sys, "stdin", io.StringIO("SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6\n"))
    assert run(["check", "-", "--cell", CELL], capsys)[0] == 0


def test_check_and_compile_do_not_import_mujoco():
    code = ("import sys; from tal.cli import main; rc = main(['compile', %r, '-o', '/dev/null']); "
            "assert rc == 0, rc; assert 'mujoco' not in sys.modules, 'mujoco imported'" % DEMO)
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_console_script_reports_without_traceback(tmp_path):
    p = tmp_path / "x.tal"
    p.write_bytes(b"\xff\xfe garbage")
    r = subprocess.run([sys.executable, "-m", "tal.cli", "check", str(p)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and "UTF-8" in r.stderr and "Traceback" not in r.stderr
