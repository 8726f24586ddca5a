"""Random text and random token sequences never crash the parser or the checker."""
from pathlib import Path

from hypothesis import HealthCheck, given, settings, strategies as st

from runtime.cellmodel import load_cell
from tal.compiler import compile_text

ROOT = Path(__file__).resolve().parent.parent
CELL = load_cell(ROOT / "programs" / "cells" / "thesis.toml")
WORDS = (["SIMP_PEG_IN_HOLE", "SCREW", "FLIP_OVER", "RMV_LOC_PIN", "PEG3", "PEG1", "BOLT", "PEG3_SIDE1", "PEG1_SIDE2",
          "BLOCKS_SIDE4", "BLOCKS_SIDE1", "FIT", "AGAINST", "COPLANAR", "GUARDED", "FREE_MOVE", "FORCETHR.EQ.", ".EQ.",
          "DEPTH", "=", "8.0", "-1", "20 mm", "5 mm/s", "Nm", "CELL", '"x.toml"', "#", "\n", "@", "STRATEGY.EQ.", "THESIS"]
         + sorted(CELL.objects) + sorted(CELL.sides))


def _assert_sane(comp):
    for d in comp.diagnostics:
        assert d.span.line >= 1 and d.span.column >= 1, d
        assert d.message
        d.render(comp.text, "f.tal")


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(max_size=200))
def test_random_text(text):
    _assert_sane(compile_text(text, "f.tal", cell=CELL))


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.lists(st.sampled_from(WORDS), max_size=10), max_size=6))
def test_random_token_lines(lines):
    text = "\n".join(" ".join(ws) for ws in lines)
    _assert_sane(compile_text(text, "f.tal", cell=CELL))
