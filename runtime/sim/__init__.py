"""The MuJoCo simulation of the thesis cell.

    from runtime.cellmodel import load_cell
    from runtime.sim import SimCell, SimMatingIO, scenes

    sim = SimCell.from_cell(load_cell("programs/cells/thesis.toml"), seed=1)
    io = scenes.peg_over_hole(sim, "PEG3_SIDE1", "BLOCKS_SIDE4")   # a mating trial
    io.move(0, 0, -0.5); io.wrench(); io.depth_mm()

Modules: cell (SimCell, the world), arm (the SIR-1 bodies and servos),
hole (chamfered holes of facets), tiling (a block top with openings),
fs6 (the FS6-120A), mating_io (the strategies' interface), scenes
(ready-made trial starts), settings (the physics numbers), bench (figures).
Importing this package imports MuJoCo; the compiler never needs to.
"""
import ctypes.util
import os

# `import mujoco` loads its renderer's GL backend at once: MUJOCO_GL=osmesa
# without Debian's libosmesa6 makes the import itself fail, though the
# simulation needs no rendering. Fall back to EGL then.
if os.environ.get("MUJOCO_GL") == "osmesa" and not ctypes.util.find_library("OSMesa"):
    os.environ["MUJOCO_GL"] = "egl"
    os.environ.pop("PYOPENGL_PLATFORM", None)

from runtime.sim.cell import SimCell, SimError, frame_from_matrix  # noqa: E402
from runtime.sim.mating_io import SimMatingIO  # noqa: E402

__all__ = ["SimCell", "SimError", "SimMatingIO", "frame_from_matrix"]
