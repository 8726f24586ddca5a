"""`tal bench PROGRAM --line N` of the four fastening verbs: the insertion bench's statistics from
the insertion bench's errors, seeded, the example programs fastened, a failure kind when the
program asks too little, and the insertion-only flags refused. A few trials each (fast)."""
import json
from pathlib import Path

import pytest

from tests.cli_util import run_cli, strip_wall
from tests.fastening_util import THESIS

EX = Path(__file__).resolve().parent.parent / "programs" / "examples"
IDEAL = ["--ideal", "--lateral", "0.3", "--tilt", "0.3", "--workers", "1", "--json"]


def bench(capsys, program, line, *more):
    code, out, err = run_cli(["bench", str(program), "--line", str(line), *more], capsys)
    assert code == 0, err
    return json.loads(out)


@pytest.mark.parametrize("example,line", [("force_fit", 4), ("peg_retain", 4), ("push_twist", 3)])
def test_the_example_fastens_in_every_trial_and_reports_its_errors(capsys, example, line):
    d = bench(capsys, EX / f"{example}.tal", line, "--trials", "2", *IDEAL)
    assert d["result"]["successes"] == 2, d["trials_detail"]
    assert d["result"]["ci95"][0] > 0.0 and d["result"]["ci95"][1] == 1.0
    assert 0 < d["result"]["median_time_s"] <= d["result"]["p95_time_s"]
    assert d["result"]["p99_peak_force_n"] > 5.0                      # it pushed: the signature's force
    # the errors the trials really started from: within what was drawn (lateral ±0.3 mm plus the fixture's)
    fix = d["conditions"]["fixture_mm"]
    for t in d["trials_detail"]:
        assert abs(t["realised"]["x_mm"]) <= 0.3 + fix + 0.1 and abs(t["realised"]["y_mm"]) <= 0.3 + fix + 0.1
        assert abs(t["realised"]["axial_mm"]) <= d["conditions"]["grasp_axial_mm"] + 0.05
    assert d["conditions"]["idealised"]                             # --ideal is named


def test_a_short_screw_reports_its_torque_and_never_turns_beyond_torqthr(tmp_path, capsys):
    # (with the grasp's axial error of the cell, ±0.5 mm, this 3 mm thread ends grasp_slip at ~0.4 N·m
    # today, where the same task held as planned tightens (test_fastening_run): see the bench results)
    cell = tmp_path / "cell.toml"
    cell.write_text(THESIS.read_text().replace("thread_length = 30.0", "thread_length = 3.0"))
    prog = tmp_path / "screw.tal"
    prog.write_text("SCREW BOLT BOLT_SIDE1 FIT BLOCKS_SIDE6 GUARDED TORQTHR.EQ. 0.8 Nm DEPTH.EQ. 3 mm\n")
    argv = ["bench", str(prog), "--line", "1", "--cell", str(cell), "--trials", "1", *IDEAL[:-1]]
    code, out, err = run_cli(argv, capsys)
    assert code == 0, err
    head = next(x for x in out.splitlines() if x.startswith("verb"))
    row = next(x for x in out.splitlines() if x.startswith("SCREW")).split()
    assert "p99 |M| N·m" in head and "p99 T N·m" in head and row[0] == "SCREW", out
    assert 0.1 < float(row[-2]) <= 0.8 * 1.15                        # it turned against the thread, never past TORQTHR
    assert float(row[-3]) > float(row[-2])        # |M| at the sensor: the bolt's torque and the push 68 mm off its axis
    fails = out.split("SCREW failures:")[1].split() if "SCREW failures:" in out else []
    assert row[1] == "100.0%" or fails[0] in ("cross_thread", "no_engagement", "grasp_slip", "torque_limit"), out


def test_same_seed_same_trials_and_a_forcethr_too_low_is_force_limit(tmp_path, capsys):
    a = bench(capsys, EX / "force_fit.tal", 4, "--trials", "2", "--seed", "5", "--workers", "1", "--json")
    b = bench(capsys, EX / "force_fit.tal", 4, "--trials", "2", "--seed", "5", "--workers", "1", "--json")
    for d in (a, b):                       # the real-time factor is wall time too
        d.pop("rtf"), d["result"].pop("rtf")
    assert strip_wall(a) == strip_wall(b)
    assert a["conditions"]["rate_hz"] < 30 and a["conditions"]["noise_counts"] > 0    # the cell's real conditions
    prog = tmp_path / "low.tal"
    prog.write_text((EX / "force_fit.tal").read_text().replace("FORCETHR.EQ. 35 N", "FORCETHR.EQ. 10 N")
                    .replace('"../cells/thesis.toml"', json.dumps(str(THESIS))))
    low = bench(capsys, prog, 4, "--trials", "2", *IDEAL)
    assert low["result"]["successes"] == 0 and low["result"]["failures"] == {"force_limit": 2}
    assert low["result"]["p99_peak_force_n"] <= 10 * 1.15


@pytest.mark.parametrize("flag", [["--strategies", "thesis"], ["--strategy", "admittance"], ["--yaw", "2"],
                                  ["--cell-kind", "quasistatic"], ["--rcc", "on"]])
def test_an_insertion_only_flag_is_refused(capsys, flag):
    code, out, err = run_cli(["bench", str(EX / "push_twist.tal"), "--line", "3", "--trials", "1", *flag], capsys)
    assert code == 2 and f"{flag[0]}: not for PUSH_TWIST on line 3" in err and "Traceback" not in err
