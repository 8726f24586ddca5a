"""Bench campaigns: the grid file, the streamed JSONL results, resuming, and the report."""
import json
from pathlib import Path

import pytest

from cli_util import run_cli
from runtime import campaign as C
from runtime import campaign_report as R

ROOT = Path(__file__).resolve().parent.parent
CELL = ROOT / "programs" / "cells" / "thesis.toml"


def parse(text, tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return C.load_campaign(str(p))


def test_a_campaign_file_gives_its_grid(tmp_path):
    c = parse('[campaign]\nprogram = "p.tal"\ntrials = 3\n[grid]\nstrategies = ["thesis"]\n'
              'clearance_mm = ["cell", 0.1]\nrate_hz = [18, 40]\nseeds = [1, 2]\n', tmp_path)
    assert c.program == str(tmp_path / "p.tal") and c.results == str(tmp_path / "c.results.jsonl")
    assert len(c.cells()) == 4 and c.size() == 4 * 2 * 3
    assert {(x["clearance_mm"], x["rate_hz"]) for x in c.cells()} == {("cell", 18.0), ("cell", 40.0), (0.1, 18.0), (0.1, 40.0)}
    assert c.cells()[0]["lateral_mm"] == 1.0 and c.cells()[0]["friction"] == "cell"


@pytest.mark.parametrize("text, says", [
    ('[grid]\n', "campaign.program"),
    ('[campaign]\nprogram = "p.tal"\ntrails = 3\n', "campaign.trails: unknown key"),
    ('[campaign]\nprogram = "p.tal"\n[grid]\nstrategies = ["magic"]\n', "unknown strategy 'magic'"),
    ('[campaign]\nprogram = "p.tal"\n[grid]\nfriction = [-0.1]\n', "grid.friction: -0.1 is not a number >= 0"),
    ('[campaign]\nprogram = "p.tal"\n[grid]\nlateral_mm = ["cell"]\n', "grid.lateral_mm: 'cell' is not a number >= 0"),
    ('[campaign]\nprogram = "p.tal"\n[grid]\nseeds = [1, 1]\n', "grid.seeds"),
    ('[campaign]\nprogram = "p.tal"\n[grid]\nrate_hz = []\n', "grid.rate_hz: an empty list"),
    ('[campaign]\nprogram = "p.tal"\ntrials = 0\n', "campaign.trials"),
    ('[campaign]\nprogram = "p.tal"\nrcc = "on"\n', "campaign.rcc: true or false"),
    ('[campaign\n', "TOML syntax error"),
])
def test_a_bad_campaign_file_says_where(text, says, tmp_path):
    with pytest.raises(C.CampaignError, match=r"c\.toml: .*" + says.replace("(", r"\(").replace("[", r"\[")):
        parse(text, tmp_path)


def test_a_campaign_mounts_the_rcc_and_its_hash_says_so(tmp_path):
    base = '[campaign]\nprogram = "p.tal"\n'
    c, on, off = (parse(base + extra, tmp_path) for extra in ("", "rcc = true\n", "rcc = false\n"))
    assert (c.rcc, on.rcc, off.rcc) == (None, True, False)
    assert "rcc" not in c.as_dict()              # the campaigns from before the key keep their hash
    hashes = {C.campaign_hash(x, "", "") for x in (c, on, off)}
    assert len(hashes) == 3


HEAD = {"format": C.FORMAT, "campaign_hash": "abc", "git_commit": "1234", "mujoco": "3.0"}


def test_a_torn_last_line_is_cut_off_and_a_bad_one_before_it_is_an_error(tmp_path):
    path = tmp_path / "r.jsonl"
    rows = [json.dumps({"key": {"index": i}, "ok": True}) for i in range(3)]
    path.write_text(json.dumps(HEAD) + "\n" + "\n".join(rows) + "\n" + '{"key": {"ind')
    head, got = C.read_results(str(path), repair=True)
    assert head == HEAD and [r["key"]["index"] for r in got] == [0, 1, 2]
    assert path.read_text().endswith(rows[-1] + "\n")                 # the torn line is gone
    done, f = C.open_results(str(path), HEAD)
    f.close()
    assert done == {json.dumps({"index": i}) for i in range(3)}
    path.write_text(json.dumps(HEAD) + "\n" + "{oops\n" + rows[0] + "\n")
    with pytest.raises(C.CampaignError, match=r"r\.jsonl:2: not a JSON line"):
        C.read_results(str(path))
    path.write_text(json.dumps(HEAD) + "\n" + "[1, 2]\n" + rows[0] + "\n")
    with pytest.raises(C.CampaignError, match=r"r\.jsonl:2: not a trial record"):
        C.read_results(str(path))


def test_a_results_file_without_a_header_is_refused_not_reported(tmp_path, capsys):
    # a blank first line once let the trials through without their header: the report then
    # failed with a traceback (found by mypy: read_results' head could be None with trials)
    path = tmp_path / "r.jsonl"
    path.write_text("\n" + json.dumps({"key": {"index": 0}, "ok": True}) + "\n")
    with pytest.raises(C.CampaignError, match=r"r\.jsonl:2: not a bench campaign's results file"):
        C.read_results(str(path))
    code, out, err = run_cli(["bench", "report", str(path)], capsys)
    assert code == 2 and "not a bench campaign's results file" in err and "Traceback" not in err
    path.write_text("\n" + json.dumps(HEAD) + "\n" + json.dumps({"key": {"index": 0}, "ok": True}) + "\n")
    head, rows = C.read_results(str(path))
    assert head == HEAD and len(rows) == 1        # a blank line before the header is only a blank line


@pytest.mark.parametrize("field", ["campaign_hash", "git_commit", "mujoco"])
def test_a_resume_refuses_the_results_of_another_campaign_or_code(tmp_path, field):
    path = tmp_path / "r.jsonl"
    path.write_text(json.dumps(HEAD) + "\n")
    with pytest.raises(C.CampaignError, match=field):
        C.open_results(str(path), {**HEAD, field: "other"})


def test_results_are_valid_json_without_nan():
    from runtime.bench import TrialOutcome
    o = TrialOutcome("thesis", 0, False, "error", 0.0, float("nan"), 0.0, 0.0, 0.0, realised={"x_mm": float("inf")})
    rec = C.outcome_record(json.dumps({"index": 0}), o)
    assert rec["depth_mm"] is None and rec["realised"]["x_mm"] is None
    json.dumps(rec, allow_nan=False)


def test_the_report_pools_seeds_per_grid_cell_and_filters():
    rows = [{"key": {"lateral_mm": 1.0, "tilt_deg": 1.0, "clearance_mm": c, "friction": "cell", "rate_hz": "cell",
                     "strategy": s, "seed": seed, "index": i},
             "ok": ok, "failure": None if ok else "wedge", "time_s": 2.0 + i, "peak_force_n": 10.0 + i}
            for c in ("cell", 0.1) for s in ("thesis", "admittance") for seed in (1, 2) for i, ok in enumerate([True, False])]
    table = R.summarise_rows(rows)
    assert [t["cell"]["clearance_mm"] for t in table] == [0.1, 0.1, "cell", "cell"]
    assert len(table) == 4 and all(t["trials"] == 4 and t["successes"] == 2 for t in table)
    t = table[0]
    assert t["failures"] == {"wedge": 2} and t["median_time_s"] == 2.0 and t["ci95"][0] < 0.5 < t["ci95"][1]
    assert R.swept(rows) == ["clearance_mm"]
    assert len(R.select(rows, {"strategy": "thesis", "clearance_mm": "0.1"})) == 4
    text = R.format_table({}, rows)
    assert "clearance_mm" in text.splitlines()[0] and "wedge 2" in text


# -- end to end, on the MuJoCo cell -------------------------------------------------
def _campaign(tmp_path, trials=1):
    pytest.importorskip("mujoco")
    prog = tmp_path / "short.tal"
    # short trials: 3 mm deep, 2 s at most
    prog.write_text(f'CELL "{CELL}"\nSIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0 '
                    f'DEPTH.EQ. 3 mm TIMEOUT.EQ. 2 s\n')
    camp = tmp_path / "c.toml"
    camp.write_text(f'[campaign]\nprogram = "short.tal"\ntrials = {trials}\nreduced = true\n'
                    '[grid]\nstrategies = ["thesis"]\nclearance_mm = ["cell", 0.2]\nseeds = [4]\n')
    return camp, tmp_path / "c.results.jsonl"


def _records(path):
    lines = path.read_text().splitlines()
    no_nan = {"parse_constant": lambda c: pytest.fail(f"{c} in the results file")}
    return json.loads(lines[0], **no_nan), [json.loads(x, **no_nan) for x in lines[1:]]


def _strip(rec):
    return {k: v for k, v in rec.items() if not k.startswith("wall")}


def test_a_campaign_streams_resumes_and_reports(tmp_path, capsys):
    camp, results = _campaign(tmp_path)
    code, out, err = run_cli(["bench", "--campaign", str(camp), "--workers", "1"], capsys)
    assert code == 0, err
    head, recs = _records(results)
    assert head["campaign_hash"] and head["mujoco"] and "git_commit" in head
    assert len(recs) == 2 and len({json.dumps(r["key"], sort_keys=True) for r in recs}) == 2
    assert "2 trials run, 0 were done" in err and "trials/s" in err
    # a run killed while writing its last trial: that one is run again, the same trial
    text = results.read_text()
    results.write_text(text[: text.rstrip("\n").rfind("\n") + 1] + '{"key": {"lateral')
    code, out, err = run_cli(["bench", "--campaign", str(camp), "--workers", "1"], capsys)
    assert code == 0 and "1 trials run, 1 were done" in err
    _, again = _records(results)
    assert sorted(map(json.dumps, map(_strip, again))) == sorted(map(json.dumps, map(_strip, recs)))
    code, out, err = run_cli(["bench", "--campaign", str(camp)], capsys)
    assert code == 0 and "0 trials run, 2 were done" in err
    # another campaign into the same file is refused
    camp.write_text(camp.read_text().replace("trials = 1", "trials = 2"))
    code, out, err = run_cli(["bench", "--campaign", str(camp)], capsys)
    assert code == 2 and "campaign_hash" in err and "Traceback" not in err
    # the report, and a subset of it
    code, out, err = run_cli(["bench", "report", str(results), "--json", "--where", "strategy=thesis"], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["trials"] == 2 and [c["cell"]["clearance_mm"] for c in data["cells"]] == [0.2, "cell"]
    code, out, err = run_cli(["bench", "report", str(results), "--plot", str(tmp_path / "c.png")], capsys)
    assert code == 0 and (tmp_path / "c.png").stat().st_size > 1000 and "p99 |F| N" in out


@pytest.mark.parametrize("argv, says", [
    (["bench", "report"], "give the results file"),
    (["bench", "report", "nope.jsonl"], "no such results file"),
    (["bench", "--campaign", "nope.toml"], "file not found"),
    (["bench", "x.tal", "--address", "1.2.3.4:6379"], "--address is for --engine ray"),
])
def test_campaign_usage_errors(argv, says, capsys):
    code, out, err = run_cli(argv, capsys)
    assert code == 2 and says in err and "Traceback" not in err


def test_the_shipped_5000_trial_campaign_parses():
    c = C.load_campaign(str(ROOT / "bench" / "campaigns" / "strategies_5000.toml"))
    assert 5000 <= c.size() <= 5100 and Path(c.program).exists() and c.reduced


def test_the_report_orders_numbers_as_numbers():
    rows = [{"key": {"lateral_mm": 1.0, "tilt_deg": 1.0, "clearance_mm": "cell", "friction": "cell", "rate_hz": r,
                     "strategy": "thesis", "seed": 1, "index": 0}, "ok": True, "time_s": 1.0, "peak_force_n": 1.0}
            for r in (10.0, "cell", 2.0)]
    assert [t["cell"]["rate_hz"] for t in R.summarise_rows(rows)] == [2.0, 10.0, "cell"]
    assert [v for v, _ in R.marginal(rows, "rate_hz")["thesis"]] == [2.0, 10.0, "cell"]


@pytest.mark.slow
def test_a_killed_campaign_loses_only_the_trials_in_flight(tmp_path):
    import signal
    import subprocess
    import sys
    import time
    camp, results = _campaign(tmp_path, trials=4)
    cmd = [sys.executable, "-m", "tal.cli", "bench", "--campaign", str(camp), "--workers", "1"]
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120 and (not results.exists() or len(results.read_text().splitlines()) < 3):
        time.sleep(0.05)
    p.send_signal(signal.SIGKILL)
    p.wait()
    _, before = C.read_results(str(results))     # (a line torn by the kill would be left out)
    assert 2 <= len(before) < 8                  # killed part way
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{8 - len(before)} trials run, {len(before)} were done" in done.stderr
    _, after = _records(results)
    assert len(after) == 8 and after[:len(before)] == before


@pytest.mark.parametrize("argv, says", [
    (["bench", "--campaign", "c.toml", "--trials", "5"], "--trials: not for --campaign"),
    (["bench", "--campaign", "c.toml", "--rate", "40", "--ideal"], "--rate, --ideal: not for --campaign"),
    (["bench", "--campaign", "c.toml", "--rcc", "on"], "--rcc: not for --campaign"),
    (["bench", "report", "r.jsonl", "--seed", "2"], "--seed: not for tal bench report"),
    (["bench", "report", "r.jsonl", "--engine", "ray"], "--engine: not for tal bench report"),
])
def test_flags_a_campaign_or_a_report_does_not_take_are_refused(argv, says, capsys):
    code, out, err = run_cli(argv, capsys)
    assert code == 2 and says in err
