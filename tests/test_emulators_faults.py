"""Fault specs, their command-line form, byte damage, and line pacing (fake clock)."""
import pytest

from runtime.emulators.faults import KINDS, FaultPlan, FaultSpec, extra, garble, parse_fault, truncate
from runtime.emulators.links import Pacer


def test_command_line_form():
    assert parse_fault("R:garble") == FaultSpec("R", "garble")
    f = parse_fault("DATA:frozen:count=0")
    assert (f.command, f.kind, f.count, f.device) == ("DATA", "frozen", 0, "sensor")
    f = parse_fault("m:Delay:s=0.5,after=2")
    assert (f.command, f.kind, f.delay_s, f.after, f.device) == ("M", "delay", 0.5, 2, "arm")
    assert str(parse_fault("M:delay:s=0.5")) == "M:delay:count=1,after=0,s=0.5"


@pytest.mark.parametrize("text", ["R", "R:", ":garble", "Q:garble", "R:melt", "R:garble:count",
                                  "R:garble:count=x", "R:garble:colour=3", "R:garble:count=-1",
                                  "R:garble:1:2"])
def test_bad_specs_are_value_errors(text):
    with pytest.raises(ValueError):
        parse_fault(text)


def test_plan_counts_after_and_forever():
    plan = FaultPlan(["R:noreply:after=1,count=2", "M:garble:count=0"])
    got = [plan.take("R") for _ in range(5)]
    assert [g is not None for g in got] == [False, True, True, False, False]
    assert all(plan.take("M") is not None for _ in range(10))
    assert plan.take("S") is None
    plan.clear()
    assert plan.take("M") is None


def test_first_matching_spec_wins_and_all_count_their_replies():
    plan = FaultPlan()
    a = plan.add("R:garble")
    b = plan.add("R:truncate")
    assert plan.take("R") is a
    assert plan.take("R") is b
    assert plan.take("R") is None
    assert (a.seen, b.seen) == (3, 3)


def test_content_faults_only_mean_something_on_data_replies():
    assert FaultSpec("R", "frozen").has_effect and FaultSpec("DATA", "frozen").has_effect
    assert FaultSpec("M", "overlimit").has_effect and not FaultSpec("DF", "overlimit").has_effect
    assert not FaultSpec("S", "frozen").has_effect
    assert all(FaultSpec("T", k).has_effect for k in KINDS if k not in ("frozen", "overlimit"))


def test_byte_damage():
    reply = b"     5,\r?"
    g = garble(reply)
    assert len(g) == len(reply) and g[4] == reply[4] ^ 0x80 and g[:4] + g[5:] == reply[:4] + reply[5:]
    assert garble(b"?") == b"\xbf" and garble(b"") == b""
    assert truncate(reply) == reply[:4] and truncate(b"?") == b""
    assert extra(b"?") == b"\xff\x00#?\xff\x00#"
    assert b"?" not in extra(b"")           # junk never looks like a prompt


class FakeClock:
    def __init__(self):
        self.t = 0.0
        self.slept = []

    def __call__(self):
        return self.t

    def sleep(self, dt):
        self.slept.append(dt)
        self.t += dt


def test_transmit_takes_ten_bits_per_byte():
    clock = FakeClock()
    pacer = Pacer(9600, True, clock=clock, sleep=clock.sleep)
    written = []
    pacer.transmit(b"x" * 43, written.append)
    assert b"".join(written) == b"x" * 43
    assert clock.t == pytest.approx(43 * 10 / 9600)
    # each chunk is written when its last byte would have left the UART
    assert len(written) > 10


def test_back_to_back_transmissions_queue_on_the_line():
    clock = FakeClock()
    pacer = Pacer(38400, True, clock=clock, sleep=clock.sleep)
    bt = 10 / 38400
    pacer.transmit(b"a" * 10, lambda b: None)
    clock.t = 0.0                  # the caller comes back at once: the line is still busy
    pacer.transmit(b"b" * 10, lambda b: None)
    assert clock.t == pytest.approx(20 * bt)


def test_receive_waits_for_the_bytes_to_arrive():
    clock = FakeClock()
    pacer = Pacer(1200, True, clock=clock, sleep=clock.sleep)
    pacer.receive(12)
    assert clock.t == pytest.approx(12 * 10 / 1200)


def test_no_timing_means_no_sleep():
    clock = FakeClock()
    pacer = Pacer(300, False, clock=clock, sleep=clock.sleep)
    out = []
    pacer.transmit(b"abc", out.append)
    pacer.receive(100)
    assert out == [b"abc"] and clock.slept == []
