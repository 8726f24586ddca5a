"""The cell model: the thesis cell loads; every kind of bad model is reported with file, key path and line."""
from pathlib import Path

import numpy as np
import pytest

from runtime.cellmodel import CellModelError, load_cell

ROOT = Path(__file__).resolve().parent.parent
THESIS = (ROOT / "programs" / "cells" / "thesis.toml").read_text()


def test_thesis_cell_has_the_parts_of_the_thesis(thesis_cell):
    c = thesis_cell
    assert c.sides["BLOCKS_SIDE4"].diameter_mm == pytest.approx(25.460)
    assert c.objects["PEG1"].diameter_mm == pytest.approx(25.410)
    assert c.objects["PEG3"].diameter_mm == pytest.approx(25.427)
    assert c.objects["PEG3"].length_mm == 45.0
    for name in ("PEG1", "PEG3", "BOLT", "WASHER10", "BLOCKS"):
        assert name in c.objects
    assert c.sensor.force_range_n == 200 and c.sensor.torque_range_nm == 4
    assert c.sensor.force_resolution_n == 0.1 and c.sensor.torque_resolution_nm == 0.002
    # R_S^B = diag(-1, -1, 1) as §5.3.1 states
    assert np.allclose(c.T_S_B.matrix()[:3, :3], np.diag([-1, -1, 1]), atol=1e-12)


def test_hole_frame_and_peg_frame(thesis_cell):
    c = thesis_cell
    hole = c.side_in_base("BLOCKS_SIDE4")
    # the hole opens upward (z out of the hole is +z of the base)
    assert np.allclose(hole[:3, 2], [0, 0, 1])
    # T_H^S: the hole in the sensor frame is BLOCKS' pose plus the side's
    assert np.allclose(c.T_H_S("BLOCKS_SIDE4")[:3, 3], [-20.0, 0.0, 50.0])
    # T_P^W: the peg's insertion end lies along the approach axis, beyond the fingers
    tpw = c.T_P_W("PEG3_SIDE1")
    assert np.allclose(tpw[:3, 3], [0, 0, 60.0 + 32.5])
    assert np.allclose(tpw[:3, 2], [0, 0, 1])


def _write(tmp_path, text):
    p = tmp_path / "cell.toml"
    p.write_text(text)
    return p


def _error(tmp_path, text) -> CellModelError:
    with pytest.raises(CellModelError) as e:
        load_cell(_write(tmp_path, text))
    return e.value


def test_toml_syntax_error_has_its_line(tmp_path):
    text = THESIS.replace('kind = "sir1"', 'kind = "sir1', 1)
    err = _error(tmp_path, text)
    assert "TOML syntax error" in err.message
    assert err.line == next(i for i, l in enumerate(text.splitlines(), 1) if 'kind = "sir1' in l)


def test_missing_key(tmp_path):
    err = _error(tmp_path, THESIS.replace('diameter = 25.460\ndepth = 40.0', 'depth = 40.0', 1))
    assert err.key == "objects.BLOCKS.sides.BLOCKS_SIDE4.diameter" and "missing" in err.message
    assert err.line is not None and "[objects.BLOCKS.sides.BLOCKS_SIDE4]" in THESIS.splitlines()[err.line - 1]


def test_wrong_type(tmp_path):
    err = _error(tmp_path, THESIS.replace("mass = 0.18", 'mass = "heavy"', 1))
    assert err.key == "objects.PEG1.mass" and "number" in err.message
    assert "mass" in _write(tmp_path, THESIS.replace("mass = 0.18", 'mass = "heavy"', 1)).read_text().splitlines()[err.line - 1]


def test_unknown_unit_and_wrong_quantity(tmp_path):
    err = _error(tmp_path, THESIS.replace("diameter = 25.460", 'diameter = "25.460 furlongs"', 1))
    assert "unknown unit 'furlongs'" in err.message and err.key.endswith("BLOCKS_SIDE4.diameter")
    err = _error(tmp_path, THESIS.replace("diameter = 25.460", 'diameter = "25.460 N"', 1))
    assert "unit of force" in err.message


def test_units_convert(tmp_path):
    c = load_cell(_write(tmp_path, THESIS.replace("diameter = 25.460", 'diameter = "1.0024 in"', 1)))
    assert c.sides["BLOCKS_SIDE4"].diameter_mm == pytest.approx(25.461, abs=1e-3)


def test_side_naming_a_missing_feature(tmp_path):
    err = _error(tmp_path, THESIS.replace('assembled_in = "BLOCKS_SIDE9"', 'assembled_in = "BLOCKS_SIDE99"'))
    assert "no side named 'BLOCKS_SIDE99'" in err.message and "BLOCKS_SIDE9" in err.message


def test_unknown_key_gets_a_hint(tmp_path):
    err = _error(tmp_path, THESIS.replace("chamfer = 1.0", "chamfr = 1.0", 1))
    assert "unknown key" in err.message and "chamfer" in err.message


def test_bad_values(tmp_path):
    assert "sensor's range" in _error(tmp_path, THESIS.replace("insertion_force = 8.0", "insertion_force = 300.0")).message
    assert "1.8 to 240 Hz" in _error(tmp_path, THESIS.replace("rate = 240.0", "rate = 1000.0")).message
    assert "friction" in _error(tmp_path, THESIS.replace("friction = 0.5", "friction = -1", 1)).key
    assert "not one of" in _error(tmp_path, THESIS.replace('kind = "sir1"', 'kind = "puma560"')).message


def test_missing_and_unreadable_file(tmp_path):
    with pytest.raises(CellModelError, match="file not found"):
        load_cell(tmp_path / "nope.toml")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(CellModelError, match="cannot read"):
        load_cell(tmp_path / "bin.toml")


def test_error_renders_file_key_and_line(tmp_path):
    err = _error(tmp_path, THESIS.replace("mass = 0.18", 'mass = "heavy"', 1))
    text = str(err)
    assert text.startswith(f"{tmp_path / 'cell.toml'}:{err.line}: error: cell model [objects.PEG1.mass]")
