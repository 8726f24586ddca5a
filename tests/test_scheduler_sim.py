"""The task scheduler through `tal run` on the simulator: an injected MATFAIL is recovered and
rescheduled and the task still ends ASMFREE; the JSON and the trace carry every try; the flags'
bad values are usage errors."""
import json
from pathlib import Path

import pytest

from cli_util import run_cli
from runtime.trace import read_trace

ROOT = Path(__file__).resolve().parent.parent
EX = ROOT / "programs" / "examples"


def test_an_injected_matfail_is_rescheduled_and_the_task_completes(tmp_path, capsys):
    trace = tmp_path / "t.jsonl"
    # 30 cycles into the pull (of 60 at the paced 18.6 Hz loop)
    code, out, err = run_cli(["run", str(EX / "rmv_loc_pin.tal"), "--inject", "3:matfail@30", "--json",
                              "--trace", str(trace)], capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["ok"] and data["counts"]["tries"] == 2 and data["counts"]["reschedules"] == 1
    first, second = data["tries"]
    assert (first["try"], first["robstate"], first["failure"]) == (1, "MATFAIL", "injected")
    assert first["recovery"]["ok"] and first["recovery"]["released"] == ["LOCPIN1"] and first["rescheduled"]
    assert (second["try"], second["robstate"]) == (2, "ASMFREE")
    assert [t["robstate"] for t in data["tasks"]] == ["ASMFREE"]         # the task's last try
    assert [(i["line"], i["try"], i["kind"]) for i in data["injected"]] == [(3, 1, "matfail")]
    recs = read_trace(trace)
    assert [r["try"] for r in recs if r["event"] == "try"] == [1, 2]
    assert [r["kind"] for r in recs if r["event"] == "inject"] == ["matfail"]
    # the second try pulled the pin all the way out: the sim has it away from its hole
    assert [r for r in recs if r["event"] == "result"][-1]["robstate"] == "ASMFREE"


@pytest.mark.parametrize("argv, words", [(["--inject", "9:objfail"], "line 9 is not a task"),
                                         (["--inject", "3:explode"], "--inject"),
                                         (["--repeat", "0"], "--repeat"), (["--on-failure", "retry"], "--on-failure"),
                                         (["--repeat", "2", "--backend", "serial", "--arm", "loop://", "--sensor",
                                           "loop://"], "unload + set-up")])
def test_bad_scheduler_flags_are_usage_errors(argv, words, capsys):
    code, out, err = run_cli(["run", str(EX / "rmv_loc_pin.tal"), *argv], capsys)
    assert code == 2 and words in err and "Traceback" not in err


@pytest.mark.slow
def test_the_demo_with_injected_objfail_and_matfail_still_completes(tmp_path, capsys):
    code, out, err = run_cli(["run", str(ROOT / "programs" / "demo.tal"), "--inject", "7:objfail",
                              "--inject", "8:matfail"], capsys)
    assert code == 0, out + err
    assert "6/6 tasks ASMFREE" in out and "8 tries, 2 rescheduled" in out
    assert out.count("rescheduled, try 2 of 2") == 2
    assert "(try 1 of 2) [injected objfail]" in out and "(try 1 of 2) [injected matfail]" in out


@pytest.mark.slow
def test_the_sim_repeats_with_a_changeover_in_the_trace(tmp_path, capsys):
    trace = tmp_path / "t.jsonl"
    code, out, err = run_cli(["run", str(EX / "rmv_loc_pin.tal"), "--repeat", "2", "--json", "--trace", str(trace)],
                             capsys)
    assert code == 0, err
    data = json.loads(out)
    assert data["counts"]["products_complete"] == 2 and len(data["changeovers"]) == 1
    recs = read_trace(trace)
    assert [r["event"] for r in recs].count("changeover") == 1
    ts = [r["t"] for r in recs]
    assert ts == sorted(ts)
