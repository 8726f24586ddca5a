"""FLIP_OVER at the cell's flip station, a tipping ledge (runtime/flip.py)."""
import pytest

from runtime import flip, geometry as G
from runtime import plan as P


def test_the_thesis_cell_has_a_flip_station_that_tips_flat_round_parts_only(thesis_cell):
    st = flip.station(thesis_cell)
    assert st is not None and st[0].name == "FLIPPER" and st[0].location.kind == "fixed"
    assert flip.station_refuses(thesis_cell, "WASHER10") is None
    why = flip.station_refuses(thesis_cell, "PEG3")          # 45 mm tall: stood on its rim it stays
    assert why and "flat round parts" in why


def test_a_flip_of_a_part_the_station_cannot_tip_is_refused_before_anything_moves(thesis_cell):
    from runtime.sim.backend import SimBackend
    from runtime.sim.cell import SimCell
    be = SimBackend(thesis_cell, sim=SimCell.from_cell(thesis_cell, seed=1, objects=["PEG3"], holes=[]))
    assert "flat round parts" in be.unsupported(P.Flip(line=1, obj="PEG3"))
    assert be.unsupported(P.Flip(line=1, obj="WASHER10")) is None


def _on_ledge(cell, turned: bool, tilt_deg: float = 0.0, shift=(0.0, 0.0, 0.0)):
    box = cell.object_in_base("FLIPPER")
    top = box @ G.translate(0, 0, cell.objects["FLIPPER"].size_mm[2] / 2 + 1.0)     # a washer lying on it
    rot = G.transform(rotation=G.rot_x(180.0 if turned else 0.0) @ G.rot_y(tilt_deg))
    return G.translate(*shift) @ top @ rot


@pytest.mark.parametrize("pose,kind", [
    (dict(turned=True), None),
    (dict(turned=False), "not_turned"),
    (dict(turned=True, tilt_deg=80.0), "standing"),
    (dict(turned=True, shift=(0.0, 0.0, -40.0)), "fell"),      # on the floor beside the ledge
    (dict(turned=True, shift=(60.0, 0.0, 0.0)), "fell"),
])
def test_the_vision_tells_a_turned_part_from_each_failed_flip(thesis_cell, pose, kind):
    seen = _on_ledge(thesis_cell, **pose)
    got = flip.flip_failed(thesis_cell.objects["WASHER10"], seen, thesis_cell.object_in_base("FLIPPER"),
                            thesis_cell.objects["FLIPPER"])
    assert (got[0] if got else None) == kind, got


@pytest.mark.slow
def test_flip_over_runs_asmfree_letting_go_at_the_station_and_looking_before_the_regrasp(root, tmp_path, capsys):
    from tests.cli_util import run_cli
    code, out, err = run_cli(["run", str(root / "programs" / "examples" / "flip_over.tal"),
                              "--trace", str(tmp_path / "t.jsonl")], capsys)
    assert code == 0 and "ASMFREE" in out, out + err
    events = [__import__("json").loads(line) for line in (tmp_path / "t.jsonl").read_text().splitlines()]
    assert any(e.get("event") == "locate" for e in events)
    assert [e.get("why") for e in events if e.get("event") == "release"][0] == "flip"
