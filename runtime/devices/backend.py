"""The serial cell behind the executor's CellBackend interface (runtime/cell.py): the
SIR-1 on one line, the FS6-120A on another, and optionally the object
presentation system of §6 on a third (runtime.devices.presenter).

    cell = SerialBackend(model, arm_url="/dev/ttyS0", sensor_url="/dev/ttyS1")

It behaves as runtime.sim.backend.SimBackend does, over the lines:

* Opening: the SIR-1 in host mode (ESC; every motor must report working),
  its position read; the FS6-120A's banner (looked for at every line speed,
  an earlier run may have switched it), then CR to `sensor_baud` (38400 by
  default, the fastest the sensor has: the control loop is paced by its
  records), RF, RB, and its ASCII output (EO 1 1) streaming; the gripper
  opened to the robot model's open count (Appendix G's `griper.exe 250`).
* Time is a monotonic wall clock from the opening.
* The arm is commanded in whole motor steps. The backend keeps the absolute
  steps it has commanded (confirmed by the controller's '?') and sends
  relative MOVEs from them, without a READ before each (the driver's
  move_steps(start=...)); the position is read back and compared at the
  start of every free motion and of every mating, so a lost step or a moved
  arm stops the task instead of being driven on. flange() is the commanded
  steps through FK.
* Every joint target is checked with the robot model (IK, joint ranges, step
  limits) before it is sent: SafetyStop("joint_limit"), as the simulator.
* A flange pose is taken as the SIR-1's hand pose (x, y, z, roll, pitch); a
  pose with a turn about the hand's own x axis, which five joints cannot
  make, is not sent (SafetyStop("joint_limit")).
* move_flange: the SIR-1 has no stop command and answers '?' only when a
  MOVE is done, so a free motion is split into MOVEs of at most
  `max_unsensed_mm` (3 mm) of gripper travel along the joint-interpolated
  path, and the sensor is read after each: |F| beyond force_limit_n stops
  the motion with SafetyStop("collision"). The travel the host cannot see is
  therefore bounded by one segment plus what the arm covers during the
  newest record's age (at most two record times: 2 x 45 bytes at the
  sensor's baud, 23 ms at 38400 = 2.3 mm at 100 mm/s). The controller's
  speed level is chosen so the segment is not faster than asked (and below
  the slowest level the MOVEs are spaced out).
* servo_flange (one control cycle): one small relative MOVE (whole steps, the
  fine-motion resolution of §5.3.2; nothing is sent when the target rounds
  to the same steps) and one sensor reading, the newest record the stream
  has completed. Cycles are paced to `cycle_s`, what the two lines allow
  (see cycle_time()), so the speeds the planner asks for hold.
* wrench(): this cycle's reading in {S} axes after RB; over-range ->
  SafetyStop("force_limit"), a frozen, silent or garbled sensor ->
  SafetyStop("stale_sensor"), a vanished line -> SafetyStop("device").
* grasp: the gripper is closed to 0 and its count read back. Fully closed
  (within GRIP_EMPTY_STEPS of 0) means nothing was between the fingers:
  OBJFAIL. release opens it again. (The emulated sim world stalls the
  fingers on the part: runtime.emulators.sim_world.)
* request: REQ(OBJNAME) -> GNT(POSOBJ) over the presenter line. Without
  one (`presenter_url` None and no `present` link beside an emulator's
  `sir1` link), the cell model's nominal pose: the operator puts the part
  where the model says, as on the thesis's cell.
* dwell sleeps, carry_away does nothing (the real conveyor takes the part).

A device that does not answer, answers garbage or disappears ends the task
with CellError / SafetyStop naming the device and what it did; the line is
then marked failed and every later call on it fails at once, so a run ends
within the drivers' deadlines (a few seconds), never hangs.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np

from runtime import geometry as G
from runtime import plan as P
from runtime.cell import Backend, CellError, Limits, SafetyStop
from runtime.interrupts import uninterrupted
from runtime.conveyor import CANNOT_TRACK_SERIAL, presentation_bound_s
from runtime.robots.sir1 import Unreachable

from . import astek_protocol as ap
from . import sir1_protocol as sp
from .astek import AstekDriver
from .errors import DeviceDisconnected, DeviceError, DeviceTimeout, LimitExceeded, ProtocolError, StaleData
from .mating_io import SerialMatingIO
from .presenter import PresenterDriver
from .presenter_protocol import Refusal
from .sir1 import Sir1Driver
from .sir1_model import worst_duration_s

_INTERFERENCE = ("press_fit", "retain", "seat")

SERVO_LEVEL = 7              # fine moves of a few steps: as fast as the motors go
MAX_UNSENSED_MM = 3.0        # gripper travel per free-motion MOVE, between two readings
SETTLE_S = 0.1               # readings after a free motion, while the arm settles (as SimBackend)
HAND_X_TURN_DEG = 0.01       # a pose's turn about the hand's x axis taken as float noise (five joints make none)
GRIP_EMPTY_STEPS = 2         # a gripper this near fully closed holds nothing
GRIP_POINT_MM = 100.0        # a held part's far end from the wrist, for the travel of a turn
SERVO_MOVE_BYTES = 15        # a typical servo MOVE, "M 1,-3,2,1,,\r\n", and its '?'
SERVO_MOTION_S = 0.005       # the few steps it drives
CYCLE_MARGIN = 1.15          # drivers' and OS overheads on top of the line times
# A free motion's time per MOVE besides the motion (the MOVE and '?', a sensor record): measured
# ~0.12 s on a loaded 2-core machine (the demo over serial to the sim world); allowed ~0.29 s.
MOVE_ALLOWANCE_CYCLES = 8
MOVE_ALLOWANCE_S = 0.1
PRESENT_LINK, ARM_LINK = "present", "sir1"


def cycle_time(arm_baud: int, sensor_baud: int) -> float:
    """The control period the two lines allow: a servo MOVE on the arm's line
    overlaps the records streaming on the sensor's, so a cycle is the longer
    of the two (bytes x 10 / baud), plus the motion and a margin."""
    record = ap.RECORD_LENGTH * 10 / sensor_baud
    move = SERVO_MOVE_BYTES * 10 / arm_baud + SERVO_MOTION_S
    return max(record, move, 1.0 / ap.MAX_DATA_RATE_HZ) * CYCLE_MARGIN


def presenter_beside(arm_url: str) -> str | None:
    """`tal emulate --link-dir DIR` keeps DIR/sir1, DIR/fs6 and DIR/present:
    the presenter line beside an arm link named sir1, if there is one."""
    if os.path.basename(arm_url) != ARM_LINK or "://" in arm_url:
        return None
    path = os.path.join(os.path.dirname(arm_url), PRESENT_LINK)
    return path if os.path.exists(path) else None


def _serial_robot(model):
    """The cell's robot, if the serial protocol drives it: only the SIR-1 speaks it
    (and only the FS6-120A the sensor's); CellError otherwise."""
    from runtime.robots.sir1_robot import sir1_model_of
    sir1 = sir1_model_of(model.robot)
    if sir1 is None:
        raise CellError(f"the serial backend has no driver for the cell's robot, the {model.robot.name} "
                        f"(kind {model.robot_kind!r}): only the SIR-1 speaks its serial protocol")
    if model.sensor.kind != "fs6-120a":
        raise CellError(f"the serial backend has no driver for the cell's sensor (kind {model.sensor.kind!r}): "
                        "it speaks the FS6-120A's protocol only")
    return sir1


class SerialBackend(Backend):
    name = "serial"
    # What this backend does not do (yet): the simulator's refusals, and the fastening verbs (SCREW, PUSH_TWIST,
    # FORCE_FIT, PEG_RETAIN, the press fits in refusal()), which the simulator runs on its contact models
    # (runtime/sim/contacts/mount.py).
    NOT_EXECUTABLE = {
        # (tests/test_serial_backend.py checks these figures against sir1.toml and runtime/verbs/push_twist.py)
        P.Twist: ("twisting a bayonet is not implemented on the serial cell yet, and its protocol cannot send "
                  "PUSH_TWIST's twist as the simulator turns it: the wrist roll moves in whole 0.9° motor steps, "
                  "the torque-bounded final twist 0.32° a cycle (6°/s at the paced 18.6 Hz); one roll step "
                  "against the slot's end wall is 1.6 N·m through the roll servo (100 N·m/rad), past a "
                  "TORQTHR below it, so rounding to steps cannot keep the twist's torque bound"),
        P.Screw: "screwing is not implemented on the serial cell yet",
        P.Flip: "the cell has no flip station yet",
    }

    def __init__(self, model, arm_url: str, sensor_url: str, presenter_url: str | None = None, *,
                 arm_baud: int = 9600, sensor_baud: int = 9600, sensor_rate: int | None = 38400,
                 timeout_s: float = 1.0, max_unsensed_mm: float = MAX_UNSENSED_MM, robot=None):
        """arm_baud, sensor_baud: the lines' speeds at opening (the FS6-120A is
        also looked for at the others); sensor_rate: switch the sensor's line to
        this speed with CR (None: leave it)."""
        self.model = model
        self.robot = robot or _serial_robot(model)
        self.force_range_n = model.sensor.force_range_n
        self.torque_range_nm = model.sensor.torque_range_nm
        self.limits = Limits.of(model, self.force_range_n, self.torque_range_nm)   # CellError on NaN/inf
        self.max_unsensed_mm = float(max_unsensed_mm)
        self._t0 = time.monotonic()
        self._dead: dict[str, str] = {}
        self._level: int | None = None
        self._reading: np.ndarray | None = None
        self._reading_cf_z = 0              # the CF Z the reading was taken with (mm)
        self._fresh = False
        self._cf_z = 0
        self._t_cycle = 0.0
        self.cycles = 0                     # servo cycles run, for the rate measurement
        self.arm = Sir1Driver(arm_url, baud=arm_baud, timeout_s=timeout_s)
        self.fs = AstekDriver(sensor_url, baud=sensor_baud, timeout_s=timeout_s, autobaud=True)
        url = presenter_url if presenter_url is not None else presenter_beside(arm_url)
        # the presenter's GNT comes when the belt has brought the part: its bound is the belt's
        self.presenter = PresenterDriver(url, timeout_s=presentation_bound_s(getattr(model, "conveyor", None))) \
            if url else None
        self.presenter_url = url
        # what this cell does differently from its cell model, said aloud (tal run prints them)
        self.warnings: list[str] = []
        belt = getattr(model, "conveyor", None)
        self._stop_at_end = belt is not None and belt.moving
        if self._stop_at_end:
            self.warnings.append(f"{model.path}: [conveyor] mode = \"track\", but {CANNOT_TRACK_SERIAL}")
        try:
            self._open(sensor_rate)
        except DeviceError as exc:
            self.close()
            raise CellError(_describe(exc)) from None
        except CellError:
            self.close()
            raise
        self.cycle_s = cycle_time(self.arm.baud, self.fs.baud)
        self.loop = {"rate_hz": 1.0 / self.cycle_s,
                     "rate_source": f"the lines as opened, {self.arm.baud}/{self.fs.baud} baud (arm/sensor): the paced cycle"}

    # ------------------------------------------------------------ opening
    def _open(self, sensor_rate: int | None) -> None:
        self.arm.open()
        status = self.arm.enter_host_mode()
        if not status.arm_ok:
            bad = [n for a, n in zip(sp.JOINTS, sp.JOINT_NAMES) if a not in status.working]
            raise CellError(f"SIR-1: motor(s) {', '.join(bad)} report not working (status 0x{status.byte:02X})")
        self._steps = tuple(self.arm.read_steps())
        self._set_speed(SERVO_LEVEL)
        self.fs.open()
        if sensor_rate is not None and sensor_rate != self.fs.baud:
            if sensor_rate not in ap.BAUD_RATE_CODE:
                raise CellError(f"FS6-120A: no line speed {sensor_rate}; it has {sorted(ap.BAUD_RATE_CODE)}")
            self.fs.change_rate(ap.BAUD_RATE_CODE[sensor_rate])
        self.fs.reset_frame()
        self.fs.reset_bias()
        self._cf_z = 0
        self._t_cycle = time.monotonic()
        self._read(False)
        if self.presenter is not None:
            self.presenter.open()
        open_steps = self.robot.gripper_open_steps
        if open_steps is not None and abs(self._steps[5] - open_steps) > GRIP_EMPTY_STEPS:
            self._move((0, 0, 0, 0, 0, open_steps - self._steps[5]))

    # ------------------------------------------------------------ interface
    def time_s(self) -> float:
        return time.monotonic() - self._t0

    def refusal(self, prim) -> str | None:
        if type(prim) is P.Press and prim.why in _INTERFERENCE:
            return (f"PRESS ({prim.why}) is not executable on this backend yet: interference fits "
                    f"are not implemented on the serial cell")
        return None

    def request(self, obj: str) -> np.ndarray:
        if self.presenter is None:
            return np.array(self.model.object_in_base(obj), float)
        self._alive("presenter")
        try:
            grant = self.presenter.request(obj, stop=self._stop_at_end)
        except Refusal as exc:
            raise CellError(f"the conveyor cannot present {obj}: {exc.args[0]}") from None
        except DeviceError as exc:
            raise self._failed("presenter", exc) from None
        x, y, z, roll, pitch, yaw = grant[:6]
        speed = float(np.linalg.norm(grant[6:9])) if len(grant) == 10 else 0.0
        if speed > 1e-6:
            # the host cannot track: a part granted moving would be gone before the hand got there
            raise CellError(f"the presenter granted {obj} moving at {speed:.1f} mm/s: {CANNOT_TRACK_SERIAL}")
        return G.transform((x, y, z), G.rpy_matrix(roll, pitch, yaw))

    def joints_deg(self) -> np.ndarray:
        """θ1..θ5 of the commanded steps."""
        return self.robot.steps_to_joints(self._steps[:5])

    def steps(self) -> tuple[int, ...]:
        """The commanded absolute steps (B, S, E, P, R, G)."""
        return self._steps

    def flange(self) -> np.ndarray:
        return np.asarray(self.robot.fk(self.joints_deg()).matrix, dtype=float)

    def reach_steps(self, pose) -> tuple[int, ...]:
        """The five arm steps of a flange pose, checked against every limit."""
        pose = np.asarray(pose, dtype=float)
        roll, pitch, residual = G.hand_roll_pitch(pose[:3, :3])
        where = P.format_pose(pose)
        if residual > HAND_X_TURN_DEG:
            raise SafetyStop("joint_limit", f"target {where} not sent: it needs a turn of {residual:.2f}° "
                                            "about the hand's x axis, which the 5-axis SIR-1 cannot make")
        try:
            return tuple(self.robot.reach(*pose[:3, 3], roll, pitch).steps)
        except Unreachable as exc:
            raise SafetyStop("joint_limit", f"target {where} not sent: {exc}") from None

    def move_flange(self, pose, speed_mm_s: float, force_limit_n: float) -> None:
        goal = np.array(self.reach_steps(pose))
        self.verify_position()
        start = np.array(self._steps[:5])
        if not (goal - start).any():
            return
        path = self.path_mm(start, goal)
        level = self.level_for(goal - start, path, speed_mm_s)
        self._set_speed(level)
        n = max(1, math.ceil(path / self.max_unsensed_mm))
        seg_s = path / n / max(speed_mm_s, 1e-3)        # slower than the slowest level: wait between MOVEs
        bound = self.free_motion_bound_s(goal - start, path, speed_mm_s, level, n)
        deadline = time.monotonic() + bound
        for i in range(1, n + 1):
            t_seg = time.monotonic()
            seg = np.rint(start + (goal - start) * (i / n)).astype(int)
            self._move(tuple(int(v) for v in seg - np.array(self._steps[:5])) + (0,))
            self._watch(self._read(True), force_limit_n)
            if not (time.monotonic() <= deadline) and i < n:
                # the arm holds at the end of this MOVE (the SIR-1 has no stop; a MOVE is <= 3 mm)
                raise SafetyStop("timeout", f"free motion of {path:.0f} mm not done within its bound of "
                                            f"{bound:.1f} s ({i} of {n} MOVEs; SPEED level {level}): "
                                            f"the SIR-1 is slower than its worst case, or its replies are lost")
            rest = t_seg + seg_s - time.monotonic()
            if rest > 0:
                time.sleep(rest)
        end = time.monotonic() + SETTLE_S
        while time.monotonic() < end:
            self._watch(self._read(False), force_limit_n)

    def free_motion_bound_s(self, delta5, path_mm: float, speed_mm_s: float, level: int, moves: int) -> float:
        """The longest a free motion may take: its motors' travel at the worst-case tip speed of
        its SPEED level (sir1.toml, assumed), or the asked speed when that is slower, plus
        MOVE_ALLOWANCE_CYCLES control cycles and MOVE_ALLOWANCE_S per MOVE for its exchange and
        reading, and the settling. A MOVE whose reply is lost costs the driver's whole reply
        timeout (1 s by default), several times this allowance."""
        travel_s = max(worst_duration_s(tuple(int(v) for v in delta5), level, self.arm.motion),
                       path_mm / max(speed_mm_s, 1e-3))
        per_move = MOVE_ALLOWANCE_CYCLES * self.cycle_s + MOVE_ALLOWANCE_S
        return travel_s + moves * per_move + SETTLE_S + 1.0

    def servo_flange(self, pose) -> None:
        self.servo_steps(self.reach_steps(pose))

    def wrench(self) -> np.ndarray:
        return self.reading()[0]

    def reading(self) -> tuple[np.ndarray, int]:
        """This cycle's reading (a new one if it was used already) and the CF Z
        (mm) the sensor took its moments about."""
        if not (self._fresh and self._reading is not None):
            self._read(False)
        self._fresh = False
        assert self._reading is not None        # _read sets it, or raises
        return self._reading.copy(), self._reading_cf_z

    def reset_bias(self) -> None:
        self._sensor(self.fs.reset_bias)
        self._reading, self._fresh = None, False

    def grasp(self, obj: str) -> bool:
        self._set_speed(SERVO_LEVEL)
        self._move((0, 0, 0, 0, 0, -self._steps[5]))
        self._steps = tuple(self._arm(self.arm.read_steps))      # where the fingers stopped
        return self._steps[5] > GRIP_EMPTY_STEPS

    def release(self) -> None:
        open_steps = self.robot.gripper_open_steps or 0
        self._set_speed(SERVO_LEVEL)
        self._move((0, 0, 0, 0, 0, open_steps - self._steps[5]))

    def dwell(self, seconds: float) -> None:
        time.sleep(max(0.0, seconds))

    def carry_away(self, obj: str) -> None:
        pass        # the real conveyor carries it off

    def mating_io(self, peg_side: str, hole_side: str):
        return SerialMatingIO(self, peg_side, hole_side)

    def snapshot(self) -> dict:
        q = self.joints_deg()
        return {"joints_deg": [round(float(v), 4) for v in q], "steps": list(self._steps[:5]),
                "flange": [round(v, 3) for v in P.pose_of(np.asarray(self.robot.fk(q).matrix))]}

    def close(self) -> None:
        for dev in (self.fs, self.arm, self.presenter):
            if dev is not None:
                try:
                    dev.close()
                except Exception:   # noqa: BLE001 - closing a line in trouble must not hide the trouble
                    pass

    # ------------------------------------------------------------ the cycle
    def servo_steps(self, steps5) -> None:
        """One control cycle: MOVE to these absolute arm steps (if they differ),
        then the newest reading, paced to cycle_s."""
        delta = tuple(int(a) - b for a, b in zip(steps5, self._steps[:5])) + (0,)
        if any(delta):
            self._set_speed(SERVO_LEVEL)
            self._move(delta)
        wait = self._t_cycle + self.cycle_s - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        self._read(any(delta))
        self.cycles += 1
        assert self._reading is not None        # _read sets it, or raises
        self.limits.check(self._about_origin(self._reading, self._reading_cf_z), "in guarded motion")

    def verify_position(self) -> None:
        """The arm is where it was commanded (READ), or the task stops."""
        pos = tuple(self._arm(self.arm.read_steps))
        if pos[:5] != self._steps[:5]:
            self._dead["arm"] = "its position is not known"
            raise CellError(f"SIR-1: the arm is at steps {pos[:5]}, not at the commanded {self._steps[:5]} "
                            f"(moved by hand, or it lost steps)")
        self._steps = pos

    def _read(self, arm_moving: bool) -> np.ndarray:
        w = np.asarray(self._sensor(self.fs.read_wrench, arm_moving), float)
        self._reading, self._fresh, self._reading_cf_z = w, True, self._cf_z
        self._t_cycle = time.monotonic()
        return w

    def _watch(self, w: np.ndarray, force_limit_n: float) -> None:
        """Both of the cell's limits, and free motion's collision threshold, on this reading."""
        self.limits.check(self._about_origin(w, self._reading_cf_z), "during free motion",
                          force_n=force_limit_n, force_kind="collision")

    @staticmethod
    def _about_origin(w: np.ndarray, cf_z_mm: int) -> np.ndarray:
        """A reading taken about the CF point (0, 0, cf_z) with its moments about {S}'s origin."""
        lever_m = np.array([0.0, 0.0, cf_z_mm / 1000.0])
        return np.concatenate([w[:3], w[3:] + np.cross(lever_m, w[:3])])

    def _move(self, delta6) -> None:
        if not any(delta6):
            return
        self._alive("arm")
        try:
            with uninterrupted():       # a signal waits for the '?': the steps stay known
                self._steps = tuple(self.arm.move_steps(delta6, start=self._steps))
        except LimitExceeded as exc:
            raise SafetyStop("joint_limit", f"the SIR-1 refused the move to {exc.value}: {exc.args[0]}") from None
        except DeviceError as exc:
            raise self._failed("arm", exc) from None

    def _set_speed(self, level: int) -> None:
        if level != self._level:
            self._arm(self.arm.set_speed, level)
            self._level = level

    def path_mm(self, start, goal, samples: int = 16) -> float:
        """Gripper-point travel along the joint-interpolated path (mm), a turn
        counted at GRIP_POINT_MM from the wrist."""
        reach = np.array([0.0, 0.0, GRIP_POINT_MM, 1.0])
        pts = []
        for i in range(samples + 1):
            q = self.robot.steps_to_joints(start + (goal - start) * (i / samples))
            pts.append((np.asarray(self.robot.fk(q).matrix) @ reach)[:3])
        return float(sum(np.linalg.norm(b - a) for a, b in zip(pts, pts[1:])))

    def level_for(self, delta5, path_mm: float, speed_mm_s: float) -> int:
        """The fastest speed level whose move is not faster than asked."""
        delta = tuple(int(v) for v in delta5) + (0,)
        for level in range(7, -1, -1):
            t = self.arm.motion.duration(delta, (level,) * 6)
            if t > 0 and path_mm / t <= speed_mm_s * 1.001:
                return level
        return 0

    # ------------------------------------------------------------ errors
    def _alive(self, device: str) -> None:
        if device in self._dead:
            raise CellError(f"{_NAMES[device]}: not used again after its failure ({self._dead[device]})")

    def _failed(self, device: str, exc: DeviceError) -> CellError:
        text = _describe(exc)
        self._dead[device] = text
        return CellError(text)

    def _arm(self, fn, *args):
        self._alive("arm")
        try:
            return fn(*args)
        except LimitExceeded as exc:
            raise SafetyStop("joint_limit", _describe(exc)) from None
        except DeviceError as exc:
            raise self._failed("arm", exc) from None

    def _sensor(self, fn, *args):
        if "sensor" in self._dead:
            raise SafetyStop("device", f"FS6-120A: not used again after its failure ({self._dead['sensor']})")
        try:
            return fn(*args)
        except LimitExceeded as exc:
            raise SafetyStop("force_limit", f"the FS6-120A reads beyond its range: {exc.value}") from None
        except StaleData as exc:
            self._dead["sensor"] = _describe(exc)
            raise SafetyStop("stale_sensor", _describe(exc)) from None
        except DeviceDisconnected as exc:
            self._dead["sensor"] = _describe(exc)
            raise SafetyStop("device", _describe(exc)) from None
        except DeviceError as exc:
            self._dead["sensor"] = _describe(exc)
            raise SafetyStop("stale_sensor", _describe(exc)) from None


_NAMES = {"arm": "SIR-1", "sensor": "FS6-120A", "presenter": "presenter"}
_KIND = {DeviceDisconnected: "the line is gone", DeviceTimeout: "does not answer",
         ProtocolError: "answers garbage", StaleData: "sends frozen data", LimitExceeded: "beyond a limit"}


def _describe(exc: DeviceError) -> str:
    """'SIR-1 does not answer (M): no reply' and the like."""
    kind = next((v for k, v in _KIND.items() if isinstance(exc, k)), "failed")
    if isinstance(exc, Refusal):
        kind = "refused"
    what = exc.device or "device"
    cmd = f" ({exc.command})" if exc.command else ""
    return f"{what} {kind}{cmd}: {exc.args[0]}"
