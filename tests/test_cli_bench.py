"""`tal bench`: the JSON the issue specifies, strategies side by side, usage errors."""
import json
from pathlib import Path

import pytest

from cli_util import run_cli
from tal.cli import main

ROOT = Path(__file__).resolve().parent.parent
PROG = str(ROOT / "programs" / "peg_in_hole.tal")


run = run_cli


def test_bench_json_shape(capsys):
    code, out, err = run(["bench", PROG, "--trials", "3", "--workers", "1", "--json", "--seed", "3"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert [s["name"] for s in data["strategies"]] == ["thesis", "admittance"]
    for s in data["strategies"]:
        assert set(s) >= {"name", "success_rate", "ci95", "median_time_s", "p95_time_s", "p99_peak_force_n", "failures"}
        lo, hi = s["ci95"]
        assert 0 <= lo <= s["success_rate"] <= hi <= 1
        assert s["trials"] == 3 and s["successes"] + sum(s["failures"].values()) == 3
    assert "rtf" in data and data["line"] == 5 and data["hole_side"] == "BLOCKS_SIDE4"
    # the same seed gives the same trials
    code, out2, _ = run(["bench", PROG, "--trials", "3", "--workers", "1", "--json", "--seed", "3"], capsys)
    strip = lambda d: [{k: v for k, v in s.items() if k not in ("rtf", "wall_worker_s")} for s in d["strategies"]]  # noqa: E731
    assert strip(json.loads(out2)) == strip(data)


@pytest.mark.parametrize("argv", [["bench"], ["bench", PROG, "--strategies", "magic"], ["bench", PROG, "--trials", "0"],
                                  ["bench", str(ROOT / "programs" / "examples" / "screw.tal"), "--trials", "1"]])
def test_bench_usage_errors(argv, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2 and "Traceback" not in err
