"""FS6-120A protocol on literal bytes (no I/O)."""
import pytest

from runtime.devices import astek_protocol as p
from runtime.devices.errors import ProtocolError


def test_host_commands():
    assert p.encode_command("BANNER") == b"\r\n"
    assert p.encode_command("EO", 1, 1) == b"EO 1 1\r\n"
    assert p.encode_command("RB") == b"RB\r\n"
    assert p.encode_command("CF", 3, 120) == b"CF 3 120\r\n"
    assert p.encode_command("CL", 3, 200.0) == b"CL 3 200\r\n"
    assert p.encode_command("CL", 4, 2.5) == b"CL 4 2.5\r\n"
    assert p.encode_command("CR", 1) == b"CR 1\r\n"
    with pytest.raises(ValueError):
        p.encode_command("CF", 3)
    with pytest.raises(ValueError):
        p.encode_command("ZZ")


def test_record_format_is_45_bytes_of_fixed_columns():
    counts = p.quantize((-1.23, 0.0, 12.34, 0.0101, -0.0041, 0.0))
    assert counts == (-12, 0, 123, 5, -2, 0)
    rec = p.encode_record(counts, over_limit=False)
    #             flag  Fx     Fy     Fz     Mx     My     Mz
    assert rec == b" " b"   -1.2" b"    0.0" b"   12.3" b"  0.010" b" -0.004" b"  0.000" b"\r\n"
    assert len(rec) == p.RECORD_LENGTH == 45
    r = p.parse_record(rec[:-2])
    assert r.wrench == p.Wrench(-1.2, 0.0, 12.3, 0.01, -0.004, 0.0)
    assert not r.over_limit and r.raw == rec[:-2]


def test_full_scale_saturates_and_flags():
    counts = p.quantize((500.0, -500.0, 0, 9.0, 0, 0))
    assert counts[:2] == (2047, -2047) and counts[3] == 2047
    rec = p.encode_record(counts, over_limit=True)
    assert rec.startswith(b"*  204.7 -204.7")
    r = p.parse_record(rec[:-2])
    assert r.over_limit and r.wrench.fx == 204.7 and r.wrench.mx == 4.094


@pytest.mark.parametrize("line", [
    b"   -1.2    0.0   12.3  0.010 -0.004  0.000",          # no flag
    b"#   -1.2    0.0   12.3  0.010 -0.004  0.000",
    b"    -1.2    0.0   12.3  0.010 -0.004  0.00",
    b"    -1.2    0.0   12.3  0.010 -0.\xb04  0.000",
    b"    -1.2    0.0   12.3  0.010 -0.004 0.0000",         # moment with 4 decimals
    b"    -1.2    0.0  12.30  0.010 -0.004  0.000",         # force with 2 decimals
    b"\xff\x00#    -1.2    0.0   12.3  0.010 -0.004  0.000",
])
def test_bad_records_raise(line):
    with pytest.raises(ProtocolError):
        p.parse_record(line)


def test_replies_end_with_the_prompt():
    assert p.split_reply(b"?") == []
    p.expect_ack(b"?")
    assert p.split_reply(b"      0      0    120\r\n?") == [b"      0      0    120"]
    with pytest.raises(ProtocolError, match="ERR"):
        p.split_reply(b"ERR\r\n?")
    for bad in (b"", b"      0\r\n", b"      0?", b"\xbf"):
        with pytest.raises(ProtocolError):
            p.split_reply(bad)
    with pytest.raises(ProtocolError):
        p.expect_ack(b"      0\r\n?")


def test_displays_round_trip():
    assert p.parse_frame(p.encode_reply(p.encode_ints(0, 0, 120))) == (0, 0, 120)
    assert p.encode_reply(p.encode_ints(0, 0, 120)) == b"      0      0    120\r\n?"
    lim = p.encode_reply(p.encode_six(p.DEFAULT_LIMITS))
    assert lim == b"  200.0  200.0  200.0  4.000  4.000  4.000\r\n?"
    assert p.parse_limits(lim) == p.Wrench(200.0, 200.0, 200.0, 4.0, 4.0, 4.0)
    assert p.parse_passband(b"      3     60\r\n?") == (3, 60)
    assert p.parse_threshold(b"   2048\r\n?") == 2048
    assert p.parse_rate(b"      3   9600\r\n?") == (3, 9600)
    with pytest.raises(ProtocolError):
        p.parse_passband(b"      3     61\r\n?")      # not the table's value
    with pytest.raises(ProtocolError):
        p.parse_rate(b"      9   9600\r\n?")
    with pytest.raises(ProtocolError):
        p.parse_threshold(b"   5000\r\n?")
    with pytest.raises(ProtocolError):
        p.parse_frame(b"      0      0\r\n?")


def test_banner_contains_what_open_com_link_waits_for():
    reply = p.encode_reply(p.BANNER)
    # Appendix F open_com_link(): wait for '1', then '2', then '0', then 'A'
    i = 0
    for ch in b"120A":
        i = reply.index(bytes([ch]), i) + 1
    assert i <= len(reply)
    assert p.parse_banner(reply) == "ASTEK FS6-120A-100"
    with pytest.raises(ProtocolError):
        p.parse_banner(b"HELLO\r\n?")


def test_sensor_parses_commands():
    assert p.parse_command(b"") == p.Command("BANNER")
    assert p.parse_command(b"EO 1 1") == p.Command("EO", (1, 1))
    assert p.parse_command(b"CL 4 2.5") == p.Command("CL", (4, 2.5))
    assert p.parse_command(b"CF 3 500").args == (3, 500)
    assert p.parse_command(b"  DR ") == p.Command("DR")


@pytest.mark.parametrize("line", [b"XX", b"EO 1", b"EO 5 1", b"CF 4 10", b"CF 1 501", b"CF 1 1.5",
                                  b"CL 7 1", b"CL 1 0", b"CL 4 5", b"CP 6", b"CT 4096", b"CR 9",
                                  b"RB 1", b"\xffRB"])
def test_sensor_rejects_bad_commands(line):
    with pytest.raises(ProtocolError):
        p.parse_command(line)


def test_frame_shift_is_the_rigid_body_rule():
    # 10 N along x applied at the origin: about a point 100 mm up z the moment is
    # M_p = M_o - p x F = -(0, 0.1, 0) ... p x F = (0,0,0.1) x (10,0,0) = (0, 1, 0)
    w = p.shift_wrench((10.0, 0, 0, 0, 0, 0), (0, 0, 100))
    assert w[:3] == (10.0, 0, 0)
    assert w[3:] == pytest.approx((0.0, -1.0, 0.0))
    # a pure force along the offset makes no moment
    assert p.shift_wrench((0, 0, 5.0, 0, 0, 0), (0, 0, 300))[3:] == pytest.approx((0, 0, 0))
    # 5 N down z seen 200 mm along x: p x F = (0.2,0,0) x (0,0,-5) = (0, 1, 0) -> My = -1
    assert p.shift_wrench((0, 0, -5.0, 0, 0, 0), (200, 0, 0))[3:] == pytest.approx((0, -1.0, 0))


def test_over_limits():
    assert not p.over_limits((2000, 0, 0, 2000, 0, 0), p.DEFAULT_LIMITS)
    assert p.over_limits((2001, 0, 0, 0, 0, 0), p.DEFAULT_LIMITS)
    assert p.over_limits((0, 0, 0, 0, 0, -2001), p.DEFAULT_LIMITS)
    assert not p.over_limits((2047,) * 6, p.INHIBITED_LIMITS)
