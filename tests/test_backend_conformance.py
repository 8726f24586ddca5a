"""Every backend the executor runs on has the CellBackend interface (runtime/cell.py): its
attributes, and its methods with the protocol's parameters. The sim, the serial cell driving the
emulated devices, the fake backend, and the task scheduler's wrappers around each."""
import inspect

import pytest

from runtime import plan as P
from runtime.cell import Backend, CellBackend
from runtime.fake_backend import FakeBackend
from runtime.scheduler.changeover import ChangeoverCell
from runtime.scheduler.inject import FaultyCell

METHODS = sorted(n for n, v in vars(CellBackend).items() if inspect.isfunction(v) and not n.startswith("_"))
ATTRIBUTES = sorted(CellBackend.__annotations__)


def _params(fn) -> list[tuple[str, object]]:
    return [(p.name, p.kind) for p in inspect.signature(fn).parameters.values() if p.name != "self"]


def conforms(backend) -> list[str]:
    """What `backend` lacks or has otherwise than the protocol says (empty: it conforms)."""
    bad = [f"no attribute {a}" for a in ATTRIBUTES if not hasattr(backend, a)]
    for name in METHODS:
        fn = getattr(backend, name, None)
        if not callable(fn):
            bad.append(f"no method {name}")
        elif _params(fn) != _params(getattr(CellBackend, name)):
            bad.append(f"{name}{inspect.signature(fn)} is not {name}{inspect.signature(getattr(CellBackend, name))}")
    return bad


@pytest.fixture(scope="module")
def backends(thesis_cell):
    from runtime.devices.backend import SerialBackend
    from runtime.emulators.cell import EmulatedCell
    from runtime.emulators.world import KinematicWorld
    from runtime.robots.sir1 import default_model
    from runtime.sim.backend import SimBackend
    emu = EmulatedCell(world=KinematicWorld((0,) * 5 + (default_model().gripper_open_steps,)), byte_timing=False).start()
    made = {"sim": SimBackend(thesis_cell, seed=0), "fake": FakeBackend(thesis_cell),
            "serial": SerialBackend(thesis_cell, emu.arm_url, emu.sensor_url, emu.presenter_url, timeout_s=0.3)}
    made["faulty(sim)"] = FaultyCell(made["sim"], [])
    made["changeover(sim)"] = ChangeoverCell(made["sim"], 1.0, 1.0)
    made["faulty(serial)"] = FaultyCell(made["serial"], [])
    yield made
    made["serial"].close()
    made["sim"].close()
    emu.close()


def test_the_protocol_is_what_the_executor_uses():
    assert {"request", "move_flange", "servo_flange", "wrench", "grasp", "release", "mating_io",
            "unsupported"} <= set(METHODS)
    assert ATTRIBUTES == ["cycle_s", "force_range_n", "name", "torque_range_nm"]


@pytest.mark.parametrize("which", ["sim", "serial", "fake", "faulty(sim)", "changeover(sim)", "faulty(serial)"])
def test_every_backend_conforms_to_cell_backend(backends, which):
    backend = backends[which]
    assert conforms(backend) == []
    assert isinstance(backend, Backend)          # its refusals declared on the shared base class


def test_a_backend_that_differs_is_caught():
    class Wrong(FakeBackend):
        def grasp(self, obj, width_mm):          # an extra parameter the executor never passes
            return True
    del_release = type("NoRelease", (), {"name": "x", "cycle_s": 0.1, "force_range_n": 1.0, "torque_range_nm": 1.0})
    assert any(b.startswith("grasp(") for b in conforms(Wrong.__new__(Wrong)))
    assert "no method release" in conforms(del_release())


def test_the_wrappers_refuse_what_their_cell_refuses(backends):
    screw = P.Screw(line=1, obj="BOLT", hole_side="BLOCKS_SIDE6", turns=1.0, pitch_mm=1.5, torque_nm=1.0,
                    push_force_n=1.0, timeout_s=1.0)
    assert backends["faulty(serial)"].unsupported(screw) == backends["serial"].unsupported(screw) is not None
    assert backends["changeover(sim)"].unsupported(screw) is None
    assert FaultyCell(FakeBackend(backends["sim"].model), []).unsupported(screw) is not None
    assert backends["faulty(sim)"].unsupported(screw) is None          # the sim's thesis cell has the thread
