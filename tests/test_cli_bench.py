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
    # the conditions, what was asked and what the trials really started from
    c = data["conditions"]
    assert c["idealised"] == [] and c["rate_hz"] < 20 and c["noise_counts"] > 0
    assert c["grasp"].startswith("pivots in the pads") and c["rcc"] == "none"     # the cell model's
    assert data["asked"]["tilt_deg"] == 1.0 and data["asked"]["grasp_axial_mm"] == 0.5
    assert set(data["realised"]) == {"x_mm", "y_mm", "tilt_x_deg", "tilt_y_deg", "axial_mm"}
    assert data["realised"]["tilt_x_deg"]["std"] > 0.05            # the x tilt is really there
    assert all(t["max_axial_speed_mm_s"] <= 1.05 * data["speed_limit_mm_s"] for t in data["trials_detail"])
    # the same seed gives the same trials
    code, out2, _ = run(["bench", PROG, "--trials", "3", "--workers", "1", "--json", "--seed", "3"], capsys)
    strip = lambda d: [{k: v for k, v in s.items() if k not in ("rtf", "wall_worker_s")} for s in d["strategies"]]  # noqa: E731
    assert strip(json.loads(out2)) == strip(data)


@pytest.mark.parametrize("argv", [["bench"], ["bench", PROG, "--strategies", "magic"], ["bench", PROG, "--trials", "0"],
                                  ["bench", str(ROOT / "programs" / "examples" / "screw.tal"), "--trials", "1"],
                                  ["bench", PROG, "--rate", "500", "--trials", "1"],
                                  ["bench", PROG, "--cell-kind", "quasistatic", "--ideal", "--trials", "1"],
                                  ["bench", PROG, "--cell-kind", "quasistatic", "--rcc", "on", "--trials", "1"],
                                  ["bench", PROG, "--cell-kind", "quasistatic", "--reduced", "--trials", "1"],
                                  ["bench", PROG, "--rcc", "maybe", "--trials", "1"]])
def test_bench_usage_errors(argv, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2 and "Traceback" not in err


def test_the_reduced_scene_is_named_and_gives_the_same_trials(capsys):
    """--reduced cuts only the bench's hole: the same physics for the insertion, so the same
    trial bit for bit (what makes it a speed-up and not another condition)."""
    argv = ["bench", PROG, "--trials", "2", "--workers", "1", "--json", "--seed", "2", "--strategies", "admittance"]
    code, out, err = run(argv, capsys)
    assert code == 0, err
    code, out_r, err = run(argv + ["--reduced"], capsys)
    assert code == 0, err
    whole, reduced = json.loads(out), json.loads(out_r)
    assert "scene" not in whole["conditions"]
    assert reduced["conditions"]["scene"] == "reduced: only PEG3 and the hole BLOCKS_SIDE4"
    assert reduced["trials_detail"] == whole["trials_detail"]


def test_bench_announces_its_trials_and_an_estimate_before_it_starts(capsys, monkeypatch):
    # the real strategies on the quasi-static cell take minutes a trial (0.1x real time): fast
    # stand-ins with their names keep this a test of what the command prints, and when
    from runtime import bench
    from types import SimpleNamespace

    def fast(name):
        done = SimpleNamespace(ok=True, failure=None, time_s=1.0, depth_mm=20.0, peak_force_n=1.0,
                               peak_torque_nm=0.0, corrections=SimpleNamespace(as_dict=dict), detail="")
        return SimpleNamespace(name=name, run=lambda io, params, hook=None: done)
    monkeypatch.setattr(bench, "get_strategy", fast)
    code, out, err = run(["bench", PROG, "--trials", "3", "--workers", "1", "--cell-kind", "quasistatic"], capsys)
    assert code == 0, err
    first, second = err.splitlines()[:2]
    assert first.startswith("bench: 2 × 3 trials (thesis, admittance), about ")
    assert "an estimate, from one calibration trial each: thesis " in first and "with 1 worker on this machine" in first
    assert second.startswith("bench: 1/6 trials")            # the estimate comes before the first trial


class _Slow:
    """A strategy whose every trial takes 50 ms of wall time."""
    name = "slow"

    def run(self, io, params):
        import time
        from types import SimpleNamespace
        time.sleep(0.05)
        return SimpleNamespace(ok=True, failure=None, time_s=1.0, depth_mm=20.0, peak_force_n=1.0,
                               peak_torque_nm=0.0, corrections=SimpleNamespace(as_dict=dict), detail="")


class _Io:
    def time_s(self):
        return 0.0


def test_the_estimate_is_measured_and_scaled_by_the_free_cores(monkeypatch):
    from runtime import bench
    monkeypatch.setattr(bench, "free_cores", lambda wanted: 2.0)
    est = bench.estimate(lambda spec: _Io(), {}, [_Slow()], trials=100, seed=1, workers=4)
    assert 0.05 <= est.trial_s["slow"] < 1.0
    assert est.total_s() == pytest.approx(est.setup_s + est.trial_s["slow"] * 100 / 2.0)


def test_free_cores_leaves_out_the_load_of_other_jobs(monkeypatch):
    from runtime import bench
    monkeypatch.setattr(bench.os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    monkeypatch.setattr(bench.os, "getloadavg", lambda: (1.0, 0.0, 0.0))     # only this process
    assert bench.free_cores(4) == 2.0 and bench.free_cores(1) == 1.0
    monkeypatch.setattr(bench.os, "getloadavg", lambda: (1.5, 0.0, 0.0))     # half a core busy elsewhere
    assert bench.free_cores(4) == pytest.approx(1.5)
    monkeypatch.setattr(bench.os, "getloadavg", lambda: (8.0, 0.0, 0.0))     # an overloaded machine
    assert bench.free_cores(4) == 1.0
