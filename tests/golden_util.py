"""Compare output with a checked-in golden file, or rewrite it with --update-golden."""
from pathlib import Path


def check_golden(path: Path, actual: str, update: bool):
    if update or not path.exists():
        if not update:
            raise AssertionError(f"missing golden file {path}; run pytest --update-golden and review it")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(actual, encoding="utf-8")
        return
    expected = path.read_text(encoding="utf-8")
    assert actual == expected, f"{path.name} differs from its golden file (pytest --update-golden rewrites it; review the diff)"
