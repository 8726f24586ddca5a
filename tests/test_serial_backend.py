"""SerialBackend and SerialMatingIO against the emulated devices over ptys
(kinematic world: step counters and a load we choose; no MuJoCo)."""
import math
import time
from types import SimpleNamespace

import numpy as np
import pytest

from runtime import geometry as G
from runtime import plan as P
from runtime.cell import CellError, SafetyStop
from runtime.devices import backend as backend_mod
from runtime.devices import presenter_protocol as pp
from runtime.devices.backend import SerialBackend, cycle_time, presenter_beside
from runtime.devices.mating_io import SerialMatingIO
from runtime.emulators.cell import EmulatedCell
from runtime.emulators.world import KinematicWorld
from runtime.robots.sir1 import default_model

HOLE, PEG = "BLOCKS_SIDE4", "PEG3_SIDE1"
ROBOT = default_model()
OPEN = ROBOT.gripper_open_steps
T = 0.3          # driver timeouts here (byte timing is off)


def wrist5(t):
    """The SIR-1's hand pose (x, y, z, roll, pitch) of a 4×4 flange pose."""
    roll, pitch, _ = G.hand_roll_pitch(t[:3, :3])
    return (float(t[0, 3]), float(t[1, 3]), float(t[2, 3]), roll, pitch)


def hand(w5):
    """The 4×4 flange pose of a hand pose (x, y, z, roll, pitch): what the backend takes."""
    x, y, z, roll, pitch = w5
    return G.transform((x, y, z), G.rot_z(roll) @ G.rot_y(pitch))


def servo(b, w5):
    b.servo_flange(hand(w5))


def wrist_over_hole(cell, height_mm, offset=(0.0, 0.0)):
    """The wrist pose that holds PEG3's tip height_mm above BLOCKS_SIDE4."""
    tip = cell.side_in_base(HOLE) @ G.translate(offset[0], offset[1], height_mm) @ G.FLIP
    return wrist5(tip @ G.inverse(cell.T_P_W(PEG)))


def steps_at(w5, gripper=OPEN):
    return tuple(ROBOT.reach(*w5).steps) + (gripper,)


class PresentingWorld(KinematicWorld):
    """A kinematic world with a conveyor that always finds the part at one pose."""
    POSE = (10.0, 330.0, -227.5, 0.0, 0.0, 30.0)

    def __init__(self, *args, velocity=None, **kw):
        super().__init__(*args, **kw)
        self.stops: list[bool] = []           # what each REQ asked: stopped at the end or not
        self.velocity = velocity

    def present(self, obj, stop=False):
        self.stops.append(stop)
        if obj == "BLOCKS":
            raise ValueError("BLOCKS is not presented on the conveyor")
        if self.velocity is not None:         # a presenter that does not stop the belt
            return self.POSE + tuple(self.velocity) + (0.25,)
        return self.POSE


@pytest.fixture
def make(thesis_cell):
    made = []

    def build(world=None, faults=(), open_backend=True, model=None, **cell_kw):
        world = world if world is not None else KinematicWorld((0,) * 5 + (OPEN,))
        emu = EmulatedCell(world=world, byte_timing=False, noise_counts=0.5, faults=faults, **cell_kw).start()
        made.append([emu, None])
        if not open_backend:
            return emu, world, None
        b = SerialBackend(model or thesis_cell, emu.arm_url, emu.sensor_url, emu.presenter_url, timeout_s=T)
        made[-1][1] = b
        return emu, world, b

    yield build
    for emu, b in made:
        if b is not None:
            b.close()
        emu.close()
        assert emu.errors() == []


def counting(monkeypatch, obj, name):
    calls = []
    real = getattr(obj, name)

    def wrapped(*a, **kw):
        calls.append(a)
        return real(*a, **kw)
    monkeypatch.setattr(obj, name, wrapped)
    return calls


# ------------------------------------------------------------------ opening


def test_opening_leaves_the_devices_ready(make, thesis_cell):
    world = KinematicWorld((0,) * 6, wrench=(1.0, -2.0, 3.0, 0.01, 0.0, 0.0))
    emu, world, b = make(world)
    assert emu.sensor.link.baud == 38400 and b.fs.baud == 38400       # CR 1: the control loop's pace
    assert emu.sensor.streaming and emu.sensor.frame == [0, 0, 0]
    assert emu.sensor.bias == pytest.approx((1.0, -2.0, 3.0, 0.01, 0.0, 0.0))   # RB on the present load
    assert np.abs(b.wrench()[:3]).max() < 0.5                             # so it reads zero (+ noise)
    assert world.arm_steps()[5] == OPEN == b.steps()[5]                   # griper.exe 250
    assert b.cycle_s == pytest.approx(cycle_time(9600, 38400))
    assert wrist5(b.flange()) == pytest.approx(wrist5(np.asarray(ROBOT.fk(ROBOT.home_joints_deg).matrix)))
    assert b.time_s() >= 0.0


def test_a_controller_that_ignores_the_host_cannot_be_opened(make, thesis_cell):
    emu, _, _ = make(open_backend=False, arm_options={"host_mode": False})
    t0 = time.monotonic()
    with pytest.raises(CellError, match=r"SIR-1 does not answer \(ESC\).*host mode"):
        SerialBackend(thesis_cell, emu.arm_url, emu.sensor_url, timeout_s=T)
    assert time.monotonic() - t0 < 10 * T


def test_a_missing_sensor_is_named(make, thesis_cell, tmp_path):
    emu, _, _ = make(open_backend=False)
    with pytest.raises(CellError, match="FS6-120A the line is gone"):
        SerialBackend(thesis_cell, emu.arm_url, str(tmp_path / "no-such-tty"), timeout_s=T)


def test_refuses_what_the_simulator_refuses_and_the_fastening_verbs():
    # the simulator runs SCREW, PUSH_TWIST, FORCE_FIT and PEG_RETAIN on its contact models; the
    # serial cell has no way to turn the wrist under torque control or read a snap yet
    from runtime.verbs import fastening_kind
    assert {P.Twist, P.Screw, P.Flip} <= set(SerialBackend.NOT_EXECUTABLE)
    be = SerialBackend.__new__(SerialBackend)          # its refusals need no open line
    for why in ("press_fit", "retain", "seat", "hold", "press"):
        press = P.Press(line=1, direction=(0.0, 0.0, -1.0), distance_mm=1.0, force_n=1.0, speed_mm_s=1.0,
                        timeout_s=1.0, why=why)
        assert (be.unsupported(press) is not None) == bool(fastening_kind(press)), why
    assert "not executable on this backend yet" in be.unsupported(P.Screw(line=1, obj="BOLT", hole_side="H", turns=1.0,
                                                                          pitch_mm=1.0, torque_nm=1.0, push_force_n=1.0,
                                                                          timeout_s=1.0, depth_mm=1.0))


def test_a_twist_is_refused_with_why_the_roll_steps_cannot_carry_it():
    # the SIR-1's roll moves in 0.9° steps; PUSH_TWIST's torque-bounded final twist is a third of one a
    # cycle: the refusal says so (not a twist rounded to steps without its torque bound), its figures
    # those of the robot model and the verb
    import math

    from runtime.control.loop_rate import loop_rate
    from runtime.robots.sir1_robot import default_robot
    from runtime.verbs.push_twist import FINAL_DPS
    robot = default_robot()
    step = next(m.step_deg for m in robot.model.motors if m.letter == "R")
    k = robot.body.servo_stiffness_nm_rad.values[-1]
    why = SerialBackend.__new__(SerialBackend).unsupported(
        P.Twist(line=1, obj="CAP1", angle_deg=30.0, push_force_n=10.0, torque_limit_nm=0.5, timeout_s=1.0))
    assert "PUSH_TWIST's twist" in why
    paced = loop_rate(9600, 9600)["paced_hz"]                      # the thesis cell's lines
    assert f"whole {step:g}° motor steps" in why and f"{k:g} N·m/rad" in why
    assert f"{k * math.radians(step):.1f} N·m through the roll servo" in why
    assert f"{FINAL_DPS:g}°/s" in why and f"{FINAL_DPS / paced:.2f}° a cycle" in why and f"{paced:.1f} Hz" in why


# ------------------------------------------------------------------ motion


def test_free_motion_goes_in_segments_with_a_reading_after_each(make, thesis_cell, monkeypatch):
    a, b5 = wrist_over_hole(thesis_cell, 40.0), wrist_over_hole(thesis_cell, 10.0, offset=(12.0, 0.0))
    emu, world, b = make(KinematicWorld(steps_at(a)))
    reads = counting(monkeypatch, b.fs, "read_wrench")
    b.move_flange(hand(b5), 100.0, 100.0)
    goal = ROBOT.reach(*b5).steps
    assert b.steps()[:5] == goal == world.arm_steps()[:5]
    assert wrist5(b.flange()) == pytest.approx(wrist5(np.asarray(ROBOT.fk(ROBOT.steps_to_joints(goal)).matrix)))
    # every MOVE carries the gripper at most max_unsensed_mm (plus a step's rounding) ...
    pos, grip = np.array(steps_at(a)[:5]), np.array([0.0, 0.0, backend_mod.GRIP_POINT_MM, 1.0])
    travel = []
    for d in world.moves:
        nxt = pos + np.array(d[:5])
        p0, p1 = (np.asarray(ROBOT.fk(ROBOT.steps_to_joints(s)).matrix) @ grip for s in (pos, nxt))
        travel.append(float(np.linalg.norm(p1 - p0)))
        pos = nxt
    assert len(world.moves) >= 10 and max(travel) <= b.max_unsensed_mm + 0.6
    # ... and the sensor is read after each one
    assert len(reads) >= len(world.moves)


def test_a_collision_stops_free_motion_within_the_unsensed_bound(make, thesis_cell):
    a, b5 = wrist_over_hole(thesis_cell, 30.0), wrist_over_hole(thesis_cell, -10.0)

    def load(t, steps):          # the peg meets something 20 mm lower, 10 mm above the hole
        z = ROBOT.fk(ROBOT.steps_to_joints(steps[:5])).xyz_mm[2]
        return (0.0, 0.0, -150.0 if z < a[2] - 20.0 else 0.0, 0.0, 0.0, 0.0)

    emu, world, b = make(KinematicWorld(steps_at(a), wrench=load))
    with pytest.raises(SafetyStop) as stop:
        b.move_flange(hand(b5), 100.0, 100.0)
    assert stop.value.kind == "collision"
    z = wrist5(b.flange())[2]
    assert a[2] - 20.0 - 2 * b.max_unsensed_mm - 0.5 <= z < a[2] - 20.0      # stopped within two segments
    assert world.arm_steps()[:5] == b.steps()[:5]


def test_unreachable_targets_are_refused_before_anything_is_sent(make):
    emu, world, b = make()
    for call in (lambda: b.move_flange(hand((900.0, 0.0, 0.0, 0.0, 180.0)), 100.0, 100.0),
                 lambda: servo(b, (900.0, 0.0, 0.0, 0.0, 180.0))):
        with pytest.raises(SafetyStop) as stop:
            call()
        assert stop.value.kind == "joint_limit"
    assert world.moves == []


def test_a_servo_cycle_is_one_small_move_and_one_reading(make, thesis_cell, monkeypatch):
    a = wrist_over_hole(thesis_cell, 5.0)
    emu, world, b = make(KinematicWorld(steps_at(a)))
    reads = counting(monkeypatch, b.fs, "read_wrench")
    servo(b, a)                                      # the same steps: nothing is sent
    assert world.moves == [] and len(reads) == 1
    lower = (a[0], a[1], a[2] - 0.5, a[3], a[4])
    servo(b, lower)
    assert len(world.moves) == 1 and len(reads) == 2
    assert b.steps()[:5] == ROBOT.reach(*lower).steps and abs(wrist5(b.flange())[2] - (a[2] - 0.5)) < 0.2
    b.wrench()                                            # this cycle's reading ...
    assert len(reads) == 2
    b.wrench()                                            # ... once; then a new one
    assert len(reads) == 3


def test_an_arm_moved_behind_our_back_stops_the_next_motion(make, thesis_cell):
    a = wrist_over_hole(thesis_cell, 20.0)
    emu, world, b = make(KinematicWorld(steps_at(a)))
    world.command_move((3, 0, 0, 0, 0, 0), (7,) * 6)
    time.sleep(0.1)
    with pytest.raises(CellError, match="not at the commanded"):
        b.move_flange(hand(wrist_over_hole(thesis_cell, 10.0)), 100.0, 100.0)
    assert len(world.moves) == 1


def test_grasp_tells_objfail_by_the_fully_closed_gripper(make):
    emu, world, b = make()
    assert b.grasp("PEG3") is False                       # nothing between the fingers
    assert world.arm_steps()[5] == 0 == b.steps()[5]
    b.release()
    assert world.arm_steps()[5] == OPEN


# ------------------------------------------------------------------ faults


def test_a_vanished_arm_ends_the_task_at_once_and_stays_failed(make, thesis_cell):
    a = wrist_over_hole(thesis_cell, 30.0)
    emu, world, b = make(KinematicWorld(steps_at(a)), faults=["M:disconnect:after=2"])
    with pytest.raises(CellError, match="SIR-1 the line is gone|SIR-1 does not answer"):
        b.move_flange(hand(wrist_over_hole(thesis_cell, 0.0)), 100.0, 100.0)
    t0 = time.monotonic()
    with pytest.raises(CellError, match="not used again"):
        servo(b, wrist_over_hole(thesis_cell, 25.0))
    assert time.monotonic() - t0 < 0.1


@pytest.mark.parametrize("fault,kind,text", [
    ("DATA:overlimit", "force_limit", "beyond its range"),
    ("DATA:garble:count=0", "stale_sensor", "FS6-120A answers garbage"),
    ("DATA:noreply:count=0", "stale_sensor", "FS6-120A does not answer"),
    ("DATA:disconnect", "device", "FS6-120A the line is gone"),
])
def test_sensor_faults_are_safety_stops(make, thesis_cell, fault, kind, text):
    a = wrist_over_hole(thesis_cell, 5.0)
    emu, world, b = make(KinematicWorld(steps_at(a)))
    emu.faults.add(fault)
    t0 = time.monotonic()
    with pytest.raises(SafetyStop) as stop:
        for _ in range(20):
            servo(b, a)
            b.wrench()
    assert stop.value.kind == kind and text in str(stop.value)
    assert time.monotonic() - t0 < 30 * T


def test_a_frozen_sensor_stops_a_moving_arm(make, thesis_cell):
    a = wrist_over_hole(thesis_cell, 5.0)
    emu, world, b = make(KinematicWorld(steps_at(a)), faults=["DATA:frozen:count=0"])
    with pytest.raises(SafetyStop) as stop:
        for i in range(40):
            servo(b, (a[0], a[1], a[2] - 0.3 * (i % 2), a[3], a[4]))
    assert stop.value.kind == "stale_sensor" and "frozen" in str(stop.value)


# ------------------------------------------------------------------ REQ/GNT


def test_without_a_presenter_the_nominal_pose_is_granted(make, thesis_cell):
    emu, world, b = make()
    assert b.presenter is None
    assert np.allclose(b.request("PEG3"), thesis_cell.object_in_base("PEG3"))


def test_req_gnt_over_the_presenter_line(make):
    emu, world, b = make(PresentingWorld((0,) * 5 + (OPEN,)))
    assert b.presenter_url == emu.presenter_url
    x, y, z, roll, pitch, yaw = PresentingWorld.POSE
    assert np.allclose(b.request("PEG3"), G.transform((x, y, z), G.rpy_matrix(roll, pitch, yaw)))
    assert emu.presenter.requests == ["PEG3"]
    with pytest.raises(CellError, match="cannot present BLOCKS: presenter refused: BLOCKS is not presented"):
        b.request("BLOCKS")


def test_a_tracking_cell_over_serial_asks_for_stopped_parts_and_says_so(make, thesis_cell):
    # thesis.toml's belt moves ([conveyor] mode = "track"); the SIR-1 over serial cannot track
    assert thesis_cell.conveyor.moving
    emu, world, b = make(PresentingWorld((0,) * 5 + (OPEN,)))
    assert any("cannot track" in w and "stopped at the end" in w for w in b.warnings)
    b.request("PEG3")
    assert world.stops == [True]


def test_a_stop_at_end_cell_over_serial_asks_plainly_without_a_warning(make, thesis_cell):
    import dataclasses
    cell = dataclasses.replace(thesis_cell, conveyor=dataclasses.replace(thesis_cell.conveyor, mode="stop_at_end"))
    emu, world, b = make(PresentingWorld((0,) * 5 + (OPEN,)), model=cell)
    assert b.warnings == []
    b.request("PEG3")
    assert world.stops == [False]


def test_a_part_granted_moving_is_refused_over_serial(make):
    emu, world, b = make(PresentingWorld((0,) * 5 + (OPEN,), velocity=(0.0, -30.0, 0.0)))
    with pytest.raises(CellError, match="moving at 30.0 mm/s.*cannot track"):
        b.request("PEG3")


def test_a_world_without_conveyor_refuses_and_garbage_is_named(make):
    emu, world, b = make(presenter=True)
    with pytest.raises(CellError, match="no conveyor"):
        b.request("PEG3")
    emu.faults.add("REQ:garble")
    with pytest.raises(CellError, match="presenter answers garbage"):
        b.request("PEG3")


def test_the_presenter_link_beside_an_emulated_arm(tmp_path):
    (tmp_path / "sir1").touch()
    assert presenter_beside(str(tmp_path / "sir1")) is None
    (tmp_path / "present").touch()
    assert presenter_beside(str(tmp_path / "sir1")) == str(tmp_path / "present")
    assert presenter_beside("/dev/ttyS0") is None and presenter_beside("socket://127.0.0.1:1") is None


def test_presenter_protocol_round_trip():
    assert pp.encode_request("PEG3") == b"REQ PEG3\r\n"
    assert pp.parse_request(b"REQ PEG3") == "PEG3"
    pose = (1.5, -330.25, -227.5, 0.0, -0.0, 179.999)
    assert pp.parse_grant(pp.encode_grant(pose)) == pytest.approx(pose)
    assert pp.encode_grant(pose).startswith(b"GNT 1.500 -330.250 -227.500 0.000 0.000 179.999")
    with pytest.raises(pp.Refusal, match="refused: not here"):
        pp.parse_grant(pp.encode_refusal("not here"))
    for bad in (b"GNT 1 2 3\r\n", b"GNT 1.0 2.0 3.0 4.0 5.0\r\n", b"\xffGNT\r\n", b"OK\r\n"):
        with pytest.raises(pp.ProtocolError):
            pp.parse_grant(bad)
    for bad in (b"REQ", b"REQ A B", b"GET PEG3", b"REQ PE-G3", b"REQ PEG3 STOP STOP", b"REQ PEG3 stop"):
        with pytest.raises(pp.ProtocolError):
            pp.parse_request(bad)
    with pytest.raises(ValueError):
        pp.encode_request("PEG 3")


def test_presenter_protocol_of_the_moving_belt():
    # a host that cannot track asks for the part stopped at the end
    assert pp.encode_request("PEG3", stop=True) == b"REQ PEG3 STOP\r\n"
    assert pp.parse_request_mode(b"REQ PEG3 STOP") == ("PEG3", True)
    assert pp.parse_request_mode(b"REQ PEG3") == ("PEG3", False)
    # GNT of a moving part: pose, velocity (mm/s) and the location's age (s)
    pose, v = (1.5, 580.0, -227.5, 0.0, 0.0, -90.0), (0.0, -30.0, 0.0)
    line = pp.encode_grant(pose, v, 0.5)
    assert line == b"GNT 1.500 580.000 -227.500 0.000 0.000 -90.000 0.000 -30.000 0.000 0.500\r\n"
    assert pp.parse_grant(line) == pytest.approx(pose + v + (0.5,))
    assert len(line) <= pp.MAX_REPLY
    for bad in (b"GNT 1.0 2.0 3.0 4.0 5.0 6.0 7.0\r\n",                    # a velocity without the rest
                b"GNT 1.0 2.0 3.0 4.0 5.0 6.0 7.0 8.0 9.0\r\n",            # no age
                b"GNT 1.0 2.0 3.0 4.0 5.0 6.0 7.0 8.0 9.0 1.0 2.0\r\n"):   # one field too many
        with pytest.raises(pp.ProtocolError):
            pp.parse_grant(bad)
    with pytest.raises(ValueError):
        pp.encode_grant(pose, v, -0.1)                  # an age is never negative
    with pytest.raises(ValueError):
        pp.encode_grant(pose, (1.0, 2.0), 0.1)


# ------------------------------------------------------------------ mating


@pytest.fixture
def mating(make, thesis_cell):
    w5 = wrist_over_hole(thesis_cell, 3.0)
    world = KinematicWorld(steps_at(w5))
    emu, world, b = make(world)
    return emu, world, b, SerialMatingIO(b, PEG, HOLE)


def test_mating_wrench_is_the_push_on_the_hole_in_h_about_the_tip(mating, thesis_cell):
    emu, world, b, io = mating
    tip_s = io.tip_in_sensor_mm() / 1000.0
    f_h = np.array([1.5, -2.0, -10.0])                 # a push down with a sideways rub, in {H}
    r_hs = thesis_cell.T_H_S(HOLE)[:3, :3]
    f_s = r_hs @ f_h
    for point_h, m_expect in (((0.0, 0.0, 0.0), np.zeros(3)),             # at the tip: no moment
                              ((5.0, 0.0, 0.0), np.cross([0.005, 0, 0], f_h))):   # 5 mm along +x of {H}
        p_s = tip_s + r_hs @ np.array(point_h) / 1000.0
        world.set_wrench(tuple(f_s) + tuple(np.cross(p_s, f_s)))        # the load about {S}'s origin
        for _ in range(3):
            io.move(0, 0, 0)                            # cycles: the stream catches up
        w = io.wrench()
        assert w[:3] == pytest.approx(f_h, abs=0.25)
        assert w[3:] == pytest.approx(m_expect, abs=0.01)
    assert w[2] < 0                                     # pressing down reads Fz < 0


def test_cf_z_follows_the_tip_into_the_hole(mating):
    emu, world, b, io = mating
    z0, d0 = io.tip_in_sensor_mm()[2], io.depth_mm()
    assert emu.sensor.frame == [0, 0, round(z0)]
    for _ in range(10):
        io.move(0, 0, -0.3)
    assert io.depth_mm() == pytest.approx(d0 + 3.0, abs=0.25)
    assert emu.sensor.frame[2] == round(io.tip_in_sensor_mm()[2]) == pytest.approx(z0 - 3.0, abs=1.01)


def test_mating_moves_follow_the_hole_axes_in_whole_steps(mating):
    emu, world, b, io = mating
    d0, start = io.depth_mm(), io.tip_in_hole()
    for _ in range(20):
        io.move(0.05, 0.0, -0.1)
    assert world.arm_steps() == b.steps()
    assert io.depth_mm() - d0 == pytest.approx(2.0, abs=0.25)
    assert io.tip_in_hole()[0, 3] - start[0, 3] == pytest.approx(1.0, abs=0.25)
    for _ in range(10):
        io.move(0, 0, 0, dry_deg=0.2)                  # +y turns the peg axis from +z towards +x
    axis = -io.tip_in_hole()[:3, 2]
    assert math.degrees(math.atan2(axis[0], axis[2])) == pytest.approx(2.0, abs=0.2)


def test_the_nearest_pose_is_simmatingio_s(mating, thesis_cell):
    from runtime.sim.mating_io import SimMatingIO
    emu, world, b, io = mating
    q = b.joints_deg()
    fake = SimpleNamespace(cell=thesis_cell, robot=thesis_cell.robot, sir1=ROBOT, sensor=SimpleNamespace(rate_hz=240.0, change_frame=lambda p: None),
                           _end_side=lambda s: s, joint_targets_deg=lambda: q, arm_joints_deg=lambda: q,
                           time=0.0, step_count=0)
    sim_io = SimMatingIO(fake, PEG, HOLE)
    rng = np.random.default_rng(5)
    for _ in range(20):
        t = io.target @ G.transform(rng.normal(0, 2.0, 3), G.rot_x(rng.normal(0, 2)) @ G.rot_y(rng.normal(0, 2)))
        assert io.joints_for(t) == pytest.approx(sim_io.joints_for(t), abs=1e-9)
        assert io.unreachable_deg == pytest.approx(sim_io.unreachable_deg, abs=1e-9)


# ------------------------------------------------------------------ limits and deadlines


def test_free_motion_stops_at_the_cells_torque_limit(make, thesis_cell):
    # 5 N at 0.5 m from the sensor's axis: 2.5 N·m, beyond the cell's 2 N·m but not the sensor's 4
    a, b5 = wrist_over_hole(thesis_cell, 40.0), wrist_over_hole(thesis_cell, 10.0, offset=(12.0, 0.0))
    emu, world, b = make(KinematicWorld(steps_at(a)))
    world.set_wrench((0.0, 0.0, -5.0, 0.0, 2.5, 0.0))
    with pytest.raises(SafetyStop) as stop:
        b.move_flange(hand(b5), 100.0, 100.0)
    assert stop.value.kind == "torque_limit" and "limit 2 N·m" in stop.value.detail
    assert len(world.moves) <= 1                                   # stopped after its first MOVE


def test_guarded_cycles_stop_at_the_cells_torque_limit(make, thesis_cell):
    a = wrist_over_hole(thesis_cell, 10.0)
    emu, world, b = make(KinematicWorld(steps_at(a)))
    servo(b, wrist_over_hole(thesis_cell, 9.9))
    world.set_wrench((0.0, 0.0, -5.0, 2.1, 0.0, 0.0))
    with pytest.raises(SafetyStop) as stop:
        for k in range(5):                          # the stream's next record carries the new load
            servo(b, wrist_over_hole(thesis_cell, 9.8 - 0.1 * k))
    assert stop.value.kind == "torque_limit"


def test_free_motion_has_a_deadline_when_every_move_reply_is_lost(make, thesis_cell):
    """M:truncate:count=0: each MOVE waits out its reply and is confirmed by READ; before, a free
    motion of a few hundred MOVEs took minutes. Now it ends at its bound from the distance and
    the assumed worst-case speed of its SPEED level, with its kind, the arm held after a MOVE."""
    a, far = wrist_over_hole(thesis_cell, 40.0), wrist_over_hole(thesis_cell, 60.0, offset=(-20.0, 10.0))
    emu, world, _ = make(KinematicWorld(steps_at(a)), faults=["M:truncate:count=0"], open_backend=False)
    T = 1.0                     # the driver's default reply timeout: what a lost '?' costs
    b = SerialBackend(thesis_cell, emu.arm_url, emu.sensor_url, emu.presenter_url, timeout_s=T)
    goal = np.array(ROBOT.reach(*far).steps)
    start = np.array(b.steps()[:5])
    path = b.path_mm(start, goal)
    n = math.ceil(path / b.max_unsensed_mm)
    level = b.level_for(goal - start, path, 100.0)
    bound = b.free_motion_bound_s(goal - start, path, 100.0, level, n)
    t0 = time.monotonic()
    with pytest.raises(SafetyStop) as stop:
        b.move_flange(hand(far), 100.0, 100.0)
    took = time.monotonic() - t0
    assert stop.value.kind == "timeout" and "bound" in stop.value.detail
    assert bound <= took < bound + 3 * T + 1.0          # past the bound by at most one MOVE's wait
    assert b.steps()[:5] == world.arm_steps()[:5] != tuple(goal)     # held at a confirmed MOVE's end
    b.close()


def test_the_bound_is_never_below_the_motion_models_own_duration(make, thesis_cell):
    from runtime.devices.sir1_model import worst_duration_s
    emu, world, b = make()
    rng = np.random.default_rng(3)
    for _ in range(200):
        delta = tuple(int(v) for v in rng.integers(-400, 400, 5)) + (0,)
        for level in range(8):
            assert worst_duration_s(delta, level) >= 2.0 * b.arm.motion.duration(delta, (level,) * 6) - 1e-9
