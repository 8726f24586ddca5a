"""The cell model asks the robots registry for `[robot] kind` and knows the
UR5e cell's sensor (at the flange, with its own datasheet bounds); every
program checks on the UR5e cell, or is refused for a reason the cell gives."""
from pathlib import Path

import pytest

from runtime.cellmodel import CellModelError, load_cell
from tal.compiler import compile_file

ROOT = Path(__file__).resolve().parent.parent
UR5E_CELL = ROOT / "programs" / "cells" / "thesis_ur5e.toml"
UR5E = UR5E_CELL.read_text()
THESIS = (ROOT / "programs" / "cells" / "thesis.toml").read_text()


def _error(tmp_path, text) -> CellModelError:
    p = tmp_path / "cell.toml"
    p.write_text(text)
    with pytest.raises(CellModelError) as exc:
        load_cell(p)
    return exc.value


def _line(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def test_the_ur5e_cell_loads_with_its_robot_and_flange_sensor():
    c = load_cell(UR5E_CELL)
    assert c.robot_kind == "ur5e" and c.robot.joint_count == 6 and c.robot.max_tip_speed_mm_s == 1000.0
    s = c.sensor
    assert (s.kind, s.mount, s.on_flange) == ("ur5e-ft", "flange", True)
    assert (s.force_range_n, s.torque_range_nm, s.rate_hz) == (50.0, 10.0, 500.0)
    assert (s.force_precision_n, s.torque_precision_nm, s.force_accuracy_n, s.torque_accuracy_nm) == (3.5, 0.2, 4.0, 0.3)
    # the precision is the smallest threshold (the FORCETHR bound's low end)
    assert (s.force_resolution_n, s.torque_resolution_nm) == (3.5, 0.2)
    # a sensor at the flange carries no fixed part
    assert not any(c.on_sensor(name) for name in c.objects)


def test_the_thesis_cell_keeps_its_sensor_under_the_fixture(thesis_cell):
    assert thesis_cell.robot_kind == "sir1" and thesis_cell.robot.joint_count == 5
    assert thesis_cell.sensor.mount == "fixture" and thesis_cell.on_sensor("BLOCKS")


def test_an_unknown_robot_kind_names_the_known_kinds_at_its_line(tmp_path):
    text = UR5E.replace('kind = "ur5e"', 'kind = "ur10"')
    err = _error(tmp_path, text)
    assert err.key == "robot.kind" and err.line == _line(text, 'kind = "ur10"')
    assert "unknown robot kind 'ur10'; known kinds: sir1, ur5e" in err.message


def test_the_ur5e_sensor_is_judged_by_its_own_datasheet(tmp_path):
    err = _error(tmp_path, UR5E.replace("rate = 500.0", "rate = 600.0"))
    assert err.key == "sensor.rate" and "500 Hz" in err.message and "RTDE" in err.message
    err = _error(tmp_path, UR5E.replace("force_range = 50.0", "force_range = 60.0"))
    assert err.key == "sensor.force_range" and "50 N" in err.message and "UR5e datasheet" in err.message
    # and the FS6-120A by its own: 240 Hz is its top rate, a UR5e-only key is unknown to it
    assert "1.8 to 240 Hz" in _error(tmp_path, THESIS.replace("rate = 240.0", "rate = 500.0")).message
    err = _error(tmp_path, THESIS.replace("rate = 240.0", "rate = 240.0\nforce_precision = 0.1"))
    assert err.key == "sensor.force_precision" and "unknown key" in err.message


def test_where_each_sensor_may_be_mounted(tmp_path):
    err = _error(tmp_path, THESIS.replace('kind = "fs6-120a"', 'kind = "fs6-120a"\nmount = "flange"'))
    assert err.key == "sensor.mount" and "not one of fixture" in err.message
    text = UR5E.replace("T_C_B = {", 'T_S_B = { xyz = [0.0, 0.0, 0.0] }\nT_C_B = {')
    err = _error(tmp_path, text)
    assert err.key == "frames.T_S_B" and "unknown key" in err.message
    text = UR5E.replace('location = { fixed_in = "B", xyz = [-500.0, 0.0, 95.0] }',
                        'location = { fixed_in = "S", xyz = [-500.0, 0.0, 95.0] }')
    err = _error(tmp_path, text)
    assert err.key == "objects.BLOCKS.location.fixed_in" and "nothing is fixed in {S}" in err.message


# The programs the UR5e cell refuses, and why: none (force_fit.tal's 90 N was beyond its
# sensor's 50 N range, weld_sold.tal's 3 N below its 3.5 N precision; the refusal is tested in
# tests/test_examples_run.py with programs of its own). Every program checks.
_REFUSED: dict[str, str] = {}


@pytest.mark.parametrize("program", sorted((ROOT / "programs").rglob("*.tal")), ids=lambda p: p.name)
def test_every_program_checks_on_the_ur5e_cell(program, monkeypatch):
    monkeypatch.chdir(ROOT)
    comp = compile_file(str(program.relative_to(ROOT)), str(UR5E_CELL.relative_to(ROOT)))
    errors = [d.message for d in comp.diagnostics if d.severity == "error"]
    if program.name in _REFUSED:
        assert any(_REFUSED[program.name] in m for m in errors), errors
        assert all(m.startswith("FORCETHR") for m in errors), errors
    else:
        assert comp.ok, errors


def _with(tmp_path, text: str, name: str) -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _errors(program_text: str, cell: str, tmp_path) -> list[str]:
    prog = tmp_path / "p.tal"
    prog.write_text(program_text)
    comp = compile_file(str(prog), cell)
    return [d.message for d in comp.diagnostics if d.severity == "error"]


def test_a_plan_only_one_arm_reaches_fails_on_the_other_naming_joint_angle_and_range(tmp_path):
    # the conveyor behind the base: the SIR-1's base turns ±150°, the UR5e's ±360°
    behind = THESIS.replace("T_C_B = { xyz = [0.0, 330.0, -250.0]", "T_C_B = { xyz = [-300.0, 0.0, -250.0]")
    assert behind != THESIS
    program = "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0\n"
    sir1 = _errors(program, _with(tmp_path, behind, "sir1.toml"), tmp_path)
    assert len(sir1) == 1 and "the SIR-1 cannot reach the approach pose" in sir1[0]
    assert "BASE needs 180.0° but its range is -150°..150°" in sir1[0]
    ur5e = _errors(program, _with(tmp_path, behind.replace('kind = "sir1"', 'kind = "ur5e"'), "ur5e.toml"), tmp_path)
    assert ur5e == []


def test_speed_and_twist_bounds_are_the_cell_robots(tmp_path):
    fast = "SIMP_PEG_IN_HOLE PEG3 PEG3_SIDE1 FIT BLOCKS_SIDE4 GUARDED FORCETHR.EQ. 8.0 SPEED.EQ. 800 mm/s\n"
    sir1 = _with(tmp_path, THESIS, "sir1.toml")
    ur5e = _with(tmp_path, THESIS.replace('kind = "sir1"', 'kind = "ur5e"'), "ur5e.toml")
    assert any("beyond the robot's top speed at the finger tip (460 mm/s)" in m for m in _errors(fast, sir1, tmp_path))
    assert not any("SPEED" in m for m in _errors(fast, ur5e, tmp_path))
    twist = "PUSH_TWIST CAP1 CAP1_SIDE1 FIT BLOCKS_SIDE10 GUARDED FORCETHR.EQ. 10 N ANGLE.EQ. 400 deg\n"
    assert any("ANGLE of 400 deg is beyond the range of the robot's last joint (350 deg)" in m
               for m in _errors(twist, sir1, tmp_path))
    assert not any("ANGLE of" in m for m in _errors(twist, ur5e, tmp_path))


@pytest.mark.parametrize("module", ["tal/checker.py", "tal/reach.py", "tal/plan_checks.py"])
def test_the_checks_hold_no_sir1_constant(module):
    text = (ROOT / module).read_text(encoding="utf-8")
    for word in ("SIR1_", "robots.sir1", "default_model", "SIR-1"):
        assert word not in text, (module, word)


def test_plan_format_2_carries_full_poses_and_refuses_format_1(monkeypatch):
    import numpy as np

    from runtime import plan as P
    from runtime.robots.pose import pose_from_rpy

    monkeypatch.chdir(ROOT)
    comp = compile_file("programs/examples/simp_peg_in_hole.tal")
    text = P.to_text(comp.plan)
    assert text.startswith(f"# TAL plan, format {P.PLAN_FORMAT}\n") and P.PLAN_FORMAT == 2
    move = next(p for p in comp.plan.primitives if isinstance(p, P.MoveFree))
    assert len(move.pose) == 6
    with pytest.raises(P.PlanFormatError, match="plan format 1; this TAL reads format 2"):
        P.from_text(text.replace("format 2", "format 1", 1))
    with pytest.raises(P.PlanFormatError, match="plan format 1"):
        P.from_json({**P.to_json(comp.plan), "format": 1})
    with pytest.raises(P.PlanFormatError, match="not a step header"):     # was an AttributeError
        P.from_text("# TAL plan, format 2\n# line six: INSERT\n")
    # a full pose round-trips
    t = pose_from_rpy((100.0, 50.0, 20.0), (10.0, 20.0, 30.0))
    assert np.allclose(P.pose_matrix(P.pose_of(t)), t, atol=1e-12)


def test_the_serial_backend_refuses_an_arm_or_sensor_it_has_no_driver_for(tmp_path):
    """The serial backend takes the cell's robot; it does not put the SIR-1 in the UR5e's place
    (the simulator builds any registered arm: tests/test_sim_ur5e.py)."""
    from runtime.cell import CellError
    from runtime.devices.backend import SerialBackend

    ur5e = load_cell(UR5E_CELL)
    with pytest.raises(CellError, match="no driver for the cell's robot, the UR5e .kind 'ur5e'.: only the SIR-1"):
        SerialBackend(ur5e, "/nonexistent/arm", "/nonexistent/sensor")          # refused before any line opens
    # a SIR-1 with the UR5e's sensor plate under the fixture: the arm has a driver, the sensor none
    ur5e_ft = load_cell(_with(tmp_path, UR5E.replace('kind = "ur5e"', 'kind = "sir1"')
                              .replace('mount = "flange"', 'mount = "fixture"')
                              .replace("T_C_B = {", "T_S_B = { xyz = [-500.0, 0.0, 20.0] }\nT_C_B = {"), "ft.toml"))
    assert (ur5e_ft.sensor.kind, ur5e_ft.sensor.mount) == ("ur5e-ft", "fixture")
    with pytest.raises(CellError, match="no driver for the cell's sensor .kind 'ur5e-ft'."):
        SerialBackend(ur5e_ft, "/nonexistent/arm", "/nonexistent/sensor")
