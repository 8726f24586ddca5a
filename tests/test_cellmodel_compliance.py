"""The cell model's [gripper] and [rcc]: read with their units and bounds, a
bad value named with its line, and their absence a rigid grasp without an RCC."""
import pytest

from runtime.cellmodel import CellModelError, load_cell
from tests.test_cellmodel import THESIS, _error, _write


def test_the_thesis_cell_describes_its_grasp_and_an_unfitted_rcc(thesis_cell):
    g, r = thesis_cell.gripper, thesis_cell.rcc
    assert (g.grip_force_n, g.pad_length_mm, g.pad_friction, g.pad_stiffness_nm_deg) == (350.0, 20.0, 0.5, 0.1)
    assert thesis_cell.grip_force_n == g.grip_force_n      # the fastening verbs' grasp is the same jaws
    assert not r.fitted and r.lateral_stiffness_n_mm == 5.0 and r.centre_mm == 32.5


def test_without_the_tables_the_grasp_is_rigid_and_there_is_no_rcc(tmp_path):
    start, end = THESIS.index("[gripper]"), THESIS.index("[sensor]")
    cell = load_cell(_write(tmp_path, THESIS[:start] + THESIS[end:]))
    assert cell.gripper is None and cell.rcc is None


def test_units_convert_and_bounds_hold(tmp_path):
    cell = load_cell(_write(tmp_path, THESIS.replace("pad_length = 20.0", 'pad_length = "2 cm"', 1)))
    assert cell.gripper.pad_length_mm == pytest.approx(20.0)
    err = _error(tmp_path, THESIS.replace("lateral_stiffness = 5.0", "lateral_stiffness = -5.0", 1))
    assert err.key == "rcc.lateral_stiffness" and "lateral_stiffness = -5" in THESIS.replace(
        "lateral_stiffness = 5.0", "lateral_stiffness = -5.0", 1).splitlines()[err.line - 1]


def test_fitted_must_be_a_boolean_and_every_figure_is_required(tmp_path):
    err = _error(tmp_path, THESIS.replace("fitted = false", 'fitted = "yes"', 1))
    assert err.key == "rcc.fitted" and "true or false" in err.message
    with pytest.raises(CellModelError) as e:
        load_cell(_write(tmp_path, THESIS.replace("grip_force = 350.0", "", 1)))
    assert e.value.key == "gripper.grip_force" and "missing" in e.value.message


def test_a_second_grip_force_under_robot_is_refused_with_where_it_belongs(tmp_path):
    text = THESIS.replace('kind = "sir1"', 'kind = "sir1"\ngrip_force = 100.0', 1)
    err = _error(tmp_path, text)
    assert err.key == "robot.grip_force" and "[gripper] grip_force" in err.message
    assert text.splitlines()[err.line - 1].startswith("grip_force = 100")


def test_an_rcc_is_fitted_as_the_cell_says_or_asked_and_never_invented(thesis_cell):
    pytest.importorskip("mujoco")
    import dataclasses

    from runtime.sim.compliance import describe, fitted_rcc
    assert fitted_rcc(thesis_cell, None) is None                      # fitted = false
    assert fitted_rcc(thesis_cell, True) is thesis_cell.rcc           # tal bench --rcc on
    assert fitted_rcc(dataclasses.replace(thesis_cell, rcc=dataclasses.replace(thesis_cell.rcc, fitted=True)),
                      False) is None                                  # --rcc off
    with pytest.raises(ValueError, match="describes no RCC"):
        fitted_rcc(dataclasses.replace(thesis_cell, rcc=None), True)
    assert describe(dataclasses.replace(thesis_cell, gripper=None), None)["grasp"].startswith("rigid")
