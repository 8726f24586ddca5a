"""mypy is clean on what `[tool.mypy]` names: all of runtime/ and tal/, every def typed in the
modules that cross layers. Part of `make test` (CI): a cold run takes ~30 s of CPU, a rerun
with mypy's incremental cache (.mypy_cache) a second or two."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_mypy_is_clean_on_runtime_and_tal():
    pytest.importorskip("mypy")
    done = subprocess.run([sys.executable, "-m", "mypy"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Success: no issues found" in done.stdout
