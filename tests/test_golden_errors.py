"""Bad programs and the diagnostics they must produce (tests/golden/errors/*.tal -> *.err)."""
import os
from pathlib import Path

import pytest

from tal.compiler import compile_file
from golden_util import check_golden

ROOT = Path(__file__).resolve().parent.parent
CASES = sorted((ROOT / "tests" / "golden" / "errors").glob("*.tal"))


@pytest.mark.parametrize("case", CASES, ids=lambda p: p.stem)
def test_bad_program_diagnostics(case, update_golden, monkeypatch):
    monkeypatch.chdir(ROOT)
    rel = os.path.relpath(case, ROOT)
    comp = compile_file(rel)
    assert not comp.ok, f"{case.name} should not compile"
    check_golden(case.with_suffix(".err"), comp.report() + "\n", update_golden)
    for d in comp.diagnostics:
        assert d.span.line >= 1 and d.span.column >= 1
