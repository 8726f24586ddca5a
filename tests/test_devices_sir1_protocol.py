"""SIR-1 host protocol on literal bytes (no I/O)."""
import pytest

from runtime.devices import sir1_protocol as p
from runtime.devices.errors import LimitExceeded, ProtocolError


def test_host_commands_are_the_thesis_bytes():
    assert p.encode_host_mode() == b"\x1b\r\n"
    # the thesis's move() leaves zero fields empty and always sends six
    assert p.encode_move((10, 0, -5, 0, 0, 0)) == b"M 10,,-5,,,\r\n"
    assert p.encode_move((0,) * 6) == b"M ,,,,,\r\n"
    assert p.encode_move((1, 2, 3, 4, 5, 6), ports=(1, 0)) == b"M 1,2,3,4,5,6,1,0\r\n"
    assert p.encode_speed(7) == b"S 7,7,7,7,7,7\r\n"
    assert p.encode_speed((0, 1, 2, 3, 4, 5)) == b"S 0,1,2,3,4,5\r\n"
    assert p.encode_pause(15) == b"P 15\r\n"
    assert p.encode_home() == b"H\r\n"
    assert p.encode_teach() == b"T\r\n"
    assert p.encode_read() == b"R B,S,E,P,R,G\r\n"


@pytest.mark.parametrize("bad", [
    lambda: p.encode_move((1, 2, 3)),
    lambda: p.encode_move((40000, 0, 0, 0, 0, 0)),
    lambda: p.encode_move((1.5, 0, 0, 0, 0, 0)),
    lambda: p.encode_speed(8),
    lambda: p.encode_speed((1, 2)),
    lambda: p.encode_pause(-1),
    lambda: p.encode_pause(32768),
    lambda: p.encode_read("BQ"),
])
def test_host_side_rejects_what_the_controller_cannot_take(bad):
    with pytest.raises(ValueError):
        bad()


def test_read_reply_is_seven_characters_per_field():
    reply = p.encode_positions((0, 120, -910, 5, -280, 33))
    assert reply == b"     0,   120,  -910,     5,  -280,    33\r?"
    assert len(reply) == p.reply_length(6) == 43
    assert p.parse_positions(reply) == (0, 120, -910, 5, -280, 33)


def test_read_reply_after_a_stray_prompt_is_accepted():
    # thesis act_posit(): "if (ch == '?') ..." skips a prompt left over from MOVE
    reply = b"?" + p.encode_positions((1, 2, 3, 4, 5, 6))
    assert p.parse_positions(reply) == (1, 2, 3, 4, 5, 6)


@pytest.mark.parametrize("reply", [
    b"     0,   120,  -910,     5,  -280,    33\r",        # no prompt
    b"     0,   120,  -910,     5,  -280\r?",              # five fields
    b"     0,   1\xb20,  -910,     5,  -280,    33\r?",    # garbled digit
    b"     0;   120,  -910,     5,  -280,    33\r?",       # wrong separator
    b"    -0-,   120,  -910,     5,  -280,    33\r?",
    b"\xff\x00#     0,   120,  -910,     5,  -280,    33\r?",
])
def test_bad_read_replies_raise_protocol_error(reply):
    with pytest.raises(ProtocolError):
        p.parse_positions(reply)


def test_status_byte_names_the_working_motors():
    assert p.parse_status(b"??") == 0x3F          # all six arm motors: 0x3F is '?'
    st = p.MotorStatus(0x3F)
    assert st.arm_ok and st.working == ("B", "S", "E", "P", "R", "G")
    st = p.MotorStatus(0b1000_0101)
    assert st.working == ("B", "E", "Y") and not st.arm_ok
    for bad in (b"?", b"\x3f\xbf", b"???"):
        with pytest.raises(ProtocolError):
            p.parse_status(bad)


def test_acks_and_refusals():
    p.parse_ack(b"?")
    with pytest.raises(LimitExceeded) as e:
        p.parse_ack(b"E3\r\n?")
    assert e.value.value == "E" and "ELBOW" in str(e.value)
    with pytest.raises(ProtocolError):
        p.parse_ack(b"E0\r\n?")      # the controller could not parse what we sent
    for bad in (b"", b"\xbf", b"E9\r\n?", b"x?", b"E3?"):
        with pytest.raises(ProtocolError):
            p.parse_ack(bad)


def test_controller_parses_host_commands():
    assert p.parse_command(b"\x1b") == p.Command("ESC")
    assert p.parse_command(b"M 10,,-5,,,") == p.Command("M", (10, 0, -5, 0, 0, 0, None, None))
    assert p.parse_command(b"M 1,2,3,4,5,6,7,8").args == (1, 2, 3, 4, 5, 6, 7, 8)
    assert p.parse_command(b"M 3").args == (3, 0, 0, 0, 0, 0, None, None)
    assert p.parse_command(b"S 7,,3").args == (7, None, 3, None, None, None, None, None)
    assert p.parse_command(b"P 15") == p.Command("P", (15,))
    assert p.parse_command(b"H") == p.Command("H")
    assert p.parse_command(b"R B,S,E,P,R,G").args == ("B", "S", "E", "P", "R", "G")
    assert p.parse_command(b"R G,X") == p.Command("R", ("G", "X"))


@pytest.mark.parametrize("line", [b"", b"Q", b"M 1,2,3,4,5,6,7,8,9", b"M x", b"S 8", b"P -1",
                                  b"P 40000", b"H 1", b"R", b"R B,Q", b"\xff\x00#R B", b"\x1bM"])
def test_controller_rejects_bad_commands(line):
    with pytest.raises(ProtocolError):
        p.parse_command(line)


def test_host_and_controller_agree_on_every_command():
    for data in (p.encode_move((5, -3, 0, 0, 2, -1)), p.encode_speed((1, 2, 3, 4, 5, 6)),
                 p.encode_pause(3), p.encode_read("GB")):
        cmd = p.parse_command(data[:-2])
        assert cmd.key == chr(data[0])


def test_check_limits_names_the_first_joint_out():
    assert p.check_limits((0,) * 6) == 0
    assert p.check_limits((600, 1200, 1270, 630, 490, 9999)) == 0   # no gripper limit
    assert p.check_limits((601, 0, 0, 0, 0, 0)) == 1
    assert p.check_limits((0, 0, -811, 0, 500, 0)) == 3


def test_motion_model_keeps_the_finger_tip_under_460_mm_s():
    import math
    m = p.DEFAULT_MOTION
    for delta in [(100, 0, 0, 0, 0, 0), (100, 500, 300, 50, 20, 0), (1, 1, 1, 1, 1, 1)]:
        rates = m.rates(delta, (7,) * 6)
        tip = sum(rates[i] * math.radians(m.deg_per_step[i]) * m.lever_mm[i] for i in range(5) if delta[i])
        assert tip <= m.tip_speed_mm_s + 1e-6
    # one motor alone at the top level runs exactly at the tip limit
    r = m.rates((100, 0, 0, 0, 0, 0), (7,) * 6)[0]
    assert r * math.radians(0.24) * m.lever_mm[0] == pytest.approx(460.0)
    # slower levels take proportionally longer; zero moves take no time
    assert m.duration((100, 0, 0, 0, 0, 0), (0,) * 6) == pytest.approx(8 * m.duration((100, 0, 0, 0, 0, 0), (7,) * 6))
    assert m.duration((0,) * 6, (7,) * 6) == 0.0
