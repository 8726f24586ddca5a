"""The fastening verbs' signatures, one figure each, from a run in the simulated cell (docs/fastening-*.png).

    python tools/fastening_pictures.py [VERB ...]      (default: all four)

Each verb's task runs from its position pose with the part held (tests/fastening_util.py: the reduced
scene of the part, PEG1 in its hole for PEG_RETAIN; seed 1, the cell's real sensor noise), as
`python -m tests.fastening_speed` runs them; the curves are the trace's cycles, as the controller saw
them (the FS6-120A's reading in the side's frame, the encoders' depth and turn):
SCREW torque against the turn (the 3 mm thread of the tests, so that the seating shows), FORCE_FIT and
PEG_RETAIN the push against the depth, PUSH_TWIST force and torque against time.
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from runtime.cellmodel import load_cell  # noqa: E402
from runtime.control.loop_rate import cell_loop_rate  # noqa: E402
from tests.fastening_speed import CASES, timed_case  # noqa: E402
from tests.fastening_util import THESIS  # noqa: E402

DOCS = ROOT / "docs"


def _draw(name: str, run) -> plt.Figure:
    cyc = run.cycles()
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    r = run.result
    if name.startswith("SCREW"):
        cs = run.cycles("screw")
        ax.plot([c["model"]["turns"] * 360.0 for c in cs], [c["axis_torque_nm"] for c in cs], ".", ms=2)
        ax.set_xlabel("the bolt's turn (°, the model's)")
        ax.set_ylabel("torque about the axis (N·m, FS6-120A)")
    elif name == "PUSH_TWIST":
        t = [c["t"] for c in cyc]
        ax.plot(t, [c["axial_n"] for c in cyc], label="push (N)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("axial force (N)")
        ax2 = ax.twinx()
        ax2.plot(t, [c["axis_torque_nm"] for c in cyc], color="tab:red", label="torque (N·m)")
        ax2.set_ylabel("torque about the axis (N·m)", color="tab:red")
    else:
        phase = "press_fit" if name == "FORCE_FIT" else "retain"
        cs = run.cycles(phase)
        ax.plot([c["depth_mm"] for c in cs], [c["axial_n"] for c in cs], ".", ms=2)
        ax.set_xlabel("depth (mm, encoders)")
        ax.set_ylabel("push (N, FS6-120A)")
    ax.set_title(f"{name}: {r.robstate} {r.failure or ''} (seed 1, real sensor noise)", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def main(argv=None) -> int:
    verbs = set(sys.argv[1:] if argv is None else argv)
    cycle_s = 1.0 / cell_loop_rate(load_cell(str(THESIS)))["paced_hz"]      # as fastening_speed runs them
    with tempfile.TemporaryDirectory() as tmp:
        for case in CASES:
            name, line = case[0], case[1]
            if verbs and name.split()[0] not in verbs:
                continue
            run = timed_case(Path(tmp), case, cycle_s)[0]
            out = DOCS / f"fastening-{name.split()[0].lower().replace('_', '-')}.png"
            _draw(name, run).savefig(out)
            print(f"{out.relative_to(ROOT)}: {line}  -> {run.result.robstate}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
